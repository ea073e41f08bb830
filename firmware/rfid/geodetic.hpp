// WGS-84 geodetic <-> ECEF <-> local ENU conversions (exact, no flat-earth shortcut).
// Used once, at tag-map load time, to bring `lat_deg,lon_deg,alt_m` tags into the world frame.
#pragma once

#include "firmware/estimation/types.hpp"

namespace hips::rfid {

/// WGS-84 ellipsoid constants.
inline constexpr double kWgs84A = 6378137.0;                   ///< semi-major axis, m
inline constexpr double kWgs84F = 1.0 / 298.257223563;         ///< flattening
inline constexpr double kWgs84E2 = kWgs84F * (2.0 - kWgs84F);  ///< first eccentricity squared

/// A geodetic position: latitude and longitude in degrees, height above the ellipsoid in m.
struct Geodetic {
  double lat_deg = 0.0;
  double lon_deg = 0.0;
  double alt_m = 0.0;
};

/// Earth-centred, earth-fixed coordinates (m) of a geodetic position.
Vec3 geodetic_to_ecef(const Geodetic& g);

/// East, north, up (m) of the ECEF point `ecef` in the local frame tangent at `origin`.
Vec3 ecef_to_enu(const Vec3& ecef, const Geodetic& origin);

/// East, north, up (m) of `g` in the local frame tangent at `origin` (both WGS-84).
Vec3 geodetic_to_enu(const Geodetic& g, const Geodetic& origin);

}  // namespace hips::rfid
