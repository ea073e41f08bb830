#include "firmware/estimation/attitude_ekf.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <type_traits>
#include <utility>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "firmware/estimation/avx_clones.hpp"

namespace hips::estimation {

namespace {

// The products below are written out so that only the terms that can be non-zero are computed.

/// t0 + ... + t5 as Eigen sums row m of the M-row product H (P H^T).
template <int M>
double sum6(int m, const double* t) {
  if (M == 1) return ((t[0] + t[2]) + t[4]) + ((t[1] + t[3]) + t[5]);
  if (M == 3 && m == 2) return (t[0] + (t[1] + t[2])) + (t[3] + (t[4] + t[5]));
  return t[0] + t[1] + t[2] + t[3] + t[4] + t[5];
}

/// f(std::integral_constant<int, j>) for every error state j.
template <typename F, int... J>
EIGEN_ALWAYS_INLINE void for_each_state(F&& f, std::integer_sequence<int, J...> /*states*/) {
  (f(std::integral_constant<int, J>{}), ...);
}
template <typename F>
EIGEN_ALWAYS_INLINE void for_each_state(F&& f) {
  for_each_state(f, std::make_integer_sequence<int, kErrStates>{});
}

}  // namespace

// Inline: both of its callers run it after every prediction and update.
[[gnu::always_inline]] inline void AttitudeEkf::bound_variances() {
  // A heading can't be worse than uniform, a bias not worse than 10 deg/s.
  constexpr double kMaxAngleVar = 4.0;  // (2 rad)^2
  constexpr double kMaxBiasVar = 0.03;  // (0.17 rad/s)^2
  for (int i = 0; i < 6; ++i) {
    const double cap = i < 3 ? kMaxAngleVar : kMaxBiasVar;
    if (P_(i, i) > cap) {
      const double s = std::sqrt(cap / P_(i, i));
      P_.row(i) *= s;
      P_.col(i) *= s;
      hb_.cov_x.row(i) *= s;
    }
    P_(i, i) = std::max(P_(i, i), 1e-14);  // a NaN stays a NaN (healthy() reports it)
  }
}

void AttitudeEkf::initialize(const Quat& q_ws, const Vec3& bias, double tilt_sigma,
                             double yaw_sigma, double bias_sigma) {
  q_ = q_ws.normalized();
  b_ = bias;
  P_.setZero();
  P_(0, 0) = P_(1, 1) = tilt_sigma * tilt_sigma;
  P_(2, 2) = yaw_sigma * yaw_sigma;
  P_.block<3, 3>(3, 3) = Mat3::Identity() * bias_sigma * bias_sigma;
  hb_ = HeadingBias{};
}

HIPS_AVX_CLONES void AttitudeEkf::predict(const Vec3& gyr_s, double dt, double gyro_noise,
                                          double bias_rw, double scale_q) {
  if (!(dt > 0.0)) return;
  const Mat3 R = q_.toRotationMatrix();
  rate_ = gyr_s - b_;
  dq_ = quat_exp(rate_ * dt);
  q_ = renormalized(q_ * dq_);
  // Phi = [[I, A], [0, I]] with A = -R dt: only the tilt blocks change, Ptb' = Ptb + A Pbb and
  // Ptt' = Ptt + A Ptb^T + Ptb A^T + A Pbb A^T = Ptt + A Ptb^T + Ptb' A^T, its lower triangle
  // computed and mirrored (P stays exactly symmetric).
  const Mat3 A = -R * dt;
  const auto Ptb = P_.block<3, 3>(0, 3);  // a view: the loop below writes only P's tilt block
  const Mat3 Ptb_new = Ptb + A * P_.block<3, 3>(3, 3);
  const double qa = gyro_noise * gyro_noise * dt;
  const double qb = bias_rw * bias_rw * dt;
  // Scale-factor and axis-misalignment errors: each sensor axis's angle error grows with the
  // angle it turned through (variance scale_q per radian), rotated into the world frame: R D R^T.
  const Vec3 d = rate_.cwiseAbs() * (scale_q * dt);
  for (int j = 0; j < 3; ++j) {
    for (int i = j; i < 3; ++i) {
      double v = P_(i, j) + (A(i, 0) * Ptb(j, 0) + A(i, 1) * Ptb(j, 1) + A(i, 2) * Ptb(j, 2)) +
                 (Ptb_new(i, 0) * A(j, 0) + Ptb_new(i, 1) * A(j, 1) + Ptb_new(i, 2) * A(j, 2));
      if (scale_q > 0.0)
        v += R(i, 0) * d(0) * R(j, 0) + R(i, 1) * d(1) * R(j, 1) + R(i, 2) * d(2) * R(j, 2);
      if (i == j) v += qa;
      P_(i, j) = P_(j, i) = v;
    }
    P_(3 + j, 3 + j) += qb;
  }
  P_.block<3, 3>(0, 3) = Ptb_new;
  P_.block<3, 3>(3, 0) = Ptb_new.transpose();
  // The heading bias is constant here: its covariance with the state goes by Phi, C_t += A C_b.
  hb_.cov_x.topRows<3>() += A * hb_.cov_x.bottomRows<3>();
  bound_variances();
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
      inv_diag_(j) = 1.0 / L_(j, j);
      for (int i = j + 1; i < M; ++i) {
        double v = S(i, j);
        if (j > 0) v -= L_.row(i).head(j).dot(L_.row(j).head(j));
        L_(i, j) = v * inv_diag_(j);
      }
    }
    return true;
  }
  // Both solves multiply by the reciprocals of L's diagonal: no division in the substitutions.
  /// x with S x = b (the test statistic).
  VecM solve(VecM x) const {
    for (int i = 0; i < M; ++i) {
      if (i > 0) x(i) -= L_.row(i).head(i).dot(x.head(i));
      x(i) *= inv_diag_(i);
    }
    for (int i = M - 1; i >= 0; --i) {
      if (i < M - 1) x(i) -= L_.col(i).tail(M - 1 - i).dot(x.tail(M - 1 - i));
      x(i) *= inv_diag_(i);
    }
    return x;
  }
  /// The rows x of X with S x = b for each row b of B (the gain): each step of the solve done
  /// for all rows at once, column by column.
  template <int Rows>
  Eigen::Matrix<double, Rows, M> solve_gain_rows(Eigen::Matrix<double, Rows, M> X) const {
    for (int i = 0; i < M; ++i) {
      for (int k = 0; k < i; ++k) X.col(i) -= X.col(k) * L_(i, k);
      X.col(i) *= inv_diag_(i);
    }
    for (int i = M - 1; i >= 0; --i) {
      for (int k = i + 1; k < M; ++k) X.col(i) -= X.col(k) * L_(k, i);
      X.col(i) *= inv_diag_(i);
    }
    return X;
  }

 private:
  MatM L_ = MatM::Zero();
  VecM inv_diag_ = VecM::Zero();  ///< 1 / L's diagonal (compute() sets it)
};

}  // namespace

template <int M, int C0, int N>
HIPS_AVX_CLONES GateResult AttitudeEkf::update(const Eigen::Matrix<double, M, 1>& innov,
                                               const MeasJacobian<M>& H, double r,
                                               double chi2_gate) {
  static_assert(0 <= C0 && N > 0 && C0 + N <= kErrStates, "H's non-zero columns");
  using MatM = Eigen::Matrix<double, M, M>;
  for (int k = 0; k < kErrStates; ++k) {
    if (k < C0 || k >= C0 + N) assert(H.col(k).isZero(0.0));
  }
  // P H^T: only H's columns C0..C0+N-1 contribute.
  Eigen::Matrix<double, kErrStates, M> PHt;
  for (int m = 0; m < M; ++m) {
    ErrVec v = P_.col(C0) * H(m, C0);
    for (int k = C0 + 1; k < C0 + N; ++k) v += P_.col(k) * H(m, k);
    PHt.col(m) = v;
  }
  // S = H P H^T + r I: Eigen's product over all six terms (its order), lower triangle only; a
  // term outside H's columns is -0, which the compiler drops (x + -0 is x for every x).
  MatM S;
  for (int n = 0; n < M; ++n) {
    for (int m = n; m < M; ++m) {
      double t[kErrStates];
      for (int k = 0; k < kErrStates; ++k)
        t[k] = k < C0 || k >= C0 + N ? -0.0 : H(m, k) * PHt(k, n);
      S(m, n) = sum6<M>(m, t) + (m == n ? r : 0.0);
    }
  }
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
  const Eigen::Matrix<double, kErrStates, M> K = chol.solve_gain_rows(PHt);
  // The heading bias, not measured, moves by its covariance with the state: gain Kb = (H C)' S^-1,
  // C' = (I - K H) C and B' = B - Kb H C (the augmented state's update with H_b = 0).
  const Eigen::Matrix<double, M, 3> HC =
      H.template middleCols<N>(C0) * hb_.cov_x.template middleRows<N>(C0);
  const Eigen::Matrix<double, 3, M> Kb =
      chol.solve_gain_rows(Eigen::Matrix<double, 3, M>(HC.transpose()));
  const Mat3 dB = Kb * HC;
  hb_.var -= 0.5 * (dB + dB.transpose());
  hb_.cov_x -= K * HC;
  hb_.value += Kb * innov;
  joseph_update<M, C0, N>(K, H, r);
  inject(K * innov);
  bound_variances();
  g.fused = true;
  return g;
}

template <int M, int C0, int N>
HIPS_AVX_CLONES void AttitudeEkf::joseph_update(const Eigen::Matrix<double, kErrStates, M>& K,
                                                const MeasJacobian<M>& H, double r) {
  // Joseph form P = (I - K H) P (I - K H)^T + K r K^T keeps P symmetric positive definite in
  // finite precision. I - K H is the identity outside columns C0..C0+N-1.
  // Column by column: every coefficient is the same sum of the same products as one at a time.
  Eigen::Matrix<double, kErrStates, N> IKH;  // its columns C0..C0+N-1
  for (int c = 0; c < N; ++c) {
    ErrVec kh = K.col(0) * H(0, C0 + c);
    for (int m = 1; m < M; ++m) kh += K.col(m) * H(m, C0 + c);
    IKH.col(c) = ErrVec::Unit(C0 + c) - kh;
  }
  ErrCov T;  // (I - K H) P, its terms added in the order of c
  for (int j = 0; j < kErrStates; ++j) {
    ErrVec v = IKH.col(0) * P_(C0, j);
    if constexpr (C0 > 0) v.template head<C0>() += P_.col(j).template head<C0>();
    for (int c = 1; c < N; ++c) v += IKH.col(c) * P_(C0 + c, j);
    if constexpr (C0 + N < kErrStates) {
      constexpr int kTail = kErrStates - C0 - N;
      v.template tail<kTail>() += P_.col(j).template tail<kTail>();
    }
    T.col(j) = v;
  }
  // P = T (I - K H)^T + K r K^T, symmetric: its lower triangle (rows j.. of column j) computed
  // and mirrored, so P stays exactly symmetric without averaging.
  const Eigen::Matrix<double, kErrStates, M> Kr = K * r;
  for_each_state([&](auto jc) __attribute__((always_inline)) {
    constexpr int j = decltype(jc)::value;
    constexpr int kRows = kErrStates - j;
    Eigen::Matrix<double, kRows, 1> v = T.col(C0).template tail<kRows>() * IKH(j, 0);
    for (int c = 1; c < N; ++c) v += T.col(C0 + c).template tail<kRows>() * IKH(j, c);
    if constexpr (j < C0 || j >= C0 + N) v += T.col(j).template tail<kRows>();
    for (int m = 0; m < M; ++m) v += Kr.col(m).template tail<kRows>() * K(j, m);
    P_.col(j).template tail<kRows>() = v;
    P_.row(j).template tail<kRows>() = v.transpose();
  });
}

HIPS_AVX_CLONES void AttitudeEkf::inject(const ErrVec& dx) {
  q_ = renormalized(quat_exp(dx.head<3>()) * q_);
  b_ += dx.tail<3>();
}

HIPS_AVX_CLONES GateResult AttitudeEkf::fuse_accel(const Vec3& acc_s, double g, double sigma,
                                                   double chi2_gate) {
  MeasJacobian<3> H;
  const Vec3 h = accel_model(q_, g, &H);
  // Compare directions scaled to g: the norm carries no attitude information.
  const Vec3 z = acc_s * (g / acc_s.norm());
  return update<3, 0, 2>(z - h, H, sigma * sigma, chi2_gate);
}

GateResult AttitudeEkf::fuse_heading(const Vec3& v_s, double heading, double sigma,
                                     double chi2_gate) {
  MeasJacobian<1> H;
  const double h = heading_model(q_, v_s, &H);
  Eigen::Matrix<double, 1, 1> innov;
  innov(0) = wrap_pi(heading - h);
  return update<1, 0, 3>(innov, H, sigma * sigma, chi2_gate);
}

GateResult AttitudeEkf::fuse_biased_heading(const Vec3& v_s, double heading, double r,
                                            double chi2_gate) {
  MeasJacobian<1> H;
  HeadingBias& b = hb_;
  const double innov = wrap_pi(heading - heading_model(q_, v_s, &H) - b.sum());
  // The state augmented by b's parts (H_b = [1 1 1]): cov(x, reading) g, cov(b, reading) cb.
  const ErrVec g = P_ * H.transpose() + b.cov_x.rowwise().sum();
  const Vec3 cb = b.cov_x.transpose() * H.transpose() + b.var.rowwise().sum();
  const double s = (H * g)(0) + cb.sum() + r;
  GateResult res;
  if (!(s > 0.0) || !std::isfinite(innov)) {
    res.test_ratio = 1e9;
    return res;
  }
  res.test_ratio = innov * innov / s / chi2_gate;
  if (!(innov * innov <= chi2_gate * s)) return res;
  // The augmented state's optimal update, the gyro bias's rows too: with b's covariance with the
  // gyro bias kept, a compass that holds still while the heading drifts teaches the bias.
  P_ -= (g * g.transpose()) / s;  // each g_i g_j once: P stays exactly symmetric
  b.cov_x -= (g * cb.transpose()) / s;
  b.var -= (cb * cb.transpose()) / s;
  b.value += cb * (innov / s);
  inject(g * (innov / s));
  bound_variances();
  res.fused = true;
  return res;
}

void AttitudeEkf::set_bias(const Vec3& b, double sigma) {
  b_ = b;
  P_.block<3, 3>(0, 3).setZero();
  P_.block<3, 3>(3, 0).setZero();
  P_.block<3, 3>(3, 3) = Mat3::Identity() * sigma * sigma;
  hb_.cov_x.bottomRows<3>().setZero();
}

void AttitudeEkf::reset_tilt(const Vec3& up_s, double tilt_sigma) {
  q_ = attitude_from_gravity(up_s, heading_of(q_));
  for (int i = 0; i < 2; ++i) {
    P_.row(i).setZero();
    P_.col(i).setZero();
    P_(i, i) = tilt_sigma * tilt_sigma;
    hb_.cov_x.row(i).setZero();
  }
}

void AttitudeEkf::rotate_yaw(double delta, double yaw_sigma) {
  q_ = (Quat(Eigen::AngleAxisd(delta, Vec3::UnitZ())) * q_).normalized();
  P_.row(2).setZero();
  P_.col(2).setZero();
  P_(2, 2) = yaw_sigma * yaw_sigma;
  hb_.cov_x.row(2).setZero();
}

void AttitudeEkf::turn_frame(double delta) {
  const Mat3 R = Eigen::AngleAxisd(delta, Vec3::UnitZ()).toRotationMatrix();
  q_ = (Quat(R) * q_).normalized();
  // The world-frame error turns with the frame (its z part, the heading's, stays).
  P_.block<3, 3>(0, 0) = R * P_.block<3, 3>(0, 0) * R.transpose();
  P_.block<3, 3>(0, 3) = R * P_.block<3, 3>(0, 3);
  P_.block<3, 3>(3, 0) = P_.block<3, 3>(0, 3).transpose();
  hb_.cov_x.topRows<3>() = R * hb_.cov_x.topRows<3>();
}

bool bound_heading_bias_cov(const ErrCov& P, const BiasCross& C, Mat3& B) {
  // [P C; C' B] >= 0 with P > 0 if and only if the Schur complement B - C' P^-1 C >= 0.
  const Eigen::LLT<ErrCov> llt(P);
  if (llt.info() != Eigen::Success) return false;
  const Mat3 explained = C.transpose() * llt.solve(C);
  const Mat3 schur = 0.5 * ((B - explained) + (B - explained).transpose());
  const Eigen::SelfAdjointEigenSolver<Mat3> es(schur);
  const Vec3 lambda = es.eigenvalues();
  if (lambda.minCoeff() >= 0.0) return false;
  const Mat3& V = es.eigenvectors();
  const Mat3 bounded = explained + V * lambda.cwiseMax(0.0).asDiagonal() * V.transpose();
  B = 0.5 * (bounded + bounded.transpose());  // V diag V' is symmetric only to rounding
  return true;
}

bool AttitudeEkf::healthy() const {
  return q_.coeffs().allFinite() && std::abs(q_.norm() - 1.0) < 1e-6 && b_.allFinite() &&
         P_.allFinite() && hb_.value.allFinite() && hb_.var.allFinite() && hb_.cov_x.allFinite();
}

}  // namespace hips::estimation
