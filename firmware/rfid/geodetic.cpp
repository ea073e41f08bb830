#include "firmware/rfid/geodetic.hpp"

#include <cmath>

namespace hips::rfid {

Vec3 geodetic_to_ecef(const Geodetic& g) {
  const double lat = g.lat_deg * kDegToRad;
  const double lon = g.lon_deg * kDegToRad;
  const double sl = std::sin(lat);
  const double cl = std::cos(lat);
  // Prime-vertical radius of curvature at this latitude.
  const double n = kWgs84A / std::sqrt(1.0 - kWgs84E2 * sl * sl);
  return Vec3((n + g.alt_m) * cl * std::cos(lon), (n + g.alt_m) * cl * std::sin(lon),
              (n * (1.0 - kWgs84E2) + g.alt_m) * sl);
}

Vec3 ecef_to_enu(const Vec3& ecef, const Geodetic& origin) {
  const Vec3 d = ecef - geodetic_to_ecef(origin);
  const double lat = origin.lat_deg * kDegToRad;
  const double lon = origin.lon_deg * kDegToRad;
  const double sl = std::sin(lat);
  const double cl = std::cos(lat);
  const double so = std::sin(lon);
  const double co = std::cos(lon);
  // Rows: the east, north and up unit vectors of the origin, expressed in ECEF.
  return Vec3(-so * d.x() + co * d.y(),                            //
              -sl * co * d.x() - sl * so * d.y() + cl * d.z(),     //
              cl * co * d.x() + cl * so * d.y() + sl * d.z());
}

Vec3 geodetic_to_enu(const Geodetic& g, const Geodetic& origin) {
  return ecef_to_enu(geodetic_to_ecef(g), origin);
}

}  // namespace hips::rfid
