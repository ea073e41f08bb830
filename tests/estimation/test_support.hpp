// Helpers for estimator tests: numeric Jacobians and covariance checks.
#pragma once

#include <Eigen/Cholesky>
#include <cmath>

#include "firmware/estimation/measurement_models.hpp"

namespace hips::test {

/// Numeric Jacobian of h(dx) at dx = 0 by central differences, for the 6-dof error state.
template <int M, typename F>
Eigen::Matrix<double, M, estimation::kErrStates> numeric_jacobian(F h, double eps = 1e-6) {
  Eigen::Matrix<double, M, estimation::kErrStates> J;
  for (int i = 0; i < estimation::kErrStates; ++i) {
    estimation::ErrVec d = estimation::ErrVec::Zero();
    d(i) = eps;
    const Eigen::Matrix<double, M, 1> hp = h(d);
    const Eigen::Matrix<double, M, 1> hm = h(-d);
    J.col(i) = (hp - hm) / (2.0 * eps);
  }
  return J;
}

/// The angle (rad) of the rotation from a to b, from atan2 of the relative quaternion's parts:
/// exact near zero, where 2 acos(|a.b|) cannot resolve less than ~3e-8 rad (one ulp below 1).
inline double angle_between(const Quat& a, const Quat& b) {
  const Quat d = a.conjugate() * b;
  return 2.0 * std::atan2(d.vec().norm(), std::abs(d.w()));
}

template <int N>
bool symmetric_positive_definite(const Eigen::Matrix<double, N, N>& P) {
  if (!P.allFinite()) return false;
  if ((P - P.transpose()).cwiseAbs().maxCoeff() > 1e-9 * (1.0 + P.cwiseAbs().maxCoeff()))
    return false;
  // Cholesky succeeds exactly when every pivot is positive (cheaper to build than eigenvalues).
  const Eigen::LLT<Eigen::Matrix<double, N, N>> llt(P);
  return llt.info() == Eigen::Success;
}

}  // namespace hips::test
