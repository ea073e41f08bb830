// Measurement models of the attitude EKF and their analytic Jacobians, as pure functions so that
// tests can check them against numeric differentiation.
//
// Error state (6): dtheta, a small rotation in the WORLD frame (q = exp(dtheta) (x) q_hat), and
// dbias, the gyro bias error in the sensor frame. This is the multiplicative EKF of docs/math.md
// section 2: the seed's additive update of a 4x4 quaternion covariance neither keeps |q| = 1 nor a
// non-singular P.
#pragma once

#include "firmware/estimation/rotation.hpp"

namespace hips::estimation {

inline constexpr int kErrStates = 6;
using ErrVec = Eigen::Matrix<double, kErrStates, 1>;
using ErrCov = Eigen::Matrix<double, kErrStates, kErrStates>;
template <int M>
using MeasJacobian = Eigen::Matrix<double, M, kErrStates>;

/// Accelerometer at rest: h = R(q)^T g_w with g_w = [0, 0, g] (specific force points up).
/// H = [R^T [g_w]x, 0]. Written out: with g_w's zeros, each sum of the products keeps one term.
inline Vec3 accel_model(const Quat& q_ws, double g, MeasJacobian<3>* H) {
  const Mat3 R = q_ws.toRotationMatrix();
  if (H) {
    H->setZero();
    for (int i = 0; i < 3; ++i) {
      (*H)(i, 0) = R(1, i) * g;
      (*H)(i, 1) = -(R(0, i) * g);
    }
  }
  return Vec3(R(2, 0) * g, R(2, 1) * g, R(2, 2) * g);
}

/// Heading (rad, CCW from world +x) of a sensor-frame vector v_s once rotated into the world
/// frame: h = atan2(v_w.y, v_w.x), v_w = R(q) v_s. Serves the magnetometer (v_s = m_s) and a
/// yaw fix of the body x axis (v_s = e_x). With v_w = exp(dtheta) v_hat, dv_w/ddtheta = -[v_w]x.
inline double heading_model(const Quat& q_ws, const Vec3& v_s, MeasJacobian<1>* H) {
  const Vec3 v = q_ws * v_s;
  const double h2 = v.x() * v.x() + v.y() * v.y();
  if (H) {
    H->setZero();
    if (h2 > 1e-12) {
      const Eigen::Matrix<double, 1, 3> dpsi_dv(-v.y() / h2, v.x() / h2, 0.0);
      H->template block<1, 3>(0, 0) = -dpsi_dv * skew(v);
    }
  }
  return std::atan2(v.y(), v.x());
}

}  // namespace hips::estimation
