// The attitude estimator seen by the navigator: the EKF (default) or the design's complementary
// filter with the Factored Quaternion Algorithm (section 5.5), selectable at start-up.
#pragma once

#include "firmware/estimation/params.hpp"
#include "firmware/estimation/types.hpp"

namespace hips::estimation {

/// What the estimator has done, for logs, the health report and tuning. Plain counters.
struct AttitudeDiagnostics {
  long acc_fused = 0, acc_rejected = 0;
  long mag_fused = 0, mag_rej_norm = 0, mag_rej_dip = 0, mag_rej_rate = 0, mag_rej_unsteady = 0,
       mag_rej_chi2 = 0;
  long zaru_fused = 0, zaru_rejected = 0, yaw_fixes = 0;
  double last_acc_ratio = 0.0, last_mag_ratio = 0.0;  ///< test ratios (> 1 rejected)
  bool mag_reference_set = false;
  double mag_ref_norm_ut = 0.0, mag_ref_dip_rad = 0.0;
};

/// Statistics of the gyro over a standstill window (sensor frame, rad/s).
struct StillWindow {
  Vec3 gyr_mean = Vec3::Zero();
  Vec3 gyr_std = Vec3::Zero();
  double duration_s = 0.0;
};

class AttitudeEstimator {
 public:
  virtual ~AttitudeEstimator() = default;
  /// Starts from averaged readings: gravity (required), gyro bias and field (may be nullptr),
  /// and a known heading of the body x axis (rad, nullptr when unknown).
  virtual void initialize(const Vec3& acc_mean, const StillWindow* still, const Vec3* mag_mean,
                          const double* yaw) = 0;
  virtual bool initialized() const = 0;
  virtual void on_imu(const ImuSample& s, double dt) = 0;
  virtual void on_mag(const MagSample& m, double dt) = 0;
  /// The wearer has been standing still over this window: the gyro reads its bias.
  virtual void on_still(const StillWindow& w) = 0;
  /// The wearer has walked `metres` (a counted step): the place, and what disturbs the
  /// compass there, has changed.
  virtual void on_walked(double /*metres*/) {}
  /// An external heading fix of the body x axis (an RFID pass pair), rad and 1-sigma rad.
  virtual void fuse_yaw(double yaw, double sigma) = 0;
  /// Adds `delta` to the heading (rad) with its 1-sigma.
  virtual void correct_yaw(double delta, double sigma) = 0;
  /// Turns the estimate about the vertical by `delta` (rad), keeping its yaw uncertainty: the
  /// body frame's heading was referred to the wrong axis (an estimated mounting).
  virtual void rotate_heading(double delta) = 0;
  /// The offset between the compass's north and the heading's frame, measured without the
  /// compass (the gait's mounting, once locked): rad and its 1-sigma. Filters that learn the
  /// offset take the first such measurement after their initialisation and after each
  /// rotate_heading (a refined mounting); others ignore it.
  virtual void anchor_compass_frame(double /*offset*/, double /*sigma*/) {}
  virtual Quat q_ws() const = 0;
  virtual double yaw_var() const = 0;
  /// Diagonals of the attitude error covariance (rad^2, world frame) and of the bias's.
  virtual Vec3 attitude_var() const = 0;
  virtual Vec3 bias_var() const = 0;
  virtual Vec3 gyro_bias() const = 0;
  virtual const AttitudeDiagnostics& diagnostics() const = 0;
  virtual bool healthy() const = 0;
};

}  // namespace hips::estimation
