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

/// Exact exponential of a rotation vector (rad): the unit quaternion of that rotation.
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
