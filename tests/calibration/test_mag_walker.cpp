// Magnetometer ellipsoid fit and the walker's activity threshold on simulated recordings.
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <random>

#include "firmware/calibration/mag_calibration.hpp"
#include "firmware/calibration/static_segments.hpp"
#include "firmware/calibration/walker_calibration.hpp"
#include "tests/calibration/calib_test_util.hpp"

namespace hips::calibration {
namespace {

std::vector<MagSample> mag_of(const std::string& path, std::vector<ImuSample>* imu = nullptr) {
  SegmentReport segs;
  std::vector<MagSample> mag;
  std::string err;
  EXPECT_TRUE(find_segments(path, SegmentParams{}, &segs, &err, &mag, imu)) << err;
  return mag;
}

// Largest element-wise relative error of A against the truth (relative to |A_true|).
double matrix_error(const Mat3& A, const Mat3& A_true) {
  return (A - A_true).cwiseAbs().maxCoeff() / A_true.norm() * std::sqrt(3.0);
}

TEST(MagFit, RecoversHardAndSoftIronWithKnownField) {
  const simcal::Truth t;
  const std::vector<MagSample> mag =
      mag_of(test::simulate("mag-rotation", t, simcal::Options{}, "mag.csv"));
  MagFitParams p;
  p.field_ut = t.field_ut;
  const MagFitResult r = fit_magnetometer(mag, p);
  ASSERT_TRUE(r.ok) << r.reason;
  EXPECT_LT((r.mag.hard_iron - t.hard_iron).cwiseAbs().maxCoeff(), 0.5);  // uT
  // Soft iron within 1 %: each element, relative to the matrix' scale (|A| / sqrt 3 ~ 1).
  EXPECT_LT(matrix_error(r.mag.soft_iron, t.soft_iron), 0.01);
  EXPECT_LT((r.mag.soft_iron - r.mag.soft_iron.transpose()).norm(), 1e-12);
  EXPECT_NEAR(r.residual_rms_ut, t.mag_noise, 0.1);
  EXPECT_LE(r.residual_rms_ut, r.algebraic_residual_rms_ut + 1e-9);
  EXPECT_GT(r.coverage, 0.8);
  EXPECT_GT(r.spread_eigenvalues(0), 0.15);
  // Calibrated samples have the field's magnitude.
  for (std::size_t i = 0; i < mag.size(); i += 97)
    EXPECT_NEAR((r.mag.soft_iron * (mag[i].mag - r.mag.hard_iron)).norm(), t.field_ut, 1.5);
}

TEST(MagFit, WithoutTheFieldTheScaleIsNormalised) {
  const simcal::Truth t;
  const std::vector<MagSample> mag =
      mag_of(test::simulate("mag-rotation", t, simcal::Options{}, "mag.csv"));
  const MagFitResult r = fit_magnetometer(mag);
  ASSERT_TRUE(r.ok) << r.reason;
  EXPECT_NEAR(r.mag.soft_iron.determinant(), 1.0, 1e-9);
  const double c = std::cbrt(t.soft_iron.determinant());
  EXPECT_LT(matrix_error(r.mag.soft_iron, t.soft_iron / c), 0.01);
  EXPECT_NEAR(r.mag.field_ut, t.field_ut / c, 0.01 * t.field_ut);
  EXPECT_LT((r.mag.hard_iron - t.hard_iron).cwiseAbs().maxCoeff(), 0.5);
}

TEST(MagFit, GaussNewtonImprovesOnTheAlgebraicStart) {
  // Noisy readings over a part of the sphere only: the algebraic fit is biased there.
  const simcal::Truth t;
  std::mt19937_64 rng(3);
  std::normal_distribution<double> noise(0.0, 1.5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Mat3 S = t.soft_iron.inverse();
  std::vector<MagSample> m;
  while (m.size() < 3000) {
    Vec3 d(u(rng), u(rng), u(rng));
    if (d.norm() > 1.0 || d.norm() < 0.1) continue;
    d.normalize();
    if (d.z() < -0.3) continue;
    MagSample s;
    s.mag = S * (t.field_ut * d) + t.hard_iron + Vec3(noise(rng), noise(rng), noise(rng));
    m.push_back(s);
  }
  MagFitParams p;
  p.field_ut = t.field_ut;
  p.max_residual_rms_ut = 5.0;
  const MagFitResult r = fit_magnetometer(m, p);
  ASSERT_TRUE(r.ok) << r.reason;
  EXPECT_GT(r.iterations, 1);
  EXPECT_LT(r.residual_rms_ut, r.algebraic_residual_rms_ut - 0.005);
  EXPECT_LT((r.mag.hard_iron - t.hard_iron).cwiseAbs().maxCoeff(), 1.5);
}

TEST(MagFit, RefusesATurnInOnePlane) {
  const std::vector<MagSample> mag = mag_of(test::simulate(
      "mag-rotation", simcal::Truth{},
      [] {
        simcal::Options o;
        o.bad = "one-plane";
        return o;
      }(),
      "mag.csv"));
  const MagFitResult r = fit_magnetometer(mag);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.reason.find("coverage too poor"), std::string::npos) << r.reason;
  EXPECT_LT(r.coverage, 0.5);
}

TEST(MagFit, RefusesTooFewSamplesAndNonEllipsoids) {
  std::vector<MagSample> few(50);
  EXPECT_NE(fit_magnetometer(few).reason.find("only 50 magnetometer samples"), std::string::npos);
  // Points on a cube's surface: well spread, but not an ellipsoid.
  std::vector<MagSample> cube;
  for (int f = 0; f < 6; ++f)
    for (int i = 0; i < 20; ++i)
      for (int j = 0; j < 20; ++j) {
        const double u = -40.0 + 4.0 * i + 2.0, v = -40.0 + 4.0 * j + 2.0;
        const double s = (f % 2) ? 40.0 : -40.0;
        MagSample m;
        m.mag = f / 2 == 0 ? Vec3(s, u, v) : f / 2 == 1 ? Vec3(u, s, v) : Vec3(u, v, s);
        cube.push_back(m);
      }
  const MagFitResult r = fit_magnetometer(cube);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.reason.find("residual too large"), std::string::npos) << r.reason;
}

TEST(ActivityThreshold, LiesBetweenStillAndWalkingVariances) {
  std::vector<ImuSample> imu;
  mag_of(test::simulate("walk", simcal::Truth{}, simcal::Options{}, "walk.csv"), &imu);
  const ActivityResult r = fit_activity_threshold(imu);
  ASSERT_TRUE(r.ok) << r.reason;
  const double still_var = 0.015 * 0.015;                 // accelerometer noise only
  const double walk_var = 0.5 * (2.5 * 2.5 + 0.8 * 0.8);  // vertical harmonics
  EXPECT_GT(r.threshold, 5.0 * still_var);
  EXPECT_LT(r.threshold, 0.2 * walk_var);
  EXPECT_GE(r.still_windows, 8);
  EXPECT_GE(r.walk_windows, 28);
}

TEST(ActivityThreshold, RefusesAWalkWithoutStillPeriod) {
  std::vector<ImuSample> imu;
  mag_of(test::simulate("walk", simcal::Truth{}, simcal::Options{}, "walk.csv"), &imu);
  // Keep only the walking part (5 s .. 35 s after the start).
  const int64_t t0 = imu.front().t_us;
  std::vector<ImuSample> walking;
  for (const auto& s : imu)
    if (s.t_us >= t0 + 5500000 && s.t_us < t0 + 34500000) walking.push_back(s);
  const ActivityResult r = fit_activity_threshold(walking);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.reason.find("overlap"), std::string::npos) << r.reason;
}

}  // namespace
}  // namespace hips::calibration
