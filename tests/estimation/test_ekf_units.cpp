// Unit tests of the attitude EKF's parts, each against what the math says (docs/math.md §3):
// the prediction (state and covariance), the linear bias update at rest, the chi-square gate,
// the accelerometer and magnetometer gates of AttitudeFilter (each just inside and just
// outside its threshold, the other gates opened), and the prediction's error transition
// against numeric differences. Milliseconds each.
#include <gtest/gtest.h>

#include <cstdio>
#include <functional>
#include <initializer_list>
#include <random>

#include "firmware/estimation/attitude_filter.hpp"
#include "firmware/estimation/period_exp.hpp"
#include "tests/estimation/test_support.hpp"

namespace hips::estimation {
namespace {

using test::angle_between;

Quat axis_angle(double angle, const Vec3& axis) {
  return Quat(Eigen::AngleAxisd(angle, axis.normalized()));
}

// ---- Prediction: state ----------------------------------------------------------------------

TEST(EkfPredict, ConstantBodyRateGivesTheAnalyticRotation) {
  // q(T) = q0 (x) exp(w T) for a constant body rate w, whatever the number of steps.
  const Quat q0 = axis_angle(0.8, Vec3(1.0, -2.0, 0.5));
  const Vec3 w(0.3, -0.2, 0.9);
  const Vec3 bias(0.01, -0.02, 0.015);
  AttitudeEkf ekf;
  ekf.initialize(q0, bias, 0.01, 0.01, 0.001);
  const double dt = 0.004;
  const int n = 1500;  // 6 s
  for (int i = 0; i < n; ++i) ekf.predict(w + bias, dt, 1e-4, 0.0);
  const double t = n * dt;
  const Quat expected = q0 * axis_angle(w.norm() * t, w);
  EXPECT_LT(angle_between(ekf.q(), expected), 1e-9);
  EXPECT_NEAR(ekf.q().norm(), 1.0, 1e-12);
  EXPECT_TRUE(ekf.bias().isApprox(bias)) << "the prediction does not move the bias";
}

TEST(EkfPredict, RatesAreInTheSensorFrame) {
  // 90 deg about body x, then 90 deg about the (new) body z: q = Rx(90) Rz(90), not Rz Rx.
  AttitudeEkf ekf;
  ekf.initialize(Quat::Identity(), Vec3::Zero(), 0.01, 0.01, 0.001);
  const double rate = kPi / 2.0;  // rad/s for 1 s
  for (int i = 0; i < 100; ++i) ekf.predict(Vec3(rate, 0, 0), 0.01, 0.0, 0.0);
  for (int i = 0; i < 100; ++i) ekf.predict(Vec3(0, 0, rate), 0.01, 0.0, 0.0);
  const Quat body_order = axis_angle(kPi / 2, Vec3::UnitX()) * axis_angle(kPi / 2, Vec3::UnitZ());
  const Quat world_order = axis_angle(kPi / 2, Vec3::UnitZ()) * axis_angle(kPi / 2, Vec3::UnitX());
  EXPECT_LT(angle_between(ekf.q(), body_order), 1e-9);
  EXPECT_GT(angle_between(ekf.q(), world_order), 1.0);
}

TEST(EkfPredict, NonPositiveStepChangesNothing) {
  AttitudeEkf ekf;
  ekf.initialize(axis_angle(0.3, Vec3::UnitY()), Vec3::Zero(), 0.01, 0.02, 0.003);
  const Quat q = ekf.q();
  const ErrCov P = ekf.P();
  ekf.predict(Vec3(1, 2, 3), 0.0, 1e-2, 1e-3);
  ekf.predict(Vec3(1, 2, 3), -0.01, 1e-2, 1e-3);
  ekf.predict_without_gyro(0.0, 1.0);
  EXPECT_EQ(ekf.q().coeffs(), q.coeffs());
  EXPECT_EQ(ekf.P(), P);
}

// ---- Prediction: covariance -----------------------------------------------------------------

TEST(EkfPredict, AttitudeVarianceGrowsByGyroNoiseTimesTime) {
  // Phi = [[I, -R dt], [0, I]], Q = diag(sg^2 dt I, sb^2 dt I). With a bias variance pb and no
  // bias random walk, n steps give P_tt = p0 + sg^2 T + pb T^2 exactly (sum of (2k+1) dt^2 pb).
  const double p0 = 1e-4, pb = 1e-6, sg = 3e-3, dt = 0.01;
  const int n = 700;
  AttitudeEkf ekf;
  ekf.initialize(axis_angle(0.6, Vec3(0.2, 1.0, -0.4)), Vec3::Zero(), std::sqrt(p0), std::sqrt(p0),
                 std::sqrt(pb));
  for (int i = 0; i < n; ++i) ekf.predict(Vec3::Zero(), dt, sg, 0.0);
  const double T = n * dt;
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(ekf.P()(i, i), p0 + sg * sg * T + pb * T * T, 1e-12) << "axis " << i;
    EXPECT_NEAR(ekf.P()(3 + i, 3 + i), pb, 1e-15) << "no random walk: the bias stays as known";
  }
  EXPECT_TRUE(test::symmetric_positive_definite<6>(ekf.P()));
}

TEST(EkfPredict, BiasVarianceGrowsByItsRandomWalk) {
  const double pb = 1e-6, rw = 2e-4, dt = 0.005;
  const int n = 400;
  AttitudeEkf ekf;
  ekf.initialize(Quat::Identity(), Vec3::Zero(), 0.01, 0.01, std::sqrt(pb));
  for (int i = 0; i < n; ++i) ekf.predict(Vec3(0.1, 0.2, -0.3), dt, 1e-4, rw);
  for (int i = 3; i < 6; ++i) EXPECT_NEAR(ekf.P()(i, i), pb + rw * rw * n * dt, 1e-15);
}

TEST(EkfPredict, ScaleFactorTermGrowsWithTheAngleTurned) {
  // Turning about z by 2 pi with scale_q adds scale_q * 2 pi to the yaw variance only (the
  // rotation about world z keeps R e_z = e_z); the tilt variances see the gyro noise alone.
  const double p0 = 1e-4, sg = 1e-3, scale_q = 2e-4, dt = 0.01;
  const int n = 400;
  const double rate = 2.0 * kPi / (n * dt);
  AttitudeEkf ekf;
  ekf.initialize(Quat::Identity(), Vec3::Zero(), std::sqrt(p0), std::sqrt(p0), 0.0);
  for (int i = 0; i < n; ++i) ekf.predict(Vec3(0, 0, rate), dt, sg, 0.0, scale_q);
  const double gyro = sg * sg * n * dt;
  EXPECT_NEAR(ekf.P()(0, 0), p0 + gyro, 1e-10);
  EXPECT_NEAR(ekf.P()(1, 1), p0 + gyro, 1e-10);
  EXPECT_NEAR(ekf.P()(2, 2), p0 + gyro + scale_q * 2.0 * kPi, 1e-10);
}

// Without a gyro the attitude is held and each call adds (rate_sigma dt)^2 to every angle's
// variance: a rate error of rate_sigma over one sample, drawn anew each sample (so the growth
// per second depends on the sample rate; docs/math.md flags it).
TEST(EkfPredict, WithoutGyroTheAttitudeIsHeldAndItsVarianceGrows) {
  const double p0 = 1e-4, rate_sigma = 0.5, dt = 0.02;
  AttitudeEkf ekf;
  const Quat q0 = axis_angle(1.0, Vec3(1, 1, 0));
  ekf.initialize(q0, Vec3::Zero(), std::sqrt(p0), std::sqrt(p0), 0.001);
  for (int i = 0; i < 10; ++i) ekf.predict_without_gyro(dt, rate_sigma);
  EXPECT_EQ(ekf.q().coeffs(), q0.normalized().coeffs());
  for (int i = 0; i < 3; ++i)
    EXPECT_NEAR(ekf.P()(i, i), p0 + 10 * rate_sigma * rate_sigma * dt * dt, 1e-15);
}

// World-frame attitude error between two attitudes: q = exp(dtheta) (x) q_ref.
Vec3 world_error(const Quat& q, const Quat& q_ref) { return quat_log(q * q_ref.conjugate()); }

TEST(EkfPredict, CrossCovarianceIsTheNumericBiasJacobian) {
  // After one step from P_tb = 0, P_tb = F P_bb with F = d(dtheta)/d(bias) = -R dt. Check F
  // against central differences of the propagated attitude (a bias error db makes the filter
  // subtract the wrong bias: the attitude error after dt is -R db dt).
  const Quat q0 = axis_angle(1.1, Vec3(-0.3, 0.8, 0.5));
  const Vec3 gyr(0.4, -0.7, 1.2), bias(0.02, 0.01, -0.03);
  const double dt = 0.01, pb = 1e-6, eps = 1e-6;
  auto propagate = [&](const Vec3& b) {
    AttitudeEkf e;
    e.initialize(q0, b, 0.01, 0.01, std::sqrt(pb));
    e.predict(gyr, dt, 0.0, 0.0);
    return e.q();
  };
  const Quat q_nom = propagate(bias);
  Mat3 F_numeric;
  for (int i = 0; i < 3; ++i) {
    const Vec3 d = Vec3::Unit(i) * eps;
    F_numeric.col(i) =
        (world_error(propagate(bias + d), q_nom) - world_error(propagate(bias - d), q_nom)) /
        (2.0 * eps);
  }
  AttitudeEkf ekf;
  ekf.initialize(q0, bias, 0.01, 0.01, std::sqrt(pb));
  ekf.predict(gyr, dt, 0.0, 0.0);
  const Mat3 F_filter = ekf.P().block<3, 3>(0, 3) / pb;
  // First order in the step: the exact map is -R J(w dt) dt, J = I + [w dt]x / 2 + ...
  const double second_order = 0.5 * (gyr - bias).norm() * dt * dt;
  EXPECT_LT((F_filter - F_numeric).cwiseAbs().maxCoeff(), second_order + 1e-9)
      << "filter\n"
      << F_filter << "\nnumeric\n"
      << F_numeric;
}

// ---- Updates --------------------------------------------------------------------------------

TEST(EkfUpdate, ChiSquareGateAcceptsInsideAndRejectsOutside) {
  // A heading fix of the body x axis at identity attitude: H = [0, 0, 1, 0, 0, 0], so
  // d^2 = innov^2 / (pyaw + s^2); test_ratio = d^2 / gate.
  const double pyaw = 1e-4, s = 1e-2, gate = 9.0;
  const double sd = std::sqrt(pyaw + s * s);
  for (const double frac : {0.95, 1.05}) {
    AttitudeEkf ekf;
    ekf.initialize(Quat::Identity(), Vec3::Zero(), 0.01, std::sqrt(pyaw), 1e-3);
    const ErrCov P = ekf.P();
    const double d = std::sqrt(frac * gate) * sd;
    const GateResult g = ekf.fuse_heading(Vec3::UnitX(), d, s, gate);
    EXPECT_NEAR(g.test_ratio, frac, 1e-9);
    EXPECT_EQ(g.fused, frac < 1.0);
    if (g.fused) {
      // The scalar Kalman gain pyaw / (pyaw + s^2) of the innovation d.
      EXPECT_NEAR(heading_of(ekf.q()), pyaw / (pyaw + s * s) * d, 1e-9);
    } else {
      EXPECT_EQ(ekf.P(), P) << "a rejected update leaves the covariance alone";
      EXPECT_EQ(ekf.q().coeffs(), Quat::Identity().coeffs());
    }
  }
}

TEST(EkfUpdate, NonFiniteInnovationIsRefused) {
  AttitudeEkf ekf;
  ekf.initialize(Quat::Identity(), Vec3::Zero(), 0.01, 0.01, 0.001);
  const GateResult g = ekf.fuse_heading(Vec3::UnitX(), std::nan(""), 1e-3, 1e12);
  EXPECT_FALSE(g.fused);
  EXPECT_GT(g.test_ratio, 1.0);
  EXPECT_TRUE(ekf.healthy());
}

TEST(EkfUpdate, AccelerometerObservesTiltNotYaw) {
  // Level: H = [[g]x^T-part, 0] sees rotations about x and y with gain g; per tilt axis
  // p+ = 1 / (1/p + g^2 / s^2). Yaw is unobservable from gravity: its variance stays.
  const double p = 1e-3, py = 0.04, s = 0.35;
  AttitudeEkf ekf;
  ekf.initialize(Quat::Identity(), Vec3::Zero(), std::sqrt(p), std::sqrt(py), 1e-3);
  const GateResult g = ekf.fuse_accel(Vec3(0, 0, kGravity), kGravity, s, 1e12);
  ASSERT_TRUE(g.fused);
  const double expected = 1.0 / (1.0 / p + kGravity * kGravity / (s * s));
  EXPECT_NEAR(ekf.P()(0, 0), expected, 1e-12);
  EXPECT_NEAR(ekf.P()(1, 1), expected, 1e-12);
  EXPECT_NEAR(ekf.P()(2, 2), py, 1e-15);
}

TEST(EkfUpdate, AccelerometerMovesTheTiltByTheKalmanFraction) {
  // True attitude tilted by a small angle a about x; the update removes the fraction
  // k = p g^2 / (p g^2 + s^2) of it (linear regime), and the norm of the reading is ignored.
  const double p = 1e-3, s = 0.35, a = 2e-3;
  const Quat truth = axis_angle(a, Vec3::UnitX());
  const Vec3 reading = 1.3 * (truth.conjugate() * Vec3(0, 0, kGravity));  // 30 % too strong
  AttitudeEkf ekf;
  ekf.initialize(Quat::Identity(), Vec3::Zero(), std::sqrt(p), 0.1, 1e-3);
  ASSERT_TRUE(ekf.fuse_accel(reading, kGravity, s, 1e12).fused);
  const double k = p * kGravity * kGravity / (p * kGravity * kGravity + s * s);
  const Vec3 err = world_error(ekf.q(), truth);
  EXPECT_NEAR(err.x(), -(1.0 - k) * a, 1e-2 * a);
  EXPECT_NEAR(err.y(), 0.0, 1e-9);
}

TEST(EkfUpdate, YawFixMovesTheHeadingByTheKalmanFraction) {
  const double py = 0.01, s = 0.05, target = 0.2;
  AttitudeEkf ekf;
  ekf.initialize(Quat::Identity(), Vec3::Zero(), 0.01, std::sqrt(py), 1e-3);
  ASSERT_TRUE(ekf.fuse_heading(Vec3::UnitX(), target, s, 1e12).fused);
  // Linearised: heading+ = k target; the exact exponential injection keeps it close.
  EXPECT_NEAR(heading_of(ekf.q()), py / (py + s * s) * target, 1e-6);
  EXPECT_NEAR(ekf.yaw_var(), py * s * s / (py + s * s), 1e-12);
}

TEST(EkfUpdate, ACompassWithABiasTeachesTheGyroBiasThroughTheirCovariance) {
  // A unit at rest in one place whose gyro reads 0.2 deg/s about z that the state does not know
  // (1 deg/s 1-sigma), a compass 3 deg off (4 deg 1-sigma, constant: the place does not
  // change). The compass's bias is the same in every reading, the heading's error grows with
  // the gyro's: the ramp between them is the gyro bias, which the state learns through the
  // bias's covariance with the compass's bias (its gain is zero, and the bias stays at 0, with
  // that covariance dropped).
  const double deg = kDegToRad, true_bias = 0.2 * deg, compass_off = 3.0 * deg;
  AttitudeEkf ekf;
  ekf.initialize(Quat::Identity(), Vec3::Zero(), 1.0 * deg, 2.0 * deg, 1.0 * deg);
  HeadingBias& b = ekf.heading_bias();
  b.var(HeadingBias::kPlace, HeadingBias::kPlace) = 16.0 * deg * deg;
  std::mt19937_64 rng(3);
  std::normal_distribution<double> n(0.0, 0.5 * deg);
  for (int k = 0; k < 240; ++k) {  // 2 min, a reading each 0.5 s
    for (int i = 0; i < 50; ++i) ekf.predict(Vec3(0.0, 0.0, true_bias), 0.01, 2.6e-4, 2e-5);
    ASSERT_TRUE(
        ekf.fuse_biased_heading(Vec3::UnitX(), compass_off + n(rng), 0.25 * deg * deg, 1e12).fused);
  }
  const double sigma = std::sqrt(ekf.P()(5, 5));
  std::printf("gyro z bias learnt %.4f deg/s (true 0.2, 1-sigma %.4f)\n", ekf.bias().z() / deg,
              sigma / deg);
  EXPECT_NEAR(ekf.bias().z(), true_bias, 0.01 * deg);
  EXPECT_LT(std::abs(ekf.bias().z() - true_bias), 3.0 * sigma);
  // The true heading is 0: what the compass's 3 deg split between heading and bias at the start
  // (their priors, 2 and 4 deg) stays, the drift does not add to it.
  EXPECT_LT(std::abs(heading_of(ekf.q())), 1.0 * deg);
  EXPECT_TRUE(ekf.healthy());
}

TEST(EkfUpdate, TurningTheFrameKeepsTheHeadingsCovariances) {
  // The navigator turns the heading onto the sensor's (the mounting found): the same attitude
  // in a frame turned about z, so the heading's variance and its covariances with the gyro bias
  // stay (rotate_yaw drops them) and the tilt's covariance turns with the frame.
  const double deg = kDegToRad;
  AttitudeEkf ekf;
  ekf.initialize(Quat::Identity(), Vec3::Zero(), 1.0 * deg, 2.0 * deg, 1.0 * deg);
  for (int i = 0; i < 200; ++i) ekf.predict(Vec3(0.3, -0.2, 0.5), 0.01, 1e-4, 1e-5);
  const ErrCov P0 = ekf.P();
  const double h0 = heading_of(ekf.q());
  ASSERT_NE(P0(2, 5), 0.0);
  const double delta = 0.3;
  ekf.turn_frame(delta);
  EXPECT_NEAR(wrap_pi(heading_of(ekf.q()) - h0), delta, 1e-9);
  EXPECT_NEAR(ekf.yaw_var(), P0(2, 2), 1e-15);
  for (int j = 3; j < 6; ++j) EXPECT_NEAR(ekf.P()(2, j), P0(2, j), 1e-15) << j;
  const Mat3 R = Eigen::AngleAxisd(delta, Vec3::UnitZ()).toRotationMatrix();
  EXPECT_LT((ekf.P().block<3, 3>(0, 0) - R * P0.block<3, 3>(0, 0) * R.transpose()).norm(), 1e-15);
  EXPECT_LT((ekf.P().block<3, 3>(3, 3) - P0.block<3, 3>(3, 3)).norm(), 1e-18);
}

// ---- The prediction's Jacobian w.r.t. the attitude error ------------------------------------

TEST(EkfPredict, AttitudeErrorIsCarriedUnchangedInTheWorldFrame) {
  // Phi_tt = I: a world-frame error exp(d) (x) q stays exp(d) after any body rotation,
  // because q_k = exp(d) q (x) exp(w dt) = exp(d) (q (x) exp(w dt)).
  const Quat q0 = axis_angle(0.7, Vec3(1, 0.2, -0.3));
  const Vec3 d(1e-3, -2e-3, 0.5e-3), gyr(0.5, 1.0, -0.8);
  AttitudeEkf a, b;
  a.initialize(q0, Vec3::Zero(), 0.01, 0.01, 1e-3);
  b.initialize(quat_exp(d) * q0, Vec3::Zero(), 0.01, 0.01, 1e-3);
  for (int i = 0; i < 50; ++i) {
    a.predict(gyr, 0.01, 0.0, 0.0);
    b.predict(gyr, 0.01, 0.0, 0.0);
  }
  EXPECT_LT((world_error(b.q(), a.q()) - d).norm(), 1e-12);
}

// ---- AttitudeFilter gates -------------------------------------------------------------------

// A level unit at rest, fed for `seconds` at `rate_hz` with specific force `acc` and a zero
// gyro, starting from the same reading.
AttitudeDiagnostics feed_accel(const AttitudeSettings& s, const Vec3& acc, double rate_hz,
                               double seconds) {
  AttitudeFilter f(s);
  f.initialize(acc, nullptr, nullptr, nullptr);
  const double dt = 1.0 / rate_hz;
  const int n = static_cast<int>(seconds * rate_hz + 0.5);
  for (int i = 1; i <= n; ++i) {
    ImuSample x;
    x.t_us = static_cast<int64_t>(i * dt * 1e6);
    x.acc = acc;
    x.has_acc = x.has_gyr = true;
    f.on_imu(x, dt);
  }
  return f.diagnostics();
}

TEST(FilterGates, AccelerometerMagnitudeGate) {
  // |norm(a) - g| < acc_gate: gravity is fused; a stronger or weaker norm is motion, not tilt.
  const AttitudeSettings s;
  const double e = s.acc_gate_mps2;
  for (const double off : {0.0, 0.9 * e, -0.9 * e}) {
    const AttitudeDiagnostics d = feed_accel(s, Vec3(0, 0, kGravity + off), 100.0, 1.0);
    EXPECT_GT(d.acc_fused, 0) << off;
    EXPECT_EQ(d.acc_rejected, 0) << off;
  }
  for (const double off : {1.1 * e, -1.1 * e}) {
    const AttitudeDiagnostics d = feed_accel(s, Vec3(0, 0, kGravity + off), 100.0, 1.0);
    EXPECT_EQ(d.acc_fused, 0) << off;
    EXPECT_GT(d.acc_rejected, 0) << off;
    EXPECT_GT(d.last_acc_ratio, 1.0);
  }
}

TEST(FilterGates, AccelerometerUpdateRateIsTheSameAtAnySampleRate) {
  // At most one update per acc_update_period_s, counted in seconds, not samples.
  const AttitudeSettings s;
  const double seconds = 4.0;
  const double expected = seconds / s.acc_update_period_s;
  for (const double rate : {50.0, 100.0, 400.0}) {
    const AttitudeDiagnostics d = feed_accel(s, Vec3(0, 0, kGravity), rate, seconds);
    EXPECT_NEAR(static_cast<double>(d.acc_fused), expected, 0.02 * expected) << rate << " Hz";
  }
}

const Vec3 kField(0.0, 24.0, -41.6);  // world frame: 48 uT, dip 60 deg, magnetic north = +y

// What the magnetometer updates did over a stretch of samples.
struct MagCounts {
  long fused = 0, norm = 0, dip = 0, rate = 0, unsteady = 0, chi2 = 0;
};

MagCounts since(const AttitudeDiagnostics& now, const AttitudeDiagnostics& before) {
  return MagCounts{now.mag_fused - before.mag_fused,
                   now.mag_rej_norm - before.mag_rej_norm,
                   now.mag_rej_dip - before.mag_rej_dip,
                   now.mag_rej_rate - before.mag_rej_rate,
                   now.mag_rej_unsteady - before.mag_rej_unsteady,
                   now.mag_rej_chi2 - before.mag_rej_chi2};
}

// A level, still unit with body x north that learnt the reference field kField at start. It
// reads kField for a warm-up (the steadiness gate needs a full window of history), then the
// world field `field(t)` (t in s since the warm-up) at 50 Hz for `seconds`. Returns what the
// updates after the warm-up did.
MagCounts feed_mag(const AttitudeSettings& s, const std::function<Vec3(double)>& field,
                   double seconds) {
  constexpr double kWarmUpS = 1.5, kDt = 0.02;
  AttitudeFilter f(s);
  const double yaw = kPi / 2.0;  // body x north: the field's heading innovation is zero
  const Quat q = attitude_from_gravity(Vec3::UnitZ(), yaw);
  const Vec3 m0 = q.conjugate() * kField;
  f.initialize(Vec3(0, 0, kGravity), nullptr, &m0, &yaw);
  AttitudeDiagnostics before;
  const int warm_up = static_cast<int>(kWarmUpS / kDt + 0.5);
  const int total = warm_up + static_cast<int>(seconds / kDt + 0.5);
  for (int i = 1; i <= total; ++i) {
    ImuSample x;
    x.t_us = i * 20000;
    x.acc = Vec3(0, 0, kGravity);
    x.has_acc = x.has_gyr = true;
    f.on_imu(x, kDt);
    MagSample m;
    m.t_us = x.t_us;
    m.mag = q.conjugate() * (i <= warm_up ? kField : field((i - warm_up) * kDt));
    f.on_mag(m, kDt);
    if (i == warm_up) before = f.diagnostics();
  }
  return since(f.diagnostics(), before);
}

// Every magnetometer gate opened wide except those the test names.
AttitudeSettings open_mag_gates() {
  AttitudeSettings s;
  s.mag_norm_gate_ut = 1e3;
  s.mag_norm_gate_rel = 0.0;
  s.mag_dip_gate_rad = kPi;
  s.mag_rate_gate_ut_s = 1e3;
  s.mag_stable_tol_ut = 1e3;
  s.mag_chi2_gate = 1e12;
  return s;
}

TEST(FilterGates, NominalFieldPassesEveryDefaultGate) {
  const MagCounts c = feed_mag(
      AttitudeSettings{}, [](double) -> Vec3 { return kField; }, 5.0);
  EXPECT_GE(c.fused, 9);  // one per mag_update_period_s (0.5 s)
  EXPECT_EQ(c.norm + c.dip + c.rate + c.unsteady + c.chi2, 0);
}

using Field = std::function<Vec3(double)>;

// For each fraction of a gate's threshold, the field that fraction makes: inside (|frac| < 1)
// it is fused; outside, that gate (counter `rejected`) refuses it.
void expect_gate(const AttitudeSettings& s, std::initializer_list<double> fracs,
                 const std::function<Field(double)>& field_at, long MagCounts::*rejected) {
  for (const double frac : fracs) {
    const MagCounts c = feed_mag(s, field_at(frac), 3.0);
    const bool inside = std::abs(frac) < 1.0;
    EXPECT_EQ(c.fused > 0, inside) << frac;
    EXPECT_EQ(c.*rejected > 0, !inside) << frac;
  }
}

TEST(FilterGates, MagnetometerNormGate) {
  // |norm(m) - norm(d)| < max(eps_m, rel * norm(d)); the field's direction is unchanged.
  AttitudeSettings s = open_mag_gates();
  s.mag_norm_gate_ut = 3.0;
  s.mag_norm_gate_rel = 0.06;
  const double gate = std::max(3.0, 0.06 * kField.norm());
  const auto scaled = [&](double frac) -> Field {
    const double scale = 1.0 + frac * gate / kField.norm();
    return [scale](double) -> Vec3 { return scale * kField; };
  };
  expect_gate(s, {0.9, -0.9, 1.1, -1.1}, scaled, &MagCounts::norm);
}

TEST(FilterGates, MagnetometerDipGate) {
  // The field turned about world x (east): same norm and heading, a different dip.
  AttitudeSettings s = open_mag_gates();
  s.mag_dip_gate_rad = 3.5 * kDegToRad;
  const auto turned = [&](double frac) -> Field {
    const Vec3 m = axis_angle(frac * s.mag_dip_gate_rad, Vec3::UnitX()) * kField;
    return [m](double) -> Vec3 { return m; };
  };
  expect_gate(s, {0.9, -0.9, 1.1, -1.1}, turned, &MagCounts::dip);
}

TEST(FilterGates, MagnetometerRateGate) {
  // A vertical field ramp at r uT/s (no heading change) on a still unit (no allowance for
  // turning): rejected when r > eps_dm.
  AttitudeSettings s = open_mag_gates();
  s.mag_rate_gate_ut_s = 6.0;
  const auto ramp = [&](double frac) -> Field {
    const double r = frac * s.mag_rate_gate_ut_s;
    return [r](double t) -> Vec3 { return kField + Vec3(0, 0, r * t); };
  };
  expect_gate(s, {0.9, 1.1}, ramp, &MagCounts::rate);
}

TEST(FilterGates, MagnetometerSteadinessGate) {
  // A vertical 2 Hz wobble of amplitude A: its largest deviation from the mean over the
  // steadiness window is A.
  AttitudeSettings s = open_mag_gates();
  s.mag_stable_tol_ut = 2.5;
  const auto wobble = [&](double frac) -> Field {
    const double A = frac * s.mag_stable_tol_ut;
    return [A](double t) -> Vec3 { return kField + Vec3(0, 0, A * std::sin(2.0 * kPi * 2.0 * t)); };
  };
  expect_gate(s, {0.85, 1.15}, wobble, &MagCounts::unsteady);
}

// ---- Bias update at rest through AttitudeFilter ---------------------------------------------

TEST(FilterGates, StandstillUpdatesTheBiasByTheKalmanGain) {
  // on_still: z = gyro mean, sigma = max(std, 0.02 deg/s) / sqrt(duration / 0.1 s).
  AttitudeSettings s;
  AttitudeFilter f(s);
  f.initialize(Vec3(0, 0, kGravity), nullptr, nullptr, nullptr);
  ImuSample x;
  x.acc = Vec3(0, 0, kGravity);
  x.has_acc = x.has_gyr = true;
  f.on_imu(x, 0.01);  // a gyro is present
  const Vec3 b0 = f.gyro_bias();
  const Mat3 Pbb = f.ekf().P().block<3, 3>(3, 3);
  StillWindow w;
  w.gyr_mean = Vec3(0.5, -1.0, 0.8) * kDegToRad;
  w.gyr_std = Vec3::Constant(0.1 * kDegToRad);
  w.duration_s = 2.0;
  f.on_still(w);
  ASSERT_EQ(f.diagnostics().zaru_fused, 1);
  const double sigma = 0.1 * kDegToRad / std::sqrt(w.duration_s / 0.1);
  const Mat3 S = Pbb + Mat3::Identity() * sigma * sigma;
  const Vec3 expected = b0 + Pbb * S.inverse() * (w.gyr_mean - b0);
  EXPECT_LT((f.gyro_bias() - expected).norm(), 1e-12);
  const Mat3 Pbb_expected = Pbb - Pbb * S.inverse() * Pbb;
  EXPECT_LT((f.ekf().P().block<3, 3>(3, 3) - Pbb_expected).cwiseAbs().maxCoeff(), 1e-15);
}

TEST(FilterGates, StandstillRateAndSteadinessGates) {
  // Accepted when |mean - b| <= zaru_max_rate and max std <= zaru_max_std; rejected beyond.
  const AttitudeSettings s;
  auto fused = [&](double rate_frac, double std_frac) {
    AttitudeFilter f(s);
    f.initialize(Vec3(0, 0, kGravity), nullptr, nullptr, nullptr);
    ImuSample x;
    x.acc = Vec3(0, 0, kGravity);
    x.has_acc = x.has_gyr = true;
    f.on_imu(x, 0.01);
    StillWindow w;
    w.gyr_mean = f.gyro_bias() + Vec3(0, 0, rate_frac * s.zaru_max_rate_rad_s);
    w.gyr_std = Vec3(0, std_frac * s.zaru_max_std_rad_s, 0);
    w.duration_s = 0.5;
    f.on_still(w);
    return f.diagnostics().zaru_fused == 1;
  };
  EXPECT_TRUE(fused(0.0, 0.5));
  EXPECT_TRUE(fused(0.9, 0.9));
  EXPECT_FALSE(fused(1.1, 0.5));
  EXPECT_FALSE(fused(0.0, 1.1));
}

}  // namespace
}  // namespace hips::estimation

// ---- The written-out rotations of unit axes --------------------------------------------------

namespace hips::estimation {
namespace {

using period_table::bits_of;

void expect_same_bits(const Vec3& a, const Vec3& b, int i) {
  for (int k = 0; k < 3; ++k) EXPECT_EQ(bits_of(a(k)), bits_of(b(k))) << "quaternion " << i;
}

TEST(UnitAxisRotation, SameBitsAsEigensProductForAttitudesWithoutZeros) {
  // The per-sample paths take them for Eigen's q * e_x and q^-1 * e_z: bit for bit.
  std::mt19937_64 rng(16);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 20000; ++i) {
    const Quat q = Quat(u(rng), u(rng), u(rng), u(rng)).normalized();
    expect_same_bits(rotate_unit_x(q), q * Vec3::UnitX(), i);
    expect_same_bits(unrotate_unit_z(q), q.conjugate() * Vec3::UnitZ(), i);
  }
}

// ---- The compass bias's cross covariance against an augmented 9-state filter ----------------

using Joint = Eigen::Matrix<double, 9, 9>;

/// [P C; C' B]: the error state's covariance with the heading bias's.
Joint joint_covariance(const AttitudeEkf& e) {
  const HeadingBias& b = e.heading_bias();
  Joint J;
  J << e.P(), b.cov_x, b.cov_x.transpose(), b.var;
  return J;
}

/// The textbook Kalman update of the augmented covariance (Joseph form).
template <int M>
void augmented_update(const Eigen::Matrix<double, M, 9>& H, double r, Joint* P) {
  using MatM = Eigen::Matrix<double, M, M>;
  const MatM S = H * *P * H.transpose() + r * MatM::Identity();
  const Eigen::Matrix<double, 9, M> K = *P * H.transpose() * S.inverse();
  const Joint I_KH = Joint::Identity() - K * H;
  *P = I_KH * *P * I_KH.transpose() + r * K * K.transpose();
}

TEST(EkfUpdate, TheCompassBiasBlockIsAnAugmentedFiltersExactly) {
  // The heading bias rides beside the 6-dof state with its 6x3 cross covariance: every
  // operation must leave [P C; C' B] as a 9-state filter would (prediction, accelerometer,
  // heading fix, biased compass heading, frame turn, tilt reset, bias reset).
  constexpr double kDeg = kDegToRad;
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n(0.0, 1.0);
  std::uniform_int_distribution<int> pick(0, 6);
  double worst[7] = {0.0};
  for (int trial = 0; trial < 40; ++trial) {
    AttitudeEkf e;
    e.initialize(axis_angle(0.3 * n(rng), Vec3(n(rng), n(rng), n(rng))), Vec3::Zero(), 2 * kDeg,
                 10 * kDeg, 0.5 * kDeg);
    e.heading_bias().var.diagonal() = Vec3(16.0, 9.0, 25.0) * kDeg * kDeg;
    for (int k = 0; k < 200; ++k) {
      const int op = pick(rng);
      const Quat q = e.q();
      Joint ref = joint_covariance(e);
      if (op == 0) {
        const double dt = 0.01, gn = 3e-3, rw = 1e-4;
        e.predict(Vec3(0.5 * n(rng), 0.5 * n(rng), 0.5 * n(rng)), dt, gn, rw);
        Joint Phi = Joint::Identity();
        Phi.block<3, 3>(0, 3) = -q.toRotationMatrix() * dt;
        ref = Phi * ref * Phi.transpose();
        ref.diagonal().head<3>().array() += gn * gn * dt;
        ref.diagonal().segment<3>(3).array() += rw * rw * dt;
      } else if (op == 1) {
        MeasJacobian<3> H;
        accel_model(q, kGravity, &H);
        const Vec3 a = q.conjugate() * Vec3(0.1 * n(rng), 0.1 * n(rng), kGravity);
        if (!e.fuse_accel(a, kGravity, 0.7, 1e12).fused) continue;
        Eigen::Matrix<double, 3, 9> Ha = Eigen::Matrix<double, 3, 9>::Zero();
        Ha.leftCols<6>() = H;
        augmented_update<3>(Ha, 0.49, &ref);
      } else if (op == 2 || op == 3) {
        MeasJacobian<1> H;
        const Vec3 v = op == 2 ? Vec3::UnitX() : Vec3(n(rng), n(rng), 0.3 * n(rng));
        heading_model(q, v, &H);
        Eigen::Matrix<double, 1, 9> Ha;
        if (op == 2) {
          if (!e.fuse_heading(v, 0.05 * n(rng), 2 * kDeg, 1e12).fused) continue;
          Ha << H, 0.0, 0.0, 0.0;
          augmented_update<1>(Ha, 4 * kDeg * kDeg, &ref);
        } else {
          if (!e.fuse_biased_heading(v, 0.05 * n(rng), kDeg * kDeg, 1e12).fused) continue;
          Ha << H, 1.0, 1.0, 1.0;
          augmented_update<1>(Ha, kDeg * kDeg, &ref);
        }
      } else if (op == 4) {
        const double d = n(rng);
        e.turn_frame(d);
        Joint T = Joint::Identity();
        T.block<3, 3>(0, 0) = Eigen::AngleAxisd(d, Vec3::UnitZ()).toRotationMatrix();
        ref = T * ref * T.transpose();
      } else if (op == 5) {
        e.reset_tilt(q.conjugate() * Vec3::UnitZ(), kDeg);
        for (int i = 0; i < 2; ++i) {
          ref.row(i).setZero();
          ref.col(i).setZero();
          ref(i, i) = kDeg * kDeg;
        }
      } else {
        e.set_bias(e.bias(), 0.1 * kDeg);
        ref.block<3, 9>(3, 0).setZero();
        ref.block<9, 3>(0, 3).setZero();
        ref.block<3, 3>(3, 3) = Mat3::Identity() * 0.01 * kDeg * kDeg;
      }
      const Joint got = joint_covariance(e);
      worst[op] =
          std::max(worst[op], (got - ref).cwiseAbs().maxCoeff() / ref.cwiseAbs().maxCoeff());
    }
  }
  const char* names[7] = {"predict",    "accel",      "heading fix", "biased heading",
                          "turn_frame", "reset_tilt", "set_bias"};
  for (int op = 0; op < 7; ++op) EXPECT_LT(worst[op], 1e-9) << names[op];
}

}  // namespace
}  // namespace hips::estimation
