// Six-position accelerometer fit (bias, scale, non-orthogonality), gyro bias and turntable gyro
// scale on simulated recordings with noise and known errors; bad recordings refused.
#include <gtest/gtest.h>

#include "firmware/calibration/imu_calibration.hpp"
#include "tests/calibration/calib_test_util.hpp"

namespace hips::calibration {
namespace {

simcal::Options bad_options(const std::string& bad) {
  simcal::Options o;
  o.bad = bad;
  return o;
}

SegmentReport segments_of(const std::string& path, const SegmentParams& p = SegmentParams{}) {
  SegmentReport r;
  std::string err;
  EXPECT_TRUE(find_segments(path, p, &r, &err)) << err;
  return r;
}

AccelFitResult fit_six_position(const simcal::Truth& t, const simcal::Options& o,
                                SegmentReport* segs_out = nullptr) {
  const std::string path = test::simulate("six-position", t, o, "six.csv");
  const SegmentReport segs = segments_of(path);
  if (segs_out) *segs_out = segs;
  return fit_accelerometer(segs);
}

TEST(StaticSegments, FindsEveryPoseAndItsStatistics) {
  const simcal::Truth t;
  simcal::Options o;
  const SegmentReport r = segments_of(test::simulate("six-position", t, o, "six.csv"));
  ASSERT_EQ(r.accepted.size(), 14u);
  for (const auto& s : r.accepted) {
    EXPECT_GT(s.duration_s(), 8.5);  // 10 s poses, trimmed
    EXPECT_LT(s.duration_s(), 10.0);
    EXPECT_NEAR(s.acc_std.maxCoeff(), t.acc_noise, 0.003);
    EXPECT_NEAR(s.gyr_std.maxCoeff(), t.gyr_noise, 0.0005);
    EXPECT_LT((s.gyr_mean - t.gyr_bias).norm(), 0.001);
  }
  // Handling in between is never taken for a pose.
  for (const auto& s : r.rejected) EXPECT_NE(s.reason, RejectReason::kMoving) << s.why;
}

TEST(StaticSegments, ThresholdsAreInPhysicalUnitsAtAnyRate) {
  for (double hz : {50.0, 200.0, 500.0}) {
    simcal::Options o;
    o.imu_rate_hz = hz;
    const SegmentReport r =
        segments_of(test::simulate("six-position", simcal::Truth{}, o, "six.csv"));
    EXPECT_EQ(r.accepted.size(), 14u) << hz << " Hz";
  }
}

TEST(StaticSegments, ShortRestIsRejectedAsTooShort) {
  simcal::Options o;
  o.hold_s = 2.5;  // 2.5 s poses: 1.5 s after trimming 0.5 s at each end
  const SegmentReport r =
      segments_of(test::simulate("six-position", simcal::Truth{}, o, "six.csv"));
  EXPECT_TRUE(r.accepted.empty());
  ASSERT_GE(r.rejected.size(), 14u);
  for (const auto& s : r.rejected) {
    EXPECT_EQ(s.reason, RejectReason::kTooShort);
    EXPECT_NE(s.why.find("too short"), std::string::npos);
  }
  EXPECT_NE(fit_accelerometer(r).reason.find("only 0 usable static orientations, need 6"),
            std::string::npos);
}

TEST(AccelFit, RecoversBiasScaleAndNonOrthogonality) {
  const simcal::Truth t;
  const AccelFitResult r = fit_six_position(t, simcal::Options{});
  ASSERT_TRUE(r.ok) << r.reason;
  EXPECT_TRUE(r.nonorthogonality_estimated);
  EXPECT_EQ(r.orientations.size(), 14u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(r.accel.bias(i), t.acc_bias(i), 0.01) << i;                  // m/s^2
    EXPECT_NEAR(r.errors.scale_error(i), t.acc_scale_error(i), 0.001) << i;  // 0.1 %
    EXPECT_NEAR(r.errors.nonorthogonality_rad(i) * kRadToDeg, t.acc_nonorth_rad(i) * kRadToDeg, 0.1)
        << i;  // deg
  }
  EXPECT_LT(r.residual_rms, 0.005);
  // The closed form (its start) is the classic six-position result: close, not as good.
  EXPECT_LT((r.classic_bias - t.acc_bias).norm(), 0.1);
  // Calibrated poses read g.
  for (const auto& o : r.orientations)
    EXPECT_NEAR((r.accel.matrix * (o.acc_mean - r.accel.bias)).norm(), kGravity, 0.01);
}

TEST(AccelFit, RecoversLargerErrorsWithOtherSeeds) {
  simcal::Truth t;
  t.acc_bias = Vec3(-0.4, 0.3, -0.25);
  t.acc_scale_error = Vec3(-0.03, 0.02, 0.025);
  t.acc_nonorth_rad = Vec3(-1.0, 0.8, -0.6) * kDegToRad;
  t.acc_noise = 0.03;
  for (uint64_t seed : {2u, 3u, 4u}) {
    simcal::Options o;
    o.seed = seed;
    const AccelFitResult r = fit_six_position(t, o);
    ASSERT_TRUE(r.ok) << r.reason;
    EXPECT_LT((r.accel.bias - t.acc_bias).cwiseAbs().maxCoeff(), 0.01) << seed;
    EXPECT_LT((r.errors.scale_error - t.acc_scale_error).cwiseAbs().maxCoeff(), 0.001) << seed;
    EXPECT_LT((r.errors.nonorthogonality_rad - t.acc_nonorth_rad).cwiseAbs().maxCoeff() * kRadToDeg,
              0.1)
        << seed;
  }
}

TEST(AccelFit, SixAxisPosesOnlyGiveBiasAndScaleWithoutNonOrthogonality) {
  simcal::Truth t;
  t.acc_nonorth_rad.setZero();
  simcal::Options o;
  o.poses = 6;
  const AccelFitResult r = fit_six_position(t, o);
  ASSERT_TRUE(r.ok) << r.reason;
  EXPECT_FALSE(r.nonorthogonality_estimated);
  EXPECT_EQ(r.accel.matrix(1, 0), 0.0);
  EXPECT_LT((r.accel.bias - t.acc_bias).cwiseAbs().maxCoeff(), 0.01);
  EXPECT_LT((r.errors.scale_error - t.acc_scale_error).cwiseAbs().maxCoeff(), 0.001);
}

TEST(GyroBias, IsTheMeanOfTheStaticGyro) {
  const simcal::Truth t;
  const AccelFitResult r = fit_six_position(t, simcal::Options{});
  ASSERT_TRUE(r.ok) << r.reason;
  ASSERT_TRUE(r.gyro.bias_valid);
  for (int i = 0; i < 3; ++i)
    EXPECT_NEAR(r.gyro.bias(i) * kRadToDeg, t.gyr_bias(i) * kRadToDeg, 0.02) << i;  // deg/s
  EXPECT_LT(r.gyro_bias_std * kRadToDeg, 0.005);
}

TEST(AccelFit, RefusesTooFewOrientations) {
  const AccelFitResult r = fit_six_position(simcal::Truth{}, bad_options("too-few"));
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.reason.find("only 5 usable static orientations, need 6"), std::string::npos)
      << r.reason;
}

TEST(AccelFit, RefusesAPoseWithMotion) {
  simcal::Options o;
  o.bad = "motion";
  SegmentReport segs;
  const AccelFitResult r = fit_six_position(simcal::Truth{}, o, &segs);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.reason.find("is not static"), std::string::npos) << r.reason;
  EXPECT_NE(r.reason.find("moving"), std::string::npos) << r.reason;
  int moving = 0;
  for (const auto& s : segs.rejected) moving += s.reason == RejectReason::kMoving ? 1 : 0;
  EXPECT_EQ(moving, 1);
  EXPECT_EQ(segs.accepted.size(), 13u);
}

TEST(AccelFit, RefusesOrientationsThatDoNotSpan) {
  const AccelFitResult r = fit_six_position(simcal::Truth{}, bad_options("no-span"));
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.reason.find("orientations do not span: axis x never pointed up"), std::string::npos)
      << r.reason;
}

TEST(AccelFit, RefusesSlowRotationThatLooksStatic) {
  // Segments with a steady gyro mean that differs from the others': a slow turn.
  SegmentReport segs =
      segments_of(test::simulate("six-position", simcal::Truth{}, simcal::Options{}, "six.csv"));
  ASSERT_GE(segs.accepted.size(), 14u);
  segs.accepted[4].gyr_mean += Vec3(0.0, 0.0, 0.5 * kDegToRad);
  const AccelFitResult r = fit_accelerometer(segs);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.reason.find("gyro mean differs"), std::string::npos) << r.reason;
}

TEST(AccelFit, RefusesLargeResidual) {
  SegmentReport segs =
      segments_of(test::simulate("six-position", simcal::Truth{}, simcal::Options{}, "six.csv"));
  segs.accepted[2].acc_mean *= 1.05;  // one pose reads 5 % high: no ellipsoid explains it
  const AccelFitResult r = fit_accelerometer(segs);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.reason.find("residual too large"), std::string::npos) << r.reason;
}

TEST(GyroScale, TurntableGivesScaleWithinAThousandth) {
  const simcal::Truth t;
  for (double rate : {45.0, 90.0, 200.0}) {
    simcal::Options o;
    o.rate_deg_s = rate;
    const SegmentReport segs =
        segments_of(test::simulate("turntable", t, o, "turn.csv"), turntable_segment_params());
    GyroScaleParams p;
    p.rate_rad_s = rate * kDegToRad;
    const GyroScaleResult r = fit_gyro_scale(segs, p);
    ASSERT_TRUE(r.ok) << r.reason;
    EXPECT_EQ(r.segments_used, 6);
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(r.scale_error(i), t.gyr_scale_error(i), 0.001) << rate << " axis " << i;
      EXPECT_NEAR(r.bias_from_turns(i), t.gyr_bias(i), 0.05 * kDegToRad) << i;
    }
  }
}

TEST(GyroScale, RefusesMissingSense) {
  const SegmentReport segs =
      segments_of(test::simulate("turntable", simcal::Truth{}, bad_options("too-few"), "turn.csv"),
                  turntable_segment_params());
  GyroScaleParams p;
  p.rate_rad_s = 90.0 * kDegToRad;
  const GyroScaleResult r = fit_gyro_scale(segs, p);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(
      r.reason.find("turntable segments not found: no steady negative (ccl) rotation about z"),
      std::string::npos)
      << r.reason;
}

TEST(GyroScale, RefusesAnInconsistentRate) {
  const SegmentReport segs =
      segments_of(test::simulate("turntable", simcal::Truth{}, simcal::Options{}, "turn.csv"),
                  turntable_segment_params());
  GyroScaleParams p;
  p.rate_rad_s = 80.0 * kDegToRad;  // the table turned at 90
  const GyroScaleResult r = fit_gyro_scale(segs, p);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.reason.find("rate inconsistent"), std::string::npos) << r.reason;
  // A six-position recording has no turns at all.
  const SegmentReport six =
      segments_of(test::simulate("six-position", simcal::Truth{}, simcal::Options{}, "six.csv"),
                  turntable_segment_params());
  p.rate_rad_s = 90.0 * kDegToRad;
  EXPECT_NE(fit_gyro_scale(six, p).reason.find("turntable segments not found"), std::string::npos);
}

}  // namespace
}  // namespace hips::calibration
