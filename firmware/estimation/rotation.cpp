#include "firmware/estimation/rotation.hpp"

#include <cmath>

namespace hips::est {

Quat quat_exp(const Vec3& rotvec) {
  const double angle = rotvec.norm();
  if (angle < 1e-9) {
    // Second-order series keeps the result unit to rounding for tiny angles.
    Quat q(1.0 - angle * angle / 8.0, 0.5 * rotvec.x(), 0.5 * rotvec.y(), 0.5 * rotvec.z());
    q.normalize();
    return q;
  }
  const double half = 0.5 * angle;
  const double s = std::sin(half) / angle;
  return Quat(std::cos(half), s * rotvec.x(), s * rotvec.y(), s * rotvec.z());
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

Quat attitude_from_gravity(const Vec3& up_s, double yaw) {
  // Shortest rotation taking the sensor's "up" onto world +z gives roll and pitch; yaw follows.
  const Quat tilt = Quat::FromTwoVectors(up_s.normalized(), Vec3::UnitZ());
  return with_heading(tilt, yaw);
}

Quat with_heading(const Quat& q, double yaw) {
  const double current = heading_of(q);
  const Quat dz(Eigen::AngleAxisd(wrap_pi(yaw - current), Vec3::UnitZ()));
  return (dz * q).normalized();
}

}  // namespace hips::est
