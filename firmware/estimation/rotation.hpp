// Rotation helpers on fixed-size Eigen types (docs/math.md section 1 conventions: Hamilton, scalar
// first).
#pragma once

#include "firmware/estimation/types.hpp"

namespace hips::estimation {

/// Skew-symmetric matrix [v]x such that [v]x w = v x w.
inline Mat3 skew(const Vec3& v) {
  Mat3 m;
  m << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return m;
}

// q * e_x and q^-1 * e_z written out: Eigen's q * v (v + 2 w (u x v) + u x 2 (u x v), u the
// vector part) multiplies by the unit vector's zeros and adds what they give; leaving those terms
// out rounds every coefficient the same whenever q has no zero component (a zero can only change
// the sign of a zero result). The per-sample paths use them on the propagated attitude.

/// q * e_x (q without a zero component).
inline Vec3 rotate_unit_x(const Quat& q) {
  const double y2 = q.y() + q.y(), z2 = q.z() + q.z();
  return Vec3(1.0 + (q.y() * -y2 - q.z() * z2), q.w() * z2 + q.x() * y2, q.w() * -y2 + q.x() * z2);
}

/// q.conjugate() * e_z (q without a zero component): world up in the body frame.
inline Vec3 unrotate_unit_z(const Quat& q) {
  const double x2 = q.x() + q.x(), y2 = q.y() + q.y();
  return Vec3(q.w() * -y2 + q.z() * x2, q.w() * x2 + q.z() * y2,
              1.0 + (-(q.x() * x2) - q.y() * y2));
}

/// q / |q| for a product of unit quaternions (|q| is 1 to rounding): one division, four
/// products, where Eigen's normalized() divides four times.
inline Quat renormalized(const Quat& q) {
  const double inv = 1.0 / q.norm();
  return Quat(q.coeffs() * inv);
}

/// Exponential of a rotation vector (rad), to rounding: the unit quaternion of that rotation. A
/// sample's turn (up to 0.25 rad) takes a series instead of libm's sin and cos.
/// This is the design's Phi = exp(Omega dt) applied to q: q_k = q_{k-1} (x) exp(omega dt).
Quat quat_exp(const Vec3& rotvec);

/// Rotation vector (rad) of a unit quaternion, |result| <= pi.
Vec3 quat_log(const Quat& q);

/// The shortest rotation taking direction `from` onto direction `to` (neither need be unit).
/// Opposite directions turn by pi about an axis perpendicular to `from`.
Quat rotation_between(const Vec3& from, const Vec3& to);

/// Attitude whose body z is along `up_s` (a sensor-frame unit vector pointing up) and whose
/// heading is `yaw` (rad): roll and pitch from gravity, yaw given.
Quat attitude_from_gravity(const Vec3& up_s, double yaw);

/// The attitude of `q` with its yaw (the heading of the body x axis) replaced by `yaw`.
Quat with_heading(const Quat& q, double yaw);

}  // namespace hips::estimation
