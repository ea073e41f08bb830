// WGS-84 geodetic <-> ECEF <-> local ENU conversions. Exact (closed form both ways, no
// flat-earth approximation), so a track far from its origin still lands where it should.
#pragma once

#include <string>
#include <string_view>

#include "firmware/estimation/types.hpp"

namespace hips::exports {

inline constexpr double kWgs84A = 6378137.0;                 ///< semi-major axis, m
inline constexpr double kWgs84F = 1.0 / 298.257223563;       ///< flattening
inline constexpr double kWgs84B = kWgs84A * (1.0 - kWgs84F); ///< semi-minor axis, m
inline constexpr double kWgs84E2 = kWgs84F * (2.0 - kWgs84F);///< first eccentricity squared

/// A geodetic position: degrees (north, east positive) and height above the ellipsoid (m).
struct Geodetic {
  double lat_deg = 0.0;
  double lon_deg = 0.0;
  double alt_m = 0.0;
};

Vec3 geodetic_to_ecef(const Geodetic& g);
Geodetic ecef_to_geodetic(const Vec3& ecef);

/// The local east-north-up frame tangent to the ellipsoid at an origin (the site origin of the
/// track's world frame: x east, y north, z up).
class EnuFrame {
 public:
  explicit EnuFrame(const Geodetic& origin);
  Geodetic to_geodetic(const Vec3& enu) const;
  Vec3 to_enu(const Geodetic& g) const;
  const Geodetic& origin() const { return origin_; }

 private:
  Geodetic origin_;
  Vec3 origin_ecef_;
  Mat3 r_enu_ecef_;  ///< rotates ECEF vectors into ENU
};

/// Parses "LAT,LON[,ALT]" (degrees, degrees, metres). On failure returns false and says why in
/// `error` (naming the field).
bool parse_origin(std::string_view text, Geodetic& out, std::string& error);

}  // namespace hips::exports

namespace hips::exports {
/// Compass course (degrees clockwise from true north, in [0, 360)) of a heading given in
/// degrees counter-clockwise from east (docs/math.md section 1: course = 90 - heading).
inline double compass_course_deg(double heading_deg) {
  double c = std::fmod(90.0 - heading_deg, 360.0);
  if (c < 0.0) c += 360.0;
  if (c >= 360.0) c -= 360.0;  // fmod of a tiny negative can round up to 360
  return c;
}
}  // namespace hips::exports
