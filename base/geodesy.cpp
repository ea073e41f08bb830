#include "base/geodesy.hpp"

#include <cmath>

namespace hips::base {

Vec3 geodetic_to_ecef(const Geodetic& g) {
  const double lat = g.lat_deg * kDegToRad;
  const double lon = g.lon_deg * kDegToRad;
  const double sl = std::sin(lat);
  const double n = kWgs84A / std::sqrt(1.0 - kWgs84E2 * sl * sl);  // prime-vertical radius
  const double r = (n + g.alt_m) * std::cos(lat);
  return Vec3(r * std::cos(lon), r * std::sin(lon), (n * (1.0 - kWgs84E2) + g.alt_m) * sl);
}

// Heikkinen's closed form (Ferrari's solution of the quartic): exact algebraically, accurate
// to well below a millimetre from the surface to orbit, no iteration.
Geodetic ecef_to_geodetic(const Vec3& ecef) {
  const double a = kWgs84A, b = kWgs84B, e2 = kWgs84E2;
  const double ep2 = (a * a - b * b) / (b * b);
  const double x = ecef.x(), y = ecef.y(), z = ecef.z();
  const double p = std::hypot(x, y);
  Geodetic g;
  g.lon_deg = std::atan2(y, x) * kRadToDeg;
  if (p < 1e-6) {  // on the polar axis: the quartic degenerates, the answer does not
    g.lat_deg = z >= 0.0 ? 90.0 : -90.0;
    g.lon_deg = 0.0;
    g.alt_m = std::fabs(z) - b;
    return g;
  }
  const double f = 54.0 * b * b * z * z;
  const double gg = p * p + (1.0 - e2) * z * z - e2 * (a * a - b * b);
  const double c = e2 * e2 * f * p * p / (gg * gg * gg);
  const double s = std::cbrt(1.0 + c + std::sqrt(c * c + 2.0 * c));
  const double k = s + 1.0 + 1.0 / s;
  const double pp = f / (3.0 * k * k * gg * gg);
  const double q = std::sqrt(1.0 + 2.0 * e2 * e2 * pp);
  const double r0 = -(pp * e2 * p) / (1.0 + q) +
                    std::sqrt(0.5 * a * a * (1.0 + 1.0 / q) -
                              pp * (1.0 - e2) * z * z / (q * (1.0 + q)) - 0.5 * pp * p * p);
  const double t = p - e2 * r0;
  const double u = std::sqrt(t * t + z * z);
  const double v = std::sqrt(t * t + (1.0 - e2) * z * z);
  const double z0 = b * b * z / (a * v);
  g.alt_m = u * (1.0 - b * b / (a * v));
  g.lat_deg = std::atan2(z + ep2 * z0, p) * kRadToDeg;
  return g;
}

EnuFrame::EnuFrame(const Geodetic& origin)
    : origin_(origin), origin_ecef_(geodetic_to_ecef(origin)) {
  const double lat = origin.lat_deg * kDegToRad;
  const double lon = origin.lon_deg * kDegToRad;
  const double sf = std::sin(lat), cf = std::cos(lat), sl = std::sin(lon), cl = std::cos(lon);
  r_enu_ecef_ << -sl, cl, 0.0,  //
      -sf * cl, -sf * sl, cf,   //
      cf * cl, cf * sl, sf;
}

Geodetic EnuFrame::to_geodetic(const Vec3& enu) const {
  return ecef_to_geodetic(origin_ecef_ + r_enu_ecef_.transpose() * enu);
}

Vec3 EnuFrame::ecef_to_enu(const Vec3& ecef) const {
  const Vec3 d = ecef - origin_ecef_;
  const Mat3& r = r_enu_ecef_;
  // Element by element, summed left to right (not Eigen's product, which pairs the terms
  // differently): the tag map's positions keep the roundings they have always had.
  return Vec3(r(0, 0) * d.x() + r(0, 1) * d.y(),
              r(1, 0) * d.x() + r(1, 1) * d.y() + r(1, 2) * d.z(),
              r(2, 0) * d.x() + r(2, 1) * d.y() + r(2, 2) * d.z());
}

Vec3 EnuFrame::to_enu(const Geodetic& g) const { return ecef_to_enu(geodetic_to_ecef(g)); }

}  // namespace hips::base
