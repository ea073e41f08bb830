// The seed's alternative attitude estimator (section 5.5): a complementary filter that blends the
// gyro-propagated ("dynamic") quaternion with the "static" quaternion of the Factored Quaternion
// Algorithm (FQA: Yun, Bachmann, McGhee 2008) computed from the accelerometer and magnetometer.
// Selected with `attitude = "complementary"`; the EKF is the default.
#pragma once

#include "firmware/estimation/attitude_estimator.hpp"

namespace hips::estimation {

/// FQA in this project's frames (ENU, q_ws sensor -> world). The attitude is factored as
/// q = q_azimuth(z) (x) q_elevation(y) (x) q_roll(x): elevation and roll from gravity, azimuth
/// from the levelled field. `mag` may be nullptr: the azimuth is then `yaw_if_no_mag`.
/// Singular at elevation +-90 deg (the sensor x axis vertical), as the FQA is.
Quat fqa_attitude(const Vec3& acc_s, const Vec3* mag_s, double declination_rad,
                  double yaw_if_no_mag);

struct ComplementarySettings {
  double time_constant_s = 2.0;  ///< blend towards the static quaternion with this time constant
  double acc_gate_mps2 = 0.8;  ///< use the static quaternion only when |‖a‖ - g| is below this
  double mag_norm_gate_rel = 0.1;
  double bias_time_constant_s = 2.0;  ///< gyro bias as a running mean while standing still
};

class ComplementaryFilter final : public AttitudeEstimator {
 public:
  ComplementaryFilter(const AttitudeSettings& a, const ComplementarySettings& c) : a_(a), c_(c) {}
  void initialize(const Vec3& acc_mean, const StillWindow* still, const Vec3* mag_mean,
                  const double* yaw) override;
  bool initialized() const override { return initialized_; }
  void on_imu(const ImuSample& s, double dt) override;
  void on_mag(const MagSample& m, double dt) override;
  void on_still(const StillWindow& w) override;
  void fuse_yaw(double yaw, double sigma) override;
  void correct_yaw(double delta, double sigma) override;
  void rotate_heading(double delta) override;
  Quat q_ws() const override { return q_; }
  double yaw_var() const override { return yaw_var_; }
  Vec3 attitude_var() const override { return Vec3(0.0, 0.0, yaw_var_); }  ///< tilt: not modelled
  Vec3 bias_var() const override { return Vec3::Zero(); }
  Vec3 gyro_bias() const override { return bias_; }
  const AttitudeDiagnostics& diagnostics() const override { return diag_; }
  bool healthy() const override;

 private:
  AttitudeSettings a_;
  ComplementarySettings c_;
  bool initialized_ = false;
  Quat q_ = Quat::Identity();
  Vec3 bias_ = Vec3::Zero();
  Vec3 last_mag_ = Vec3::Zero();
  bool have_mag_ = false;
  double yaw_var_ = 1.0;
  AttitudeDiagnostics diag_;
};

}  // namespace hips::estimation
