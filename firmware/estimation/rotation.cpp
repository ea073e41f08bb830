#include "firmware/estimation/rotation.hpp"

#include <cmath>

namespace hips::estimation {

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
