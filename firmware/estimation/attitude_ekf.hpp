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

/// A bias in a heading reading made of three parts that add (the compass's: a local one, the
/// place's, and the offset between the compass's north and the heading's frame, see
/// AttitudeFilter), kept beside the state: their estimates, their covariance and their
/// covariances with the heading (world-z angle) error.
struct HeadingBias {
  static constexpr int kLocal = 0, kPlace = 1, kFrame = 2;
  Vec3 value = Vec3::Zero();
  Mat3 var = Mat3::Zero();
  Vec3 cov_yaw = Vec3::Zero();
  double sum() const { return value.sum(); }
};

/// Makes the covariance of [heading error, b] (heading variance p, covariances c, b's covariance
/// B) positive semidefinite with the least change: B's negative eigenvalues to zero, c's part
/// along B's null directions to zero, and c scaled so that its Schur complement c' B^+ c stays
/// within p. Returns whether anything changed.
bool bound_heading_bias_cov(double p, Vec3& c, Mat3& B);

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
  /// The same reading offset by a bias b (the state augmented by b's parts: reading = heading of
  /// v_s + b_1 + b_2 + white noise of variance r); updates b, its covariances too.
  GateResult fuse_biased_heading(const Vec3& v_s, double heading, double r, double chi2_gate,
                                 HeadingBias* b);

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
  Vec3 rate_ = Vec3::Zero();
  Quat dq_ = Quat::Identity();
};

}  // namespace hips::estimation
