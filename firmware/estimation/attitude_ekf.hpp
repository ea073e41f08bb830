// The seed's quaternion EKF (section 3.2) as a multiplicative EKF: nominal state q_ws (unit
// quaternion) and gyro bias b (sensor frame, rad/s); 6-dof error state (see measurement_models).
// Fixed-size, allocation-free. Gating policy lives in AttitudeFilter; this class is the math.
#pragma once

#include "firmware/estimation/measurement_models.hpp"

namespace hips::estimation {

/// Outcome of one measurement update (PX4 semantics: test_ratio = d^2 / chi2 gate; > 1 rejected).
struct GateResult {
  double test_ratio = 0.0;
  bool fused = false;
};

/// Covariance of the error state (attitude, gyro bias) with a heading bias's three parts.
using BiasCross = Eigen::Matrix<double, kErrStates, 3>;

/// A bias in a heading reading made of three parts that add (the compass's: a local one, the
/// place's, and the offset between the compass's north and the heading's frame, see
/// AttitudeFilter), the state augmented by them: their estimates, their covariance and their
/// covariances with the error state (the gyro bias's too, so that a reading corrects the bias
/// consistently: an exact 9-state filter at the cost of this 6x3 block).
struct HeadingBias {
  static constexpr int kLocal = 0, kPlace = 1, kFrame = 2;
  Vec3 value = Vec3::Zero();
  Mat3 var = Mat3::Zero();
  BiasCross cov_x = BiasCross::Zero();
  double sum() const { return value.sum(); }
};

/// Makes the joint covariance [P C; C' B] of the error state and a heading bias positive
/// semidefinite (rounding) with the least change to B: B's part not explained by C, its Schur
/// complement B - C' P^-1 C, loses its negative eigenvalues. Returns whether anything changed.
bool bound_heading_bias_cov(const ErrCov& P, const BiasCross& C, Mat3& B);

class AttitudeEkf {
 public:
  void initialize(const Quat& q_ws, const Vec3& bias, double tilt_sigma, double yaw_sigma,
                  double bias_sigma);

  /// q_k = q_{k-1} (x) exp((w - b) dt), the exponential to rounding (the design's Phi =
  /// exp(Omega dt) with docs/math.md section 2.2's corrected Omega). Covariance: Phi P Phi^T + Q
  /// with dtheta' = -R db. scale_q: variance (rad^2) an axis's angle error gains per radian it
  /// turns through (gyro scale factor and misalignment); 0 for none.
  void predict(const Vec3& gyr_s, double dt, double gyro_noise, double bias_rw,
               double scale_q = 0.0);
  /// Covariance only (no gyro): attitude held, uncertainty grows as with a gyro of that noise.
  void predict_without_gyro(double dt, double rate_sigma);

  GateResult fuse_accel(const Vec3& acc_s, double g, double sigma, double chi2_gate);
  /// Heading of sensor vector v_s in the world equals `heading` (rad) with 1-sigma `sigma`.
  GateResult fuse_heading(const Vec3& v_s, double heading, double sigma, double chi2_gate);
  /// The same reading offset by the heading bias b (reading = heading of v_s + b's parts + white
  /// noise of variance r); updates the state and b.
  GateResult fuse_biased_heading(const Vec3& v_s, double heading, double r, double chi2_gate);

  /// Sets the bias and its uncertainty directly (a standstill average).
  void set_bias(const Vec3& b, double sigma);
  /// Replaces roll and pitch keeping yaw, with the given tilt uncertainty.
  void reset_tilt(const Vec3& up_s, double tilt_sigma);
  /// Rotates the attitude about world z by `delta` (rad) and sets the yaw uncertainty.
  void rotate_yaw(double delta, double yaw_sigma);
  /// Turns the heading's frame about world z by `delta` (rad): the same attitude seen from a
  /// frame turned by -delta, so the error covariance turns with it and nothing is lost.
  void turn_frame(double delta);

  /// The bias-corrected rate (rad/s) and the rotation exp((w - b) dt) of the last predict().
  const Vec3& last_rate() const { return rate_; }
  const Quat& last_increment() const { return dq_; }
  const Quat& q() const { return q_; }
  const Vec3& bias() const { return b_; }
  const ErrCov& P() const { return P_; }
  /// The heading bias the state is augmented by (zero with no variance until it is set); every
  /// update and prediction keeps its covariances with the state.
  HeadingBias& heading_bias() { return hb_; }
  const HeadingBias& heading_bias() const { return hb_; }
  /// Variance of the heading (rad^2): the world-z error.
  double yaw_var() const { return P_(2, 2); }
  bool healthy() const;

 private:
  /// Measurement update with noise r I; H is exactly zero outside its columns C0..C0+N-1.
  template <int M, int C0, int N>
  GateResult update(const Eigen::Matrix<double, M, 1>& innov, const MeasJacobian<M>& H, double r,
                    double chi2_gate);
  template <int M, int C0, int N>
  void joseph_update(const Eigen::Matrix<double, kErrStates, M>& K, const MeasJacobian<M>& H,
                     double r);
  void inject(const ErrVec& dx);
  void bound_variances();

  Quat q_ = Quat::Identity();
  Vec3 b_ = Vec3::Zero();
  ErrCov P_ = ErrCov::Identity();
  HeadingBias hb_;
  Vec3 rate_ = Vec3::Zero();
  Quat dq_ = Quat::Identity();
};

}  // namespace hips::estimation
