// Attitude EKF and complementary filter: exact cases, invariants, gates.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <utility>

#include <Eigen/Eigenvalues>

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

// ---- Staged fast rotations followed by rests (issue 12; tools/attitude/stage.py) ------------

// A hand-turned IMU sampled at BROAD's 285.7 Hz: 20 s at rest, then cycles of fast rotation
// (all axes, ~500 deg/s, with a net spin about the sensor's z so that the gyro's scale error
// turns into heading) each followed by a rest. The gyro has a 0.3 % scale error on z and a
// bias; the magnetometer lags the gyro by a sample, holds every third and has 1 uT of white
// noise per axis (BROAD's); `translate` adds hand translations of 0.2 m at 1.7-2.3 Hz.
struct StagedResult {
  double rest_heading_max_deg = 0.0;  ///< worst |heading error| at the end of a rest
  double motion_heading_rms_deg = 0.0;
  double motion_tilt_rms_deg = 0.0;
  AttitudeDiagnostics diag;
};

// `place_bias_rad` turns the field of the place about the vertical (the compass's heading is
// wrong by that, and stays so however the unit turns): the heading errors are then measured
// against the compass's heading. `z_scale` is the gyro's scale factor on z.
StagedResult staged_fast_rotations(bool translate, unsigned seed, double place_bias_rad = 0.0,
                                   double z_scale = 1.003) {
  constexpr double kDt = 0.0035;
  constexpr int kLag = 1;
  const Mat3 scale = Vec3(1.001, 0.999, z_scale).asDiagonal();
  const Vec3 field_w = Quat(Eigen::AngleAxisd(place_bias_rad, Vec3::UnitZ())) * kField_w;
  const Vec3 bias(0.003, -0.002, 0.004);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0.0, 1.0);
  const auto noise = [&](double sigma) -> Vec3 { return sigma * Vec3(n(rng), n(rng), n(rng)); };
  AttitudeFilter f{AttitudeSettings{}};
  Quat q = Quat(Eigen::AngleAxisd(0.4, Vec3::UnitZ()));
  Quat q_hist[kLag + 1] = {q, q};
  StillWindow still;
  still.gyr_mean = bias;
  still.gyr_std = Vec3::Constant(0.002);
  still.duration_s = 20.0;
  const Vec3 m0 = q.conjugate() * field_w;
  f.initialize(q.conjugate() * Vec3(0, 0, kGravity), &still, &m0, nullptr);
  Vec3 mag_held = m0;
  StagedResult r;
  double sum_h = 0.0, sum_t = 0.0;
  double n_motion = 0.0;
  const double phase = 0.5 * seed;
  int64_t t_us = 0;
  for (int cycle = 0; cycle < 3; ++cycle) {
    for (int i = 0; i < 4500; ++i) {  // 10 s of motion, then 8 s of rest
      const double t = i * kDt;
      const bool moving = i < 2857;
      const double env = moving ? std::min(1.0, std::min(t, 10.0 - t) / 0.5) : 0.0;
      const Vec3 w = env * Vec3(6.0 * std::sin(2.1 * t + phase), 5.0 * std::sin(3.3 * t + 1.0),
                                1.5 + 4.0 * std::sin(1.7 * t + 2.0 + phase));
      q = (q * quat_exp(w * kDt)).normalized();
      for (int k = kLag; k > 0; --k) q_hist[k] = q_hist[k - 1];
      q_hist[0] = q;
      Vec3 a_w(0, 0, kGravity);
      if (translate) {
        const double c = 0.2 * env;
        a_w += Vec3(-c * std::pow(2 * kPi * 1.7, 2) * std::sin(2 * kPi * 1.7 * t),
                    -c * std::pow(2 * kPi * 2.3, 2) * std::sin(2 * kPi * 2.3 * t + 1.0),
                    -c * std::pow(2 * kPi * 2.0, 2) * std::sin(2 * kPi * 2.0 * t + 2.0));
      }
      t_us += 3500;
      ImuSample x;
      x.t_us = t_us;
      x.gyr = scale * w + bias + noise(0.002);
      x.acc = q.conjugate() * a_w + noise(0.02);
      x.has_acc = x.has_gyr = true;
      f.on_imu(x, kDt);
      MagSample m;
      m.t_us = t_us;
      // A slower magnetometer, held: every third sample repeats the one before (BROAD: 29 %).
      if (i % 3 != 0) mag_held = q_hist[kLag].conjugate() * field_w + noise(1.0);
      m.mag = mag_held;
      f.on_mag(m, kDt);
      if (!moving && (i - 2857) % 143 == 142) {
        still.duration_s = 0.5;
        f.on_still(still);
      }
      const Quat e = f.q_ws() * q.conjugate();
      const double h_err =
          std::abs(wrap_pi(heading_of(f.q_ws()) - heading_of(q) + place_bias_rad)) * kRadToDeg;
      if (moving && env == 1.0) {
        const Vec3 up_err = e * Vec3::UnitZ();
        sum_h += h_err * h_err;
        sum_t += std::pow(std::acos(std::min(1.0, up_err.z())) * kRadToDeg, 2);
        ++n_motion;
      }
      if (i == 4499) r.rest_heading_max_deg = std::max(r.rest_heading_max_deg, h_err);
    }
  }
  r.motion_heading_rms_deg = std::sqrt(sum_h / n_motion);
  r.motion_tilt_rms_deg = std::sqrt(sum_t / n_motion);
  r.diag = f.diagnostics();
  return r;
}

// A steady field read by a noisy magnetometer (BROAD's: 1 uT per axis and sample, so single
// samples stray 3-4 uT from the mean) is steady: the steadiness gate judges 0.1 s means.
TEST(AttitudeFilter, ANoisySteadyFieldIsFusedAtRest) {
  AttitudeFilter f{AttitudeSettings{}};
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n(0.0, 1.0);
  f.initialize(Vec3(0, 0, kGravity), nullptr, &kField_w, nullptr);
  for (int i = 1; i <= 8572; ++i) {  // 30 s at 285.7 Hz
    ImuSample x;
    x.t_us = i * 3500;
    x.acc = Vec3(0, 0, kGravity);
    x.has_acc = x.has_gyr = true;
    f.on_imu(x, 0.0035);
    MagSample m{x.t_us, kField_w + Vec3(n(rng), n(rng), n(rng))};
    f.on_mag(m, 0.0035);
  }
  const AttitudeDiagnostics& d = f.diagnostics();
  std::printf("noisy steady field: %ld fused, %ld unsteady, %ld dip, %ld rate\n", d.mag_fused,
              d.mag_rej_unsteady, d.mag_rej_dip, d.mag_rej_rate);
  EXPECT_GE(d.mag_fused, 55);  // of 59 updates (one per 0.5 s after the first second)
}

// Heading through fast rotations and at the rests after them: the compass keeps it (its
// direction is informative at any rate: its gates and weight allow for the lag's spread and for
// an error that decorrelates as the sensor turns), so the heading is within 1 deg at the end of
// every rest. Before issue 12's fix a third of the updates were refused as unsteady (single
// noisy samples) and the rest weighted the compass as one reading per minute: up to 1.9 deg.
TEST(AttitudeFilter, HeadingHoldsThroughFastRotationsAndTheRestsAfterThem) {
  for (const unsigned seed : {1u, 2u, 3u}) {
    const StagedResult r = staged_fast_rotations(false, seed);
    std::printf(
        "seed %u: heading at rest ends <= %.2f deg, in motion rms %.2f deg, tilt %.2f; "
        "mag fused %ld, dip %ld, unsteady %ld, rate %ld\n",
        seed, r.rest_heading_max_deg, r.motion_heading_rms_deg, r.motion_tilt_rms_deg,
        r.diag.mag_fused, r.diag.mag_rej_dip, r.diag.mag_rej_unsteady, r.diag.mag_rej_rate);
    EXPECT_LT(r.rest_heading_max_deg, 1.0) << seed;
    EXPECT_LT(r.motion_heading_rms_deg, 1.5) << seed;
  }
}

// The compass's error fixed to the place (steel, wiring: 4 deg here) is the same before and
// after the unit turns at one place, so the readings at a rest after fast rotations correct
// the gyro's scale error (1 % on z: degrees over each motion) from the bias learnt before:
// the heading returns to the compass's within 1.2 deg by the end of every rest (0.4-0.9 deg).
// The error modelled as decorrelating with time and orientation, as before, left it 1.4-2.9
// deg off, as in BROAD's rotation trials 02 and 05.
TEST(AttitudeFilter, AtARestInTheSamePlaceTheHeadingReturnsToTheCompass) {
  for (const unsigned seed : {1u, 2u, 3u}) {
    const StagedResult r = staged_fast_rotations(false, seed, 4.0 * kDegToRad, 1.01);
    std::printf(
        "seed %u, place bias 4 deg, z scale 1 %%: from the compass at rest ends <= %.2f "
        "deg, in motion rms %.2f deg\n",
        seed, r.rest_heading_max_deg, r.motion_heading_rms_deg);
    EXPECT_LT(r.rest_heading_max_deg, 1.2) << seed;
  }
}

// Walking north past disturbances that turn the horizontal field (norm and dip unchanged, so
// every gate passes them; ramps slow enough for the rate gate): the compass's heading error
// over the distance walked is `turn(walked)`. Returns the worst heading error (deg).
template <class Turn>
double walk_past(bool report_steps, Turn turn) {
  constexpr double kDt = 0.01;
  constexpr double kSpeed = 1.2, kStep = 0.7;
  std::mt19937_64 rng(11);
  std::normal_distribution<double> n(0.0, 1.0);
  const auto noise = [&](double sigma) -> Vec3 { return sigma * Vec3(n(rng), n(rng), n(rng)); };
  Truth tr;
  tr.bias = Vec3::Zero();
  tr.q = Quat(Eigen::AngleAxisd(kPi / 2.0, Vec3::UnitZ()));  // facing magnetic north (+y)
  AttitudeFilter f{AttitudeSettings{}};
  StillWindow still;
  still.gyr_std = Vec3::Constant(0.002);
  still.duration_s = 10.0;
  const Vec3 m0 = tr.q.conjugate() * kField_w;
  f.initialize(tr.q.conjugate() * Vec3(0, 0, kGravity), &still, &m0, nullptr);
  double walked = 0.0, since_step = 0.0, worst = 0.0;
  for (int i = 1; i <= 6000; ++i) {  // 60 s, 72 m
    walked += kSpeed * kDt;
    since_step += kSpeed * kDt;
    if (since_step >= kStep) {
      since_step -= kStep;
      if (report_steps) f.on_walked(kStep);
    }
    const Vec3 field = Quat(Eigen::AngleAxisd(turn(walked), Vec3::UnitZ())) * kField_w;
    f.on_imu(sample(tr, i * 10000, Vec3::Zero(), rng), kDt);
    MagSample m{i * 10000, tr.q.conjugate() * field + noise(0.3)};
    f.on_mag(m, kDt);
    worst = std::max(worst, std::abs(wrap_pi(heading_of(f.q_ws()) - heading_of(tr.q))));
  }
  return worst * kRadToDeg;
}

// 12 deg over 15 m (3 m ramps). Without the distance walked (a unit in one place: a magnet
// brought slowly near it) the compass's bias is the one learnt there, so the change is a
// disturbance, not heading: the chi-square gate refuses it (the time-correlated model before
// magb4 let 1.8 deg through). Walking, the heading takes part of it: a change that lasts 15 m
// is the place's, and a heading found from the compass 20 m before is itself only as good as
// the few places averaged since, so any Gaussian model of the compass's error takes about a
// third of it (4.7-5.2 deg with the two parts over 10-50 m; 4.8 deg with the place's alone).
double plateau(double walked) {
  return 12.0 * kDegToRad * std::clamp(std::min(walked - 20.0, 35.0 - walked) / 3.0, 0.0, 1.0);
}

TEST(AttitudeFilter, InOnePlaceAChangingCompassIsADisturbanceNotHeading) {
  const double in_place = walk_past(false, plateau);
  const double walking = walk_past(true, plateau);
  std::printf(
      "12 deg disturbance over 15 m: worst heading error %.2f deg in one place, %.2f deg "
      "walking\n",
      in_place, walking);
  EXPECT_LT(in_place, 1.0);
  EXPECT_LT(walking, 6.0);  // the bias absorbs more than half of it
}

// Objects passed in a corridor: from 20 m on, one every 6 m, each turning the compass by 12
// deg (alternately east and west) over 3 m (1.5 m ramps: its field falls off within a metre or
// two, as the simulated walks' compass errors decorrelate within 1.5-2.5 m,
// tools/attitude/walk_compass.py). The compass's local part takes them: the heading within
// 1.8 deg (the time-correlated model before magb4: 1.8 deg on the 15 m plateau above), 1.3
// deg here; magb4's single part over 10 m read each object as a change of the place's bias,
// which it allows only over 10 m, and let 2.1 deg into the heading.
double objects_passed(double walked) {
  if (walked < 20.0 || walked > 50.0) return 0.0;
  const double x = std::fmod(walked - 20.0, 6.0);
  const double sign = std::fmod(walked - 20.0, 12.0) < 6.0 ? 1.0 : -1.0;
  return sign * 12.0 * kDegToRad * std::clamp(std::min(x, 3.0 - x) / 1.5, 0.0, 1.0);
}

TEST(AttitudeFilter, ObjectsPassedWhileWalkingAreTheCompassesNotHeading) {
  const double walking = walk_past(true, objects_passed);
  std::printf("12 deg objects passed every 6 m: worst heading error %.2f deg walking\n", walking);
  EXPECT_LT(walking, 1.8);
}

// The unit worn 10 deg round the belt from where the configuration says, the walker's start
// heading given: the attitude starts with the walker's heading as the sensor's, 10 deg off the
// compass's. Walking 40 m straight on (no disturbance), then the gait finding the mounting (the
// navigator turns the heading by it), 40 m more. Returns the worst heading error (deg) before
// and after the turn, from the walker's heading and from the sensor's.
constexpr double kWorn = 10.0 * kDegToRad;
constexpr double kWalker = kPi / 2.0;

// The unit worn kWorn round the belt, started after a 10 s standstill (its gyro bias read there)
// with the walker's heading given, in the field field_w.
AttitudeFilter started_worn_off(const AttitudeSettings& s, const Truth& tr, const Vec3& field_w) {
  AttitudeFilter f{s};
  StillWindow still;
  still.gyr_mean = tr.bias;
  still.gyr_std = Vec3::Constant(0.002);
  still.duration_s = 10.0;
  const Vec3 m0 = tr.q.conjugate() * field_w;
  f.initialize(tr.q.conjugate() * Vec3(0, 0, kGravity), &still, &m0, &kWalker);
  return f;
}

std::pair<double, double> given_heading_worn_off(double offset_sigma_rad) {
  constexpr double kDt = 0.01;
  std::mt19937_64 rng(5);
  std::normal_distribution<double> n(0.0, 1.0);
  Truth tr;
  tr.bias = Vec3::Zero();
  tr.q = Quat(Eigen::AngleAxisd(kWalker + kWorn, Vec3::UnitZ()));
  AttitudeSettings s;
  s.given_yaw_compass_offset_sigma_rad = offset_sigma_rad;
  AttitudeFilter f = started_worn_off(s, tr, kField_w);
  double before = 0.0, after = 0.0;
  for (int i = 1; i <= 6000; ++i) {  // 60 s at 1.4 m/s, a step every 0.5 s
    if (i == 3000) f.rotate_heading(kWorn);
    if (i % 50 == 0) f.on_walked(0.7);
    f.on_imu(sample(tr, i * 10000, Vec3::Zero(), rng), kDt);
    MagSample m{i * 10000, tr.q.conjugate() * kField_w + 0.3 * Vec3(n(rng), n(rng), n(rng))};
    f.on_mag(m, kDt);
    const double h = heading_of(f.q_ws());
    if (i < 3000) before = std::max(before, std::abs(wrap_pi(h - kWalker)));
    if (i >= 3000) after = std::max(after, std::abs(wrap_pi(h - heading_of(tr.q))));
  }
  return {before * kRadToDeg, after * kRadToDeg};
}

// The compass reads the sensor's heading, a given heading is the walker's: until the gait finds
// the mounting they differ by a constant the filter does not know, so the compass keeps the
// heading where it was given (0.06 deg off) and, once the heading is turned onto the sensor's,
// there (0.06 deg). Taken for the sensor's (the offset known to be 0, as before), the compass
// pulled the walker's heading 3.5 deg towards the sensor's before the turn, and the bias it had
// learnt from the difference pulled it 4.6 deg off after.
TEST(AttitudeFilter, AGivenHeadingIsTheWalkersTheCompassReadsTheSensors) {
  const auto [before, after] =
      given_heading_worn_off(AttitudeSettings{}.given_yaw_compass_offset_sigma_rad);
  const auto [before0, after0] = given_heading_worn_off(0.0);
  std::printf(
      "worn 10 deg off, given heading: worst error %.2f deg before the mounting is found, %.2f "
      "after (the offset taken as known: %.2f, %.2f)\n",
      before, after, before0, after0);
  EXPECT_LT(before, 0.3);
  EXPECT_LT(after, 0.3);
}

// A given heading after a standstill beside a steel door (or the engine): the field's horizontal
// direction bent by 30 deg for the first 3 s, then 600 s walking straight on in a clean field,
// the unit worn 10 deg off; at 30 s the gait finds the mounting (the navigator turns the heading
// by it and, when `anchor`, tells the filter the compass frame's offset it implies: 0 once
// turned). Returns the heading's final error from the sensor's (deg) and the readings fused.
std::pair<double, long> bent_field_at_the_start(bool anchor) {
  constexpr double kDt = 0.01;
  std::mt19937_64 rng(5);
  std::normal_distribution<double> n(0.0, 1.0);
  Truth tr;
  tr.q = Quat(Eigen::AngleAxisd(kWalker + kWorn, Vec3::UnitZ()));
  const Vec3 bent_w = Eigen::AngleAxisd(30.0 * kDegToRad, Vec3::UnitZ()) * kField_w;
  AttitudeFilter f = started_worn_off(AttitudeSettings{}, tr, bent_w);
  for (int i = 1; i <= 60000; ++i) {
    if (i == 3000) {
      f.rotate_heading(kWorn);
      if (anchor) f.anchor_compass_frame(0.0, MountSettings{}.estimate_spread_rad);
    }
    if (i % 50 == 0) f.on_walked(0.7);
    f.on_imu(sample(tr, i * 10000, Vec3::Zero(), rng), kDt);
    const Vec3& field = i < 300 ? bent_w : kField_w;
    f.on_mag(MagSample{i * 10000, tr.q.conjugate() * field + 0.3 * Vec3(n(rng), n(rng), n(rng))},
             kDt);
  }
  return {std::abs(wrap_pi(heading_of(f.q_ws()) - heading_of(tr.q))) * kRadToDeg,
          static_cast<long>(f.diagnostics().mag_fused)};
}

// The compass's offset from a given heading's frame, learnt at the start's place alone, is that
// place's disturbance too; the gait's mounting measures it without the compass, so the start's
// disturbance cannot set the frame for the walk (review6: 21.5 deg off at the end, the compass
// mostly rejected).
TEST(AttitudeFilter, TheGaitsMountingAnchorsTheCompassFrameNotTheStartsPlace) {
  const auto [err, fused] = bent_field_at_the_start(true);
  const auto [err0, fused0] = bent_field_at_the_start(false);
  std::printf(
      "30 deg bent field at the start: heading %.2f deg off after 600 s, %ld readings fused "
      "(without the gait's anchor: %.2f deg, %ld)\n",
      err, fused, err0, fused0);
  EXPECT_LT(err, 1.0);
  EXPECT_GT(fused, 1000);  // of ~1200 updates (2 a second)
}

// The unit worn kWorn off, the walker's heading given; the gait's mounting locks 4 deg off at
// 30 s (the navigator turns the heading by it and anchors the compass frame: 0 once turned) and
// is refined to the true one at 60 s (turned by the rest, anchored again), then 540 s walking
// straight on in a clean field. Returns the heading's final error from the sensor's (deg).
double mounting_refined_after_the_lock() {
  constexpr double kDt = 0.01, kLockError = 4.0 * kDegToRad;
  std::mt19937_64 rng(5);
  std::normal_distribution<double> n(0.0, 1.0);
  Truth tr;
  tr.q = Quat(Eigen::AngleAxisd(kWalker + kWorn, Vec3::UnitZ()));
  AttitudeFilter f = started_worn_off(AttitudeSettings{}, tr, kField_w);
  for (int i = 1; i <= 60000; ++i) {
    if (i == 3000 || i == 6000) {
      f.rotate_heading(i == 3000 ? kWorn + kLockError : -kLockError);
      f.anchor_compass_frame(0.0, MountSettings{}.estimate_spread_rad);
    }
    if (i % 50 == 0) f.on_walked(0.7);
    f.on_imu(sample(tr, i * 10000, Vec3::Zero(), rng), kDt);
    f.on_mag(MagSample{i * 10000, tr.q.conjugate() * kField_w + 0.3 * Vec3(n(rng), n(rng), n(rng))},
             kDt);
  }
  return std::abs(wrap_pi(heading_of(f.q_ws()) - heading_of(tr.q))) * kRadToDeg;
}

// The gait's estimate of the mounting refined after its lock measures the compass frame's
// offset afresh (the lock's rougher one is part of its evidence): the compass frame follows the
// mounting found: the heading 0.61 deg off the sensor's. Kept at the lock's, the compass held
// the heading 2.59 deg off, and the gait then put the walker as far off its heading
// (robustness benchmark: undeclared mountings' walks worse with the compass than without).
TEST(AttitudeFilter, TheCompassFrameFollowsTheMountingRefined) {
  const double err = mounting_refined_after_the_lock();
  std::printf("mounting 4 deg off at the lock, refined at 60 s: heading %.2f deg off after 600 s\n",
              err);
  EXPECT_LT(err, 1.0);
}

// A walk with the unit worn kWorn off the walker's heading, given after a standstill in the
// field kField_w: a step of 0.7 m every 0.5 s, samples every 10 ms.
struct WalkWornOff {
  static constexpr double kDt = 0.01;
  explicit WalkWornOff(unsigned seed)
      : rng(seed),
        tr{Quat(Eigen::AngleAxisd(kWalker + kWorn, Vec3::UnitZ()))},
        f(started_worn_off(AttitudeSettings{}, tr, kField_w)) {}
  /// Sample i, turning at omega_z about up, in the field field_w.
  void sample_at(int i, double omega_z, const Vec3& field_w) {
    tr.q = (tr.q * Quat(Eigen::AngleAxisd(omega_z * kDt, Vec3::UnitZ()))).normalized();
    if (i % 50 == 0) f.on_walked(0.7);
    f.on_imu(sample(tr, i * 10000, Vec3(0.0, 0.0, omega_z), rng), kDt);
    f.on_mag(MagSample{i * 10000, tr.q.conjugate() * field_w + 0.3 * Vec3(n(rng), n(rng), n(rng))},
             kDt);
  }
  /// The heading's error from the sensor's, rad.
  double error() const { return wrap_pi(heading_of(f.q_ws()) - heading_of(tr.q)); }
  std::mt19937_64 rng;
  std::normal_distribution<double> n{0.0, 1.0};
  Truth tr;
  AttitudeFilter f;
};

// 10 s walking, a U-turn (2 s), 10 s walking past a wall of cabinets (the field bent by 12 deg),
// a U-turn back, 6 s walking on in a clean field; at 30 s the gait finds the mounting (the
// navigator turns the heading by it and anchors the compass frame), then 30 s walking. Returns
// the heading's worst error before the lock (from the walker's) and its error at the end (from
// the sensor's), deg.
std::pair<double, double> cabinets_before_the_lock() {
  WalkWornOff w(5);
  const Vec3 bent_w = Eigen::AngleAxisd(12.0 * kDegToRad, Vec3::UnitZ()) * kField_w;
  double before = 0.0;
  for (int i = 1; i <= 6000; ++i) {
    if (i == 3000) {
      w.f.rotate_heading(kWorn);
      w.f.anchor_compass_frame(0.0, MountSettings{}.estimate_spread_rad);
    }
    const bool turning = (i > 1000 && i <= 1200) || (i > 2200 && i <= 2400);
    w.sample_at(i, turning ? kPi / 2.0 : 0.0, i > 1200 && i <= 2200 ? bent_w : kField_w);
    if (i < 3000) before = std::max(before, std::abs(wrap_pi(w.error() + kWorn)));
  }
  return {before * kRadToDeg, std::abs(w.error()) * kRadToDeg};
}

// Before the gait measures the compass frame's offset (the mounting's yaw), a reading tells
// only how the heading has turned since the first one, which the gyro tells better: the
// cabinets leave the heading 0.06 deg off before the lock. Fused before the lock, the compass
// turned the heading by 0.55 deg there, and a share stayed after it (robustness walker 12_1001:
// 2.5 deg in a room before the lock, left for the rest of the walk).
TEST(AttitudeFilter, TheCompassWaitsForTheGaitsFrameBeforeItTurnsTheHeading) {
  const auto [before, after] = cabinets_before_the_lock();
  std::printf(
      "cabinets bending the field by 12 deg before the lock: heading %.2f deg off before the "
      "lock, %.2f at the end\n",
      before, after);
  EXPECT_LT(before, 0.25);
}

// The walk turns round every 20 s, so the gait never finds the mounting. At 10 s the gyro's
// bias about z changes by 0.03 deg/s (the board warming), which the standstill's estimate does
// not know. Returns how far the heading's error moved from 1 minute to the end (12 min) and over
// the last 2 minutes, deg.
std::pair<double, double> drift_in_a_walk_without_mounting() {
  WalkWornOff w(7);
  double at_1_min = 0.0, at_10_min = 0.0;
  for (int i = 1; i <= 72000; ++i) {
    if (i == 1000) w.tr.bias.z() += 0.03 * kDegToRad;
    w.sample_at(i, i % 2000 < 200 ? kPi / 2.0 : 0.0, kField_w);
    if (i == 6000) at_1_min = w.error();
    if (i == 60000) at_10_min = w.error();
  }
  return {std::abs(wrap_pi(w.error() - at_1_min)) * kRadToDeg,
          std::abs(wrap_pi(w.error() - at_10_min)) * kRadToDeg};
}

// The compass waits for the gait's frame only while the gyro holds the heading better than a
// compass reading indoors: a walk that finds no mounting for minutes has it back once the
// gyro's drift has grown past that (here after ~4.5 min), and it stops the drift: from 1 minute
// to 12 the heading moves 3.8 deg, 0.6 over the last 2; waiting for ever, 19.6 and 3.6.
TEST(AttitudeFilter, AWalkWithoutAMountingHasTheCompassBackOnceTheGyroDrifts) {
  const auto [walk, last_2_min] = drift_in_a_walk_without_mounting();
  std::printf("heading drift without a mounting: %.2f deg from 1 to 12 min, %.2f over the last 2\n",
              walk, last_2_min);
  EXPECT_LT(walk, 8.0);
  EXPECT_LT(last_2_min, 1.5);
}

// The unit worn kWorn off, the walker's heading given, walking in a clean field; at 30 s the
// gait finds the mounting (the navigator turns the heading by it and anchors the compass frame).
// Returns the heading's worst error from the sensor's in the 10 s after (deg).
double worst_error_after_the_lock() {
  WalkWornOff w(5);
  double worst = 0.0;
  for (int i = 1; i <= 4000; ++i) {
    if (i == 3000) {
      w.f.rotate_heading(kWorn);
      w.f.anchor_compass_frame(0.0, MountSettings{}.estimate_spread_rad);
    }
    w.sample_at(i, 0.0, kField_w);
    if (i >= 3000) worst = std::max(worst, std::abs(w.error()));
  }
  return worst * kRadToDeg;
}

// A turn of the heading's frame (the mounting applied) is no reading of the compass: the
// field's recent world-frame samples turn with the frame, so after the lock the heading is
// 0.06 deg off the sensor's at most. Left in the frame before, the update period's mean mixed
// both frames and the compass took a share of the turn for the heading's error (0.96 deg).
TEST(AttitudeFilter, AMountingAppliedIsNoCompassReading) {
  const double worst = worst_error_after_the_lock();
  std::printf("a mounting of 10 deg applied: heading %.2f deg off at most in the 10 s after\n",
              worst);
  EXPECT_LT(worst, 0.2);
}

// Starting in motion the offset is declared (0, no variance) and the compass has pulled the
// heading towards the sensor's already: turning the frame must not move the declared offset
// (review6: it became the mounting's yaw with no uncertainty, and the compass then pulled the
// heading off by as much, 20-50 m in an office walk).
TEST(AttitudeFilter, ADeclaredCompassFrameStaysWhenTheHeadingTurns) {
  AttitudeFilter f{AttitudeSettings{}};
  const Vec3 m0 = kField_w;
  const double walker = 0.0;
  f.initialize(Vec3(0, 0, kGravity), nullptr, &m0, &walker);
  f.rotate_heading(25.0 * kDegToRad);
  EXPECT_EQ(f.compass_bias().value(HeadingBias::kFrame), 0.0);
  EXPECT_EQ(f.compass_bias().var(HeadingBias::kFrame, HeadingBias::kFrame), 0.0);
}

// A tag's heading fix where the compass's offset from the given frame is learnt: the compass's
// bias is known only through its correlation with the heading (b_F = reading - heading), so the
// fix moves it too and the compass then agrees with the fixed heading. Kept where it was, the
// compass would pull the heading back towards where it was before the fix (3.1 of 5 deg).
TEST(AttitudeFilter, AHeadingFixMovesTheCompassBiasItIsCorrelatedWith) {
  constexpr double kDt = 0.01, kFix = 5.0 * kDegToRad;
  std::mt19937_64 rng(5);
  std::normal_distribution<double> n(0.0, 1.0);
  Truth tr;
  tr.q = Quat(Eigen::AngleAxisd(kWalker + kWorn, Vec3::UnitZ()));
  AttitudeFilter f = started_worn_off(AttitudeSettings{}, tr, kField_w);
  double fixed = 0.0;
  for (int i = 1; i <= 9000; ++i) {  // 30 s standing, the fix, 60 s more
    if (i == 3000) {
      f.fuse_yaw(heading_of(f.q_ws()) + kFix, 1.0 * kDegToRad);
      fixed = heading_of(f.q_ws());
    }
    f.on_imu(sample(tr, i * 10000, Vec3::Zero(), rng), kDt);
    f.on_mag(MagSample{i * 10000, tr.q.conjugate() * kField_w + 0.3 * Vec3(n(rng), n(rng), n(rng))},
             kDt);
  }
  const double pulled_back = std::abs(wrap_pi(heading_of(f.q_ws()) - fixed)) * kRadToDeg;
  std::printf("a 5 deg heading fix: %.2f deg of it undone by the compass in 60 s\n", pulled_back);
  EXPECT_GT(f.diagnostics().yaw_fixes, 0);
  EXPECT_LT(pulled_back, 0.5);
}

// [state, b] kept a covariance: a joint matrix made indefinite (b's covariance rounded below
// what its covariance with the state explains) comes back positive semidefinite, the state's
// covariances untouched; a valid one is left exactly as it is.
TEST(AttitudeFilter, TheStateAndCompassBiasCovarianceStaysPositiveSemidefinite) {
  using Joint = Eigen::Matrix<double, 9, 9>;
  const auto joint_min_eig = [](const ErrCov& P, const BiasCross& C, const Mat3& B) {
    Joint J;
    J << P, C, C.transpose(), B;
    return Eigen::SelfAdjointEigenSolver<Joint>(J).eigenvalues().minCoeff();
  };
  ErrCov P = ErrCov::Identity() * 1e-4;
  P(2, 2) = 0.5e-3;
  P(2, 5) = P(5, 2) = 1e-6;
  BiasCross C = BiasCross::Zero();
  C.row(2) << -1.0e-3, -0.2e-3, -2.0e-3;
  C(5, 1) = 2e-6;
  Mat3 B;
  B << 4.0, -3.9, 0.5, -3.9, 4.0, 0.3, 0.5, 0.3, 9.0;
  B *= 1e-3;
  ASSERT_LT(joint_min_eig(P, C, B), -1e-6);  // as made: indefinite
  EXPECT_TRUE(bound_heading_bias_cov(P, C, B));
  EXPECT_GT(joint_min_eig(P, C, B), -1e-15);
  // Valid: untouched.
  Mat3 B3 = Mat3::Identity() * 1e-3;
  BiasCross C3 = BiasCross::Zero();
  C3.row(2) << 1e-4, -1e-4, 0.0;
  const Mat3 B3_0 = B3;
  EXPECT_FALSE(bound_heading_bias_cov(P, C3, B3));
  EXPECT_TRUE(B3 == B3_0);
}

// The gait's acceleration is not white: while steps are counted, a level unit swinging up and
// down by 2.5 m/s^2 at 2 Hz corrects a 3 deg tilt error with the weight of that acceleration's
// variance; the same motion without steps (a hand's) keeps the accelerometer's own weight.
TEST(AttitudeFilter, WhileWalkingTheGaitsAccelerationWeighsTheAccelerometerDown) {
  const auto tilt_var_after = [](bool walking) {
    AttitudeFilter f{AttitudeSettings{}};
    const Vec3 tilted = Quat(Eigen::AngleAxisd(3.0 * kDegToRad, Vec3::UnitX())) * Vec3::UnitZ();
    f.initialize(tilted * kGravity, nullptr, nullptr, nullptr);
    for (int i = 1; i <= 1000; ++i) {  // 10 s
      ImuSample x;
      x.t_us = i * 10000;
      x.has_gyr = x.has_acc = true;
      x.gyr = Vec3::Zero();
      x.acc = Vec3(0.0, 0.0, kGravity + 2.5 * std::sin(2.0 * kPi * 2.0 * i * 0.01));
      f.on_imu(x, 0.01);
      if (walking && i % 50 == 0) f.on_walked(0.7);
    }
    return f.attitude_var().x();
  };
  const double walking = tilt_var_after(true), hand = tilt_var_after(false);
  std::printf("tilt variance after 10 s: walking %.3g, the same motion without steps %.3g\n",
              walking, hand);
  EXPECT_GT(walking, 4.0 * hand);
}

// A walker's unit loses its gyro for 1 s (the navigator bridges an IMU gap with the gyro
// dropped) while the pelvis tilts 15 deg. The sample that bridges the gap deviates from the
// accelerometer's low-pass by the tilt the gap hid, not by the gait's acceleration: the weight
// the accelerometer's next updates get must not depend on what the gap hid.
TEST(AttitudeFilter, AGapsHiddenTiltDoesNotWeighTheAccelerometerDown) {
  const auto tilt_var_after_gap = [](double hidden_tilt_deg) {
    AttitudeFilter f{AttitudeSettings{}};
    f.initialize(Vec3(0.0, 0.0, kGravity), nullptr, nullptr, nullptr);
    const auto walk = [&](int i0, int i1, const Quat& q_wb) {
      for (int i = i0; i < i1; ++i) {
        ImuSample x;
        x.t_us = i * 10000;
        x.has_gyr = x.has_acc = true;
        x.gyr = Vec3::Zero();
        const double bounce = 2.5 * std::sin(2.0 * kPi * 2.0 * i * 0.01);
        x.acc = q_wb.conjugate() * Vec3(0.0, 0.0, kGravity + bounce);
        f.on_imu(x, 0.01);
        if (i % 50 == 0) f.on_walked(0.7);
      }
    };
    walk(1, 1001, Quat::Identity());  // 10 s walking
    const Quat tilted(Eigen::AngleAxisd(hidden_tilt_deg * kDegToRad, Vec3::UnitX()));
    ImuSample bridge;
    bridge.t_us = 1101 * 10000;
    bridge.has_acc = true;
    bridge.acc = tilted.conjugate() * Vec3(0.0, 0.0, kGravity);
    f.on_imu(bridge, 1.0);
    walk(1102, 1106, tilted);  // the next two accelerometer updates
    return f.attitude_var().x();
  };
  const double hidden = tilt_var_after_gap(15.0), none = tilt_var_after_gap(0.0);
  std::printf("tilt variance after a gap: 15 deg hidden %.3g, nothing hidden %.3g\n", hidden, none);
  EXPECT_NEAR(hidden / none, 1.0, 0.1);
}

// Hand translations during fast rotation: the accelerometer's low-pass (3 s) keeps their
// residual small enough that the tilt stays within 1.2 deg rms (1.5 s and noise 0.35: 1.6).
TEST(AttitudeFilter, TiltHoldsThroughFastRotationsWithTranslations) {
  for (const unsigned seed : {1u, 2u, 3u}) {
    const StagedResult r = staged_fast_rotations(true, seed);
    std::printf("seed %u with translations: tilt rms %.2f deg, heading rms %.2f, at rests %.2f\n",
                seed, r.motion_tilt_rms_deg, r.motion_heading_rms_deg, r.rest_heading_max_deg);
    EXPECT_LT(r.motion_tilt_rms_deg, 1.2) << seed;
  }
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
