// Attitude EKF and complementary filter: exact cases, invariants, gates.
#include <gtest/gtest.h>

#include <random>

#include "firmware/estimation/attitude_filter.hpp"
#include "firmware/estimation/complementary_filter.hpp"
#include "tests/estimation/test_support.hpp"

namespace hips::estimation {
namespace {

using test::angle_between;

const Vec3 kField_w(0.0, 24.0, -41.6);  // 48 uT, dip 60 deg, magnetic north = +y

struct Truth {
  Quat q = Quat::Identity();
  Vec3 bias = Vec3(0.004, -0.006, 0.005);  // rad/s, ~0.3 deg/s per axis
};

ImuSample sample(const Truth& tr, int64_t t_us, const Vec3& omega_s, std::mt19937_64& rng,
                 double acc_noise = 0.01, double gyr_noise = 0.0015) {
  std::normal_distribution<double> n(0.0, 1.0);
  ImuSample s;
  s.t_us = t_us;
  s.acc = tr.q.conjugate() * Vec3(0, 0, kGravity) + acc_noise * Vec3(n(rng), n(rng), n(rng));
  s.gyr = omega_s + tr.bias + gyr_noise * Vec3(n(rng), n(rng), n(rng));
  s.has_acc = s.has_gyr = true;
  return s;
}

TEST(AttitudeEkf, ConstantRateIntegratesExactly) {
  AttitudeEkf ekf;
  ekf.initialize(Quat::Identity(), Vec3::Zero(), 0.01, 0.01, 0.01);
  const Vec3 w(0.0, 0.0, 0.5);  // rad/s about z
  for (int i = 0; i < 1000; ++i) ekf.predict(w, 0.01, 1e-4, 1e-6);
  // 10 s at 0.5 rad/s = 5 rad
  EXPECT_NEAR(wrap_pi(heading_of(ekf.q()) - wrap_pi(5.0)), 0.0, 1e-9);
  EXPECT_NEAR(ekf.q().norm(), 1.0, 1e-12);
  // Any sample rate gives the same answer: dt from timestamps.
  AttitudeEkf fast;
  fast.initialize(Quat::Identity(), Vec3::Zero(), 0.01, 0.01, 0.01);
  for (int i = 0; i < 5000; ++i) fast.predict(w, 0.002, 1e-4, 1e-6);
  EXPECT_NEAR(angle_between(ekf.q(), fast.q()), 0.0, 1e-9);
}

TEST(AttitudeFilter, StaticUnitLevelsAndLearnsTheGyroBias) {
  AttitudeSettings s;
  AttitudeFilter f(s);
  Truth tr;
  tr.q =
      Quat(Eigen::AngleAxisd(0.1, Vec3::UnitX())) * Quat(Eigen::AngleAxisd(-0.05, Vec3::UnitY()));
  std::mt19937_64 rng(1);
  ImuSample first = sample(tr, 0, Vec3::Zero(), rng);
  f.initialize(first.acc, nullptr, nullptr, nullptr);
  for (int i = 1; i < 6000; ++i) {
    const ImuSample x = sample(tr, i * 10000, Vec3::Zero(), rng);
    f.on_imu(x, 0.01);
    if (i % 50 == 0) {
      StillWindow w;
      w.gyr_mean = tr.bias;  // the mean a standstill gives
      w.gyr_std = Vec3::Constant(0.0015);
      w.duration_s = 0.5;
      f.on_still(w);
    }
  }
  const Vec3 up_est = f.q_ws().conjugate() * Vec3::UnitZ();
  const Vec3 up_true = tr.q.conjugate() * Vec3::UnitZ();
  EXPECT_LT(std::acos(std::min(1.0, up_est.dot(up_true))) * kRadToDeg, 0.3);
  EXPECT_LT((f.gyro_bias() - tr.bias).norm() * kRadToDeg, 0.02);
  EXPECT_TRUE(test::symmetric_positive_definite<6>(f.ekf().P()));
}

TEST(AttitudeFilter, TurningOnTheSpotIsNotTakenForBias) {
  AttitudeSettings s;
  AttitudeFilter f(s);
  Truth tr;
  std::mt19937_64 rng(2);
  f.initialize(Vec3(0, 0, kGravity), nullptr, nullptr, nullptr);
  f.on_imu(sample(tr, 10000, Vec3::Zero(), rng), 0.01);
  const Vec3 bias_before = f.gyro_bias();
  StillWindow w;
  w.gyr_mean = tr.bias + Vec3(0, 0, 60.0 * kDegToRad);  // standing, turning at 60 deg/s
  w.gyr_std = Vec3::Constant(0.01);
  w.duration_s = 0.5;
  for (int i = 0; i < 20; ++i) f.on_still(w);
  EXPECT_LT((f.gyro_bias() - bias_before).norm(), 1e-9);
  EXPECT_EQ(f.diagnostics().zaru_fused, 0);
  EXPECT_EQ(f.diagnostics().zaru_rejected, 20);
}

// Fast hand rotation (up to ~500 deg/s, all axes) for 20 s, then a rest at which the gyro reads a
// bias 0.05 deg/s per axis off the one it had in the motion (its linear-acceleration sensitivity
// in another orientation). The standstills must learn that bias without turning the attitude:
// issue 12's heading errors after fast rotations followed by rests.
TEST(AttitudeFilter, AStandstillAfterFastMotionUpdatesTheBiasNotTheAttitude) {
  AttitudeSettings s;
  AttitudeFilter f(s);
  Truth tr;
  std::mt19937_64 rng(5);
  const double dt = 0.005;
  StillWindow start;
  start.gyr_mean = tr.bias;
  start.gyr_std = Vec3::Constant(0.0015);
  start.duration_s = 10.0;
  f.initialize(Vec3(0, 0, kGravity), &start, nullptr, nullptr);
  int64_t t_us = 0;
  for (int i = 1; i <= 4000; ++i) {  // 20 s of fast rotation
    const double t = i * dt;
    const Vec3 w(5.0 * std::sin(2.1 * t), 4.0 * std::sin(3.3 * t + 1.0),
                 6.0 * std::sin(1.7 * t + 2.0));
    tr.q = (tr.q * quat_exp(w * dt)).normalized();
    t_us = i * 5000;
    f.on_imu(sample(tr, t_us, w, rng), dt);
  }
  tr.bias += Vec3::Constant(0.05 * kDegToRad);
  double turned = 0.0;
  for (int k = 0; k < 10; ++k) {  // a 5 s rest: half-second standstill windows
    for (int i = 0; i < 100; ++i) {
      t_us += 5000;
      f.on_imu(sample(tr, t_us, Vec3::Zero(), rng), dt);
    }
    StillWindow w;
    w.gyr_mean = tr.bias;
    w.gyr_std = Vec3::Constant(0.0015);
    w.duration_s = 0.5;
    const Quat before = f.q_ws();
    f.on_still(w);
    turned += angle_between(before, f.q_ws());
  }
  EXPECT_LT(turned * kRadToDeg, 1e-6);
  EXPECT_LT((f.gyro_bias() - tr.bias).norm() * kRadToDeg, 0.02);
  EXPECT_EQ(f.diagnostics().zaru_fused, 10);
  EXPECT_TRUE(test::symmetric_positive_definite<6>(f.ekf().P()));
}

// Rotates about world z at 20 deg/s with the magnetometer; then a disturbance of 15 uT appears.
TEST(AttitudeFilter, MagnetometerHoldsHeadingAndItsGatesRejectADisturbance) {
  AttitudeSettings s;
  AttitudeFilter f(s);
  Truth tr;
  tr.bias = Vec3(0.0, 0.0, 0.01);  // 0.57 deg/s on z, unknown to the filter
  std::mt19937_64 rng(3);
  std::normal_distribution<double> n(0.0, 1.0);
  const double yaw0 = 0.7;
  tr.q = Quat(Eigen::AngleAxisd(yaw0, Vec3::UnitZ()));
  const Vec3 m0 = tr.q.conjugate() * kField_w;
  f.initialize(tr.q.conjugate() * Vec3(0, 0, kGravity), nullptr, &m0, nullptr);
  EXPECT_NEAR(wrap_pi(heading_of(f.q_ws()) - yaw0), 0.0, 0.01);
  double max_err_disturbed = 0.0;
  const Vec3 rate(0, 0, 20.0 * kDegToRad);
  for (int i = 1; i < 12000; ++i) {  // 120 s at 100 Hz
    const double t = i * 0.01;
    // Turn for 5 s, hold for 5 s, repeatedly.
    const bool turning = (static_cast<int>(t / 5.0) % 2) == 0;
    const Vec3 w = turning ? rate : Vec3::Zero();
    tr.q = (tr.q * quat_exp(w * 0.01)).normalized();
    f.on_imu(sample(tr, i * 10000, w, rng), 0.01);
    if (i % 2 == 0) {
      Vec3 field = kField_w;
      const bool disturbed = t > 60.0 && t < 90.0;
      if (disturbed) field += Vec3(15.0, 0.0, 0.0);  // a steel cabinet beside the wearer
      MagSample m;
      m.t_us = i * 10000;
      m.mag = tr.q.conjugate() * field + 0.3 * Vec3(n(rng), n(rng), n(rng));
      f.on_mag(m, 0.02);
      if (disturbed)
        max_err_disturbed =
            std::max(max_err_disturbed, std::abs(wrap_pi(heading_of(f.q_ws()) - heading_of(tr.q))));
    }
  }
  // The undisturbed magnetometer has kept the heading despite the z bias...
  EXPECT_LT(std::abs(wrap_pi(heading_of(f.q_ws()) - heading_of(tr.q))) * kRadToDeg, 2.0);
  // ...and the 15 uT disturbance (an 18 deg compass error) did not pull it.
  // (5 deg leaves room for the gyro's own drift over the 30 s with a partly learnt 0.57 deg/s
  // bias; a compass that got through would pull towards 18 deg.)
  EXPECT_LT(max_err_disturbed * kRadToDeg, 5.0);
  EXPECT_GT(f.diagnostics().mag_rej_norm + f.diagnostics().mag_rej_dip, 10);
  EXPECT_GT(f.diagnostics().mag_fused, 50);
}

TEST(AttitudeFilter, LongRandomMotionKeepsInvariants) {
  AttitudeSettings s;
  AttitudeFilter f(s);
  Truth tr;
  std::mt19937_64 rng(4);
  std::normal_distribution<double> n(0.0, 1.0);
  f.initialize(Vec3(0, 0, kGravity), nullptr, nullptr, nullptr);
  Vec3 w = Vec3::Zero();
  for (int i = 1; i < 60000; ++i) {  // 10 minutes
    w = 0.995 * w + 0.05 * Vec3(n(rng), n(rng), n(rng));
    tr.q = (tr.q * quat_exp(w * 0.01)).normalized();
    ImuSample x = sample(tr, i * 10000, w, rng, 0.3, 0.003);
    f.on_imu(x, 0.01);
    if (i % 4 == 0) {
      MagSample m{i * 10000, tr.q.conjugate() * kField_w};
      f.on_mag(m, 0.04);
    }
    if (i % 1000 == 0) {
      ASSERT_TRUE(f.healthy()) << "at sample " << i;
      ASSERT_NEAR(f.q_ws().norm(), 1.0, 1e-9);
      ASSERT_TRUE(test::symmetric_positive_definite<6>(f.ekf().P())) << f.ekf().P();
    }
  }
  EXPECT_LT(angle_between(f.q_ws(), tr.q) * kRadToDeg, 5.0);
}

TEST(ComplementaryFilter, FqaRecoversAKnownAttitude) {
  const Quat q = Quat(Eigen::AngleAxisd(1.1, Vec3::UnitZ())) *
                 Quat(Eigen::AngleAxisd(0.3, Vec3::UnitY())) *
                 Quat(Eigen::AngleAxisd(-0.4, Vec3::UnitX()));
  const Vec3 a = q.conjugate() * Vec3(0, 0, kGravity);
  const Vec3 m = q.conjugate() * kField_w;
  EXPECT_LT(angle_between(fqa_attitude(a, &m, 0.0, 0.0), q), 1e-6);
}

TEST(ComplementaryFilter, TracksARotatingUnit) {
  AttitudeSettings s;
  ComplementaryFilter f(s, ComplementarySettings{});
  Truth tr;
  tr.bias.setZero();
  std::mt19937_64 rng(5);
  const Vec3 m0 = kField_w;
  f.initialize(Vec3(0, 0, kGravity), nullptr, &m0, nullptr);
  const Vec3 w(0, 0, 0.3);
  for (int i = 1; i < 3000; ++i) {
    tr.q = (tr.q * quat_exp(w * 0.01)).normalized();
    MagSample m{i * 10000, tr.q.conjugate() * kField_w};
    f.on_mag(m, 0.01);
    f.on_imu(sample(tr, i * 10000, w, rng), 0.01);
  }
  EXPECT_LT(angle_between(f.q_ws(), tr.q) * kRadToDeg, 1.0);
}

}  // namespace
}  // namespace hips::estimation
