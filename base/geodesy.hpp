// WGS-84 geodetic <-> ECEF <-> local ENU conversions. Exact (closed form both ways, no
// flat-earth approximation), so a tag or a track far from its origin still lands where it
// should. Used by the tag map (lat_deg,lon_deg tags into the world frame, at load time) and by
// the exports (the track as latitude and longitude).
#pragma once

#include "base/types.hpp"

namespace hips::base {

inline constexpr double kWgs84A = 6378137.0;                   ///< semi-major axis, m
inline constexpr double kWgs84F = 1.0 / 298.257223563;         ///< flattening
inline constexpr double kWgs84B = kWgs84A * (1.0 - kWgs84F);   ///< semi-minor axis, m
inline constexpr double kWgs84E2 = kWgs84F * (2.0 - kWgs84F);  ///< first eccentricity squared

/// A geodetic position: degrees (north, east positive) and height above the ellipsoid (m).
struct Geodetic {
  double lat_deg = 0.0;
  double lon_deg = 0.0;
  double alt_m = 0.0;
};

/// Earth-centred, earth-fixed coordinates (m) of a geodetic position.
Vec3 geodetic_to_ecef(const Geodetic& g);
Geodetic ecef_to_geodetic(const Vec3& ecef);

/// The local east-north-up frame tangent to the ellipsoid at an origin (the site origin of the
/// world frame: x east, y north, z up).
class EnuFrame {
 public:
  explicit EnuFrame(const Geodetic& origin);
  Geodetic to_geodetic(const Vec3& enu) const;
  Vec3 to_enu(const Geodetic& g) const;
  /// East, north, up (m) of the ECEF point `ecef`.
  Vec3 ecef_to_enu(const Vec3& ecef) const;
  const Geodetic& origin() const { return origin_; }

 private:
  Geodetic origin_;
  Vec3 origin_ecef_;
  Mat3 r_enu_ecef_;  ///< rotates ECEF vectors into ENU (rows: east, north, up in ECEF)
};

/// East, north, up (m) of `g` in the local frame tangent at `origin` (both WGS-84).
inline Vec3 geodetic_to_enu(const Geodetic& g, const Geodetic& origin) {
  return EnuFrame(origin).to_enu(g);
}

}  // namespace hips::base
