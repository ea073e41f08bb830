// The default attitude estimator: AttitudeEkf plus the gates and the bookkeeping around it
// (accelerometer low-pass in a gyro-integrated frame, magnetometer reference and disturbance
// gates, zero-rate updates at standstill).
#pragma once

#include "firmware/estimation/attitude_ekf.hpp"
#include "firmware/estimation/attitude_estimator.hpp"
#include "firmware/estimation/period_exp.hpp"
#include "firmware/estimation/ring_buffer.hpp"

namespace hips::estimation {

class AttitudeFilter final : public AttitudeEstimator {
 public:
  explicit AttitudeFilter(const AttitudeSettings& s) : s_(s) {}

  void initialize(const Vec3& acc_mean, const StillWindow* still, const Vec3* mag_mean,
                  const double* yaw) override;
  bool initialized() const override { return initialized_; }
  void on_imu(const ImuSample& s, double dt) override;
  void on_mag(const MagSample& m, double dt) override;
  void on_still(const StillWindow& w) override;
  void on_walked(double metres) override {
    walked_m_ += metres;
    since_step_s_ = 0.0;
  }
  void fuse_yaw(double yaw, double sigma) override;
  void correct_yaw(double delta, double sigma) override;
  void rotate_heading(double delta) override;
  void anchor_compass_frame(double offset, double sigma) override;
  Quat q_ws() const override { return ekf_.q(); }
  double yaw_var() const override { return ekf_.yaw_var(); }
  Vec3 attitude_var() const override { return ekf_.P().diagonal().head<3>(); }
  Vec3 bias_var() const override { return ekf_.P().diagonal().tail<3>(); }
  Vec3 gyro_bias() const override { return ekf_.bias(); }
  const AttitudeDiagnostics& diagnostics() const override { return diag_; }
  bool healthy() const override { return ekf_.healthy(); }
  const AttitudeEkf& ekf() const { return ekf_; }
  const HeadingBias& compass_bias() const { return ekf_.heading_bias(); }

 private:
  struct MagPoint {
    double t_s;  ///< seconds since the first mag sample (relative, small: safe in a double)
    Vec3 m_w;
  };
  /// on_imu's and on_mag's work (not virtual: they come as AVX clones, see avx_clones.hpp).
  void step(const ImuSample& s, double dt);
  void step(const MagSample& m, double dt);
  void learn_reference(const Vec3& m_w);
  /// Turns the heading onto the compass's (field m_w in the world frame, averaged).
  void heading_from_compass(const Vec3& m_w);
  /// The compass bias's change since the last update: distance walked, orientation turned.
  void decorrelate_compass_bias();
  /// Keeps [state, compass bias] a covariance (rounding).
  void bound_compass_bias_cov();
  /// The heading's frame turned by delta: the field's world-frame history with it.
  void turn_field_history(double delta);
  bool field_steady() const;
  /// The gyro's drift since the start is still below a compass reading's error indoors.
  bool gyro_holds_heading() const;
  /// Mean world-frame field of the samples within `span` before `t_end` (at least one).
  Vec3 field_mean(double t_end, double span) const;
  double motion_spread_ut() const;  ///< the gates' allowance for a turning sensor

  AttitudeSettings s_;
  AttitudeEkf ekf_;
  PeriodDecay hold_exp_, acc_lp_exp_;  ///< the rate hold's and the accel low-pass's decay factors
  bool initialized_ = false;
  bool yaw_known_ = false;
  bool frame_learnt_ = false;    ///< the compass's offset from the heading's frame is a state
  bool frame_anchored_ = false;  ///< ... and the gait has measured it since the heading turned
  double given_yaw_var_ = 0.0;   ///< the heading's variance at the start (the gyro's drift adds)
  bool has_gyro_ = false;
  Quat q_gyro_ = Quat::Identity();  ///< gyro-only integration: the frame the accel is filtered in
  Quat q_last_mag_ = Quat::Identity();  ///< the attitude at the last compass update
  Vec3 acc_lp_ = Vec3::Zero();          ///< low-passed specific force in that frame
  double motion_var_ = 0.0;    ///< low-passed squared deviation of the specific force from acc_lp_
  double since_step_s_ = 1e9;  ///< since the navigator last counted a step
  Vec3 still_up_s_ = Vec3::UnitZ();  ///< the up direction (sensor frame) at the last standstill
  double since_acc_update_s_ = 0.0;
  double since_mag_update_s_ = 0.0;
  double rate_hold_rad_s_ = 0.0;  ///< recent peak rotation rate (decays over mag_stable_window_s)
  double mag_clock_s_ = 0.0;
  double walked_m_ = 0.0;  ///< distance walked since the compass bias was last decorrelated
  RingBuffer<MagPoint, 1024> mag_hist_;
  Vec3 ref_sum_ = Vec3::Zero();
  int ref_count_ = 0;
  AttitudeDiagnostics diag_;
};

}  // namespace hips::estimation
