#include "firmware/estimation/attitude_ekf.hpp"

#include <cmath>

namespace hips::est {

void AttitudeEkf::initialize(const Quat& q_ws, const Vec3& bias, double tilt_sigma,
                             double yaw_sigma, double bias_sigma) {
  q_ = q_ws.normalized();
  b_ = bias;
  P_.setZero();
  P_(0, 0) = P_(1, 1) = tilt_sigma * tilt_sigma;
  P_(2, 2) = yaw_sigma * yaw_sigma;
  P_.block<3, 3>(3, 3) = Mat3::Identity() * bias_sigma * bias_sigma;
}

void AttitudeEkf::predict(const Vec3& gyr_s, double dt, double gyro_noise, double bias_rw,
                          double scale_q) {
  if (!(dt > 0.0)) return;
  const Mat3 R = q_.toRotationMatrix();
  q_ = (q_ * quat_exp((gyr_s - b_) * dt)).normalized();
  // Phi = [[I, -R dt], [0, I]]; written out to avoid 6x6 products.
  const Mat3 A = -R * dt;
  const Mat3 Ptt = P_.block<3, 3>(0, 0), Ptb = P_.block<3, 3>(0, 3), Pbb = P_.block<3, 3>(3, 3);
  const Mat3 Ptb_new = Ptb + A * Pbb;
  P_.block<3, 3>(0, 0) = Ptt + A * Ptb.transpose() + Ptb * A.transpose() + A * Pbb * A.transpose();
  P_.block<3, 3>(0, 3) = Ptb_new;
  P_.block<3, 3>(3, 0) = Ptb_new.transpose();
  const double qa = gyro_noise * gyro_noise * dt;
  const double qb = bias_rw * bias_rw * dt;
  for (int i = 0; i < 3; ++i) {
    P_(i, i) += qa;
    P_(3 + i, 3 + i) += qb;
  }
  if (scale_q > 0.0) {
    // Scale-factor and axis-misalignment errors: each sensor axis's angle error grows with the
    // angle it turned through (variance scale_q per radian), rotated into the world frame.
    const Vec3 d = (gyr_s - b_).cwiseAbs() * (scale_q * dt);
    P_.block<3, 3>(0, 0) += R * d.asDiagonal() * R.transpose();
  }
  condition();
}

void AttitudeEkf::predict_without_gyro(double dt, double rate_sigma) {
  if (!(dt > 0.0)) return;
  const double qa = rate_sigma * rate_sigma * dt * dt;
  for (int i = 0; i < 3; ++i) P_(i, i) += qa;
}

namespace {

/// S = L L^T of a small symmetric positive definite matrix, fixed size, no general-size solver
/// behind it (M is 1 or 3 here: written out by the compiler).
template <int M>
class SmallCholesky {
 public:
  using MatM = Eigen::Matrix<double, M, M>;
  using VecM = Eigen::Matrix<double, M, 1>;
  /// False unless S is positive definite (NaN included).
  bool compute(const MatM& S) {
    for (int j = 0; j < M; ++j) {
      double d = S(j, j);
      if (j > 0) d -= L_.row(j).head(j).squaredNorm();
      if (!(d > 0.0)) return false;
      L_(j, j) = std::sqrt(d);
      for (int i = j + 1; i < M; ++i) {
        double v = S(i, j);
        if (j > 0) v -= L_.row(i).head(j).dot(L_.row(j).head(j));
        L_(i, j) = v / L_(j, j);
      }
    }
    return true;
  }
  // Two ways of solving S x = b that round differently, each as Eigen's LLT did where this
  // filter used it (the state stays bit for bit what it was): the test statistic's solve
  // divides and subtracts dot products, the gain's multiplies by reciprocals and subtracts
  // term by term.
  /// x with S x = b (the test statistic).
  VecM solve(VecM x) const {
    for (int i = 0; i < M; ++i) {
      if (i > 0) x(i) -= L_.row(i).head(i).dot(x.head(i));
      x(i) /= L_(i, i);
    }
    for (int i = M - 1; i >= 0; --i) {
      if (i < M - 1) x(i) -= L_.col(i).tail(M - 1 - i).dot(x.tail(M - 1 - i));
      x(i) /= L_(i, i);
    }
    return x;
  }
  /// x with S x = b (a row of the gain).
  VecM solve_gain(VecM x) const {
    VecM inv;
    for (int i = 0; i < M; ++i) inv(i) = 1.0 / L_(i, i);
    for (int i = 0; i < M; ++i) {
      for (int k = 0; k < i; ++k) x(i) -= x(k) * L_(i, k);
      x(i) *= inv(i);
    }
    for (int i = M - 1; i >= 0; --i) {
      for (int k = i + 1; k < M; ++k) x(i) -= x(k) * L_(k, i);
      x(i) *= inv(i);
    }
    return x;
  }

 private:
  MatM L_ = MatM::Zero();
};

}  // namespace

template <int M>
GateResult AttitudeEkf::update(const Eigen::Matrix<double, M, 1>& innov, const MeasJacobian<M>& H,
                               const Eigen::Matrix<double, M, M>& R, double chi2_gate) {
  using MatM = Eigen::Matrix<double, M, M>;
  const Eigen::Matrix<double, kErrStates, M> PHt = P_ * H.transpose();
  const MatM S = H * PHt + R;
  SmallCholesky<M> chol;
  GateResult g;
  if (!chol.compute(S) || !innov.allFinite()) {
    g.test_ratio = 1e9;
    return g;
  }
  const double d2 = innov.dot(chol.solve(innov));
  g.test_ratio = d2 / chi2_gate;
  if (!(d2 <= chi2_gate)) return g;
  // K = P H^T S^-1, one small solve per state (S is symmetric).
  Eigen::Matrix<double, kErrStates, M> K;
  for (int r = 0; r < kErrStates; ++r) K.row(r) = chol.solve_gain(PHt.row(r).transpose()).transpose();
  // Joseph form keeps P symmetric positive definite in finite precision.
  const ErrCov IKH = ErrCov::Identity() - K * H;
  P_ = IKH * P_ * IKH.transpose() + K * R * K.transpose();
  inject(K * innov);
  condition();
  g.fused = true;
  return g;
}

void AttitudeEkf::inject(const ErrVec& dx) {
  q_ = (quat_exp(dx.head<3>()) * q_).normalized();
  b_ += dx.tail<3>();
}

void AttitudeEkf::condition() {
  P_ = 0.5 * (P_ + P_.transpose()).eval();
  // Bound the variances: a heading can't be worse than uniform, a bias not worse than 10 deg/s.
  constexpr double kMaxAngleVar = 4.0;  // (2 rad)^2
  constexpr double kMaxBiasVar = 0.03;  // (0.17 rad/s)^2
  for (int i = 0; i < 6; ++i) {
    const double cap = i < 3 ? kMaxAngleVar : kMaxBiasVar;
    if (P_(i, i) > cap) {
      const double s = std::sqrt(cap / P_(i, i));
      P_.row(i) *= s;
      P_.col(i) *= s;
    }
    if (P_(i, i) < 1e-14) P_(i, i) = 1e-14;
  }
}

GateResult AttitudeEkf::fuse_accel(const Vec3& acc_s, double g, double sigma, double chi2_gate) {
  MeasJacobian<3> H;
  const Vec3 h = accel_model(q_, g, &H);
  // Compare directions scaled to g: the norm carries no attitude information.
  const Vec3 z = acc_s.normalized() * g;
  return update<3>(z - h, H, Mat3::Identity() * sigma * sigma, chi2_gate);
}

GateResult AttitudeEkf::fuse_heading(const Vec3& v_s, double heading, double sigma,
                                     double chi2_gate) {
  MeasJacobian<1> H;
  const double h = heading_model(q_, v_s, &H);
  Eigen::Matrix<double, 1, 1> innov, R;
  innov(0) = wrap_pi(heading - h);
  R(0) = sigma * sigma;
  return update<1>(innov, H, R, chi2_gate);
}

GateResult AttitudeEkf::fuse_zero_rate(const Vec3& gyr_mean, double sigma, double chi2_gate) {
  MeasJacobian<3> H;
  const Vec3 h = zero_rate_model(b_, &H);
  return update<3>(gyr_mean - h, H, Mat3::Identity() * sigma * sigma, chi2_gate);
}

void AttitudeEkf::set_bias(const Vec3& b, double sigma) {
  b_ = b;
  P_.block<3, 3>(0, 3).setZero();
  P_.block<3, 3>(3, 0).setZero();
  P_.block<3, 3>(3, 3) = Mat3::Identity() * sigma * sigma;
}

void AttitudeEkf::reset_tilt(const Vec3& up_s, double tilt_sigma) {
  q_ = attitude_from_gravity(up_s, heading_of(q_));
  for (int i = 0; i < 2; ++i) {
    P_.row(i).setZero();
    P_.col(i).setZero();
    P_(i, i) = tilt_sigma * tilt_sigma;
  }
}

void AttitudeEkf::reset_yaw(double yaw, double yaw_sigma) {
  q_ = with_heading(q_, yaw);
  P_.row(2).setZero();
  P_.col(2).setZero();
  P_(2, 2) = yaw_sigma * yaw_sigma;
}

void AttitudeEkf::rotate_yaw(double delta, double yaw_sigma) {
  q_ = (Quat(Eigen::AngleAxisd(delta, Vec3::UnitZ())) * q_).normalized();
  P_.row(2).setZero();
  P_.col(2).setZero();
  P_(2, 2) = yaw_sigma * yaw_sigma;
}

bool AttitudeEkf::healthy() const {
  return q_.coeffs().allFinite() && std::abs(q_.norm() - 1.0) < 1e-6 && b_.allFinite() &&
         P_.allFinite();
}

}  // namespace hips::est
