// Rotation helpers on fixed-size Eigen types (docs/math.md section 1 conventions: Hamilton, scalar
// first).
#pragma once

#include <cmath>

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

/// q / |q| for a product of unit quaternions. Such a product's |q|^2 is 1 + e with |e| a few
/// 1e-16, and 1 / sqrt(1 + e) = 1 - e / 2 + 3 e^2 / 8 - ...: for |e| < 1e-9 the e^2 term is
/// below 4e-19, under the last bit, so 1.5 - |q|^2 / 2 is the factor to rounding (no square
/// root, no division on the attitude's chain). Anything farther from unit is divided by its norm.
inline Quat renormalized(const Quat& q) {
  const double n2 = q.squaredNorm();
  const double inv = std::abs(n2 - 1.0) < 1e-9 ? 1.5 - 0.5 * n2 : 1.0 / std::sqrt(n2);
  return Quat(q.coeffs() * inv);
}

namespace rotation_detail {

// cos(h) and sin(h) / h for |h| <= kSeriesMaxHalf by their Taylor series in x = h^2, written
// as 1 + c (c a small sum): only the last addition rounds at the result's scale, so the result
// is the correctly rounded value but for values within about 1e-3 ulp of a rounding boundary.
// The series stop where the next term is below 1e-19 (cos: x^7 / 14! < 3e-24, sin(h) / h:
// x^6 / 13! < 6e-21 at h = 0.125). Neither needs h itself: no square root.
inline constexpr double kSeriesMaxAngle2 = 0.0625;  // (0.25 rad)^2: 25 rad/s at 100 Hz

inline double cos_series(double x) {
  const double c =
      x * (-1.0 / 2 +
           x * (1.0 / 24 + x * (-1.0 / 720 +
                                x * (1.0 / 40320 + x * (-1.0 / 3628800 + x * (1.0 / 479001600))))));
  return 1.0 + c;
}

inline double sinc_series(double x) {
  const double c =
      x *
      (-1.0 / 6 + x * (1.0 / 120 + x * (-1.0 / 5040 + x * (1.0 / 362880 + x * (-1.0 / 39916800)))));
  return 1.0 + c;
}

}  // namespace rotation_detail

/// Exponential of a rotation vector (rad), to rounding: the unit quaternion of that rotation. A
/// sample's turn (up to 0.25 rad) takes a series instead of a square root and libm's sin and
/// cos.
/// This is the design's Phi = exp(Omega dt) applied to q: q_k = q_{k-1} (x) exp(omega dt).
/// Inline: the per-sample prediction compiles it with its own instruction set.
inline Quat quat_exp(const Vec3& rotvec) {
  const double angle2 = rotvec.squaredNorm();
  if (angle2 < 1e-18) {
    // Second-order series keeps the result unit to rounding for tiny angles (below 1e-9 rad).
    Quat q(1.0 - angle2 / 8.0, 0.5 * rotvec.x(), 0.5 * rotvec.y(), 0.5 * rotvec.z());
    q.normalize();
    return q;
  }
  double cos_half = 0.0, s = 0.0;  // s = sin(angle / 2) / angle
  if (angle2 <= rotation_detail::kSeriesMaxAngle2) {
    // A sample's turn (|w| dt): no libm call, no square root.
    const double x = 0.25 * angle2;
    cos_half = rotation_detail::cos_series(x);
    s = 0.5 * rotation_detail::sinc_series(x);
  } else {
    const double angle = std::sqrt(angle2);
    cos_half = std::cos(0.5 * angle);
    s = std::sin(0.5 * angle) / angle;
  }
  return Quat(cos_half, s * rotvec.x(), s * rotvec.y(), s * rotvec.z());
}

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
