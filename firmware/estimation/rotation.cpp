#include "firmware/estimation/rotation.hpp"

#include <cmath>

namespace hips::estimation {

namespace {

// cos(h) and sin(h) for |h| <= kSeriesMaxHalf by their Taylor series in x = h^2, written as
// 1 + c and h + h c' (c, c' small sums): only the last addition rounds at the result's scale,
// so the result is the correctly rounded value but for values within about 1e-3 ulp of a
// rounding boundary, as libm's is. The series stop where the next term is below 1e-19 of the
// result (cos: x^7 / 14! < 3e-24, sin: x^6 / 13! < 6e-21 at h = 0.125).
constexpr double kSeriesMaxHalf = 0.125;  // half of 0.25 rad: 25 rad/s at 100 Hz

double cos_series(double x) {
  const double c =
      x * (-1.0 / 2 +
           x * (1.0 / 24 + x * (-1.0 / 720 +
                                x * (1.0 / 40320 + x * (-1.0 / 3628800 + x * (1.0 / 479001600))))));
  return 1.0 + c;
}

double sin_series(double h, double x) {
  const double c =
      x *
      (-1.0 / 6 + x * (1.0 / 120 + x * (-1.0 / 5040 + x * (1.0 / 362880 + x * (-1.0 / 39916800)))));
  return h + h * c;
}

}  // namespace

Quat quat_exp(const Vec3& rotvec) {
  const double angle = rotvec.norm();
  if (angle < 1e-9) {
    // Second-order series keeps the result unit to rounding for tiny angles.
    Quat q(1.0 - angle * angle / 8.0, 0.5 * rotvec.x(), 0.5 * rotvec.y(), 0.5 * rotvec.z());
    q.normalize();
    return q;
  }
  const double half = 0.5 * angle;
  double cos_half = 0.0, sin_half = 0.0;
  if (half <= kSeriesMaxHalf) {
    // A sample's turn (|w| dt): no libm call.
    const double x = half * half;
    cos_half = cos_series(x);
    sin_half = sin_series(half, x);
  } else {
    cos_half = std::cos(half);
    sin_half = std::sin(half);
  }
  const double s = sin_half / angle;
  return Quat(cos_half, s * rotvec.x(), s * rotvec.y(), s * rotvec.z());
}

Vec3 quat_log(const Quat& q_in) {
  Quat q = q_in;
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();  // shortest rotation
  const Vec3 v = q.vec();
  const double sn = v.norm();
  if (sn < 1e-12) return 2.0 * v;
  const double angle = 2.0 * std::atan2(sn, q.w());
  return v * (angle / sn);
}

namespace {

/// A unit vector perpendicular to unit `v`: crossed with the basis axis least aligned with it.
Vec3 perpendicular_to(const Vec3& v) {
  const Vec3 a = v.cwiseAbs();
  const Vec3 axis = a.x() <= a.y() && a.x() <= a.z() ? Vec3::UnitX()
                    : a.y() <= a.z()                 ? Vec3::UnitY()
                                                     : Vec3::UnitZ();
  return v.cross(axis).normalized();
}

}  // namespace

Quat rotation_between(const Vec3& from, const Vec3& to) {
  const Vec3 a = from.normalized();
  const Vec3 b = to.normalized();
  const double c = b.dot(a);     // cos of the angle
  const Vec3 axis = a.cross(b);  // sin of the angle times the unit axis
  if (c >= 0.0) {
    // q = (cos(θ/2), sin(θ/2) n) with 1 + c = 2 cos²(θ/2): well conditioned up to 90 degrees.
    const double s = std::sqrt((1.0 + c) * 2.0);
    const Vec3 v = axis * (1.0 / s);
    return Quat(0.5 * s, v.x(), v.y(), v.z());
  }
  // Beyond 90 degrees 1 + c loses digits; the angle from atan2 keeps them. Within 1e-12 rad of
  // opposite, the cross product's direction is rounding (fused multiply-adds leave some even for
  // exactly opposite vectors), so any axis perpendicular to `from` serves instead.
  const double n = axis.norm();
  const Vec3 across = axis - axis.dot(a) * a;  // perpendicular to `from`
  const double across_norm = across.norm();
  const Vec3 u = across_norm > 1e-12 ? Vec3(across / across_norm) : perpendicular_to(a);
  const double half = 0.5 * std::atan2(n, c);
  const double s_half = std::sin(half);
  return Quat(std::cos(half), s_half * u.x(), s_half * u.y(), s_half * u.z());
}

Quat attitude_from_gravity(const Vec3& up_s, double yaw) {
  // Shortest rotation taking the sensor's "up" onto world +z gives roll and pitch; yaw follows.
  const Quat tilt = rotation_between(up_s, Vec3::UnitZ());
  return with_heading(tilt, yaw);
}

Quat with_heading(const Quat& q, double yaw) {
  const double current = heading_of(q);
  const Quat dz(Eigen::AngleAxisd(wrap_pi(yaw - current), Vec3::UnitZ()));
  return (dz * q).normalized();
}

}  // namespace hips::estimation
