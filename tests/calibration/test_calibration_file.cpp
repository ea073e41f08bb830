// The calibration file: round trip, parse errors naming file:line: key, apply().
#include <gtest/gtest.h>

#include "tests/support/alloc_counter.hpp"

#include <atomic>
#include <cstdlib>
#include <fstream>
#include <new>
#include <vector>

#include "firmware/calibration/calibration_file.hpp"
#include "tests/calibration/calib_test_util.hpp"

// Counts global allocations, to show that apply() allocates nothing.
namespace {}  // namespace

namespace hips::calibration {
namespace {

Calibration sample_calibration() {
  Calibration c = simcal::Truth{}.ideal_calibration();
  c.walker.step_k_valid = c.walker.activity_valid = true;
  c.walker.step_k = 0.4712345678901234;
  c.walker.activity_threshold = 0.0123;
  c.accel.bias(1) = 1.0 / 3.0;  // needs all 17 digits
  return c;
}

void expect_same(const Calibration& a, const Calibration& b) {
  EXPECT_EQ(a.accel.valid, b.accel.valid);
  EXPECT_EQ(a.accel.bias, b.accel.bias);
  EXPECT_EQ(a.accel.matrix, b.accel.matrix);
  EXPECT_EQ(a.gyro.bias_valid, b.gyro.bias_valid);
  EXPECT_EQ(a.gyro.scale_valid, b.gyro.scale_valid);
  EXPECT_EQ(a.gyro.bias, b.gyro.bias);
  EXPECT_EQ(a.gyro.scale_error, b.gyro.scale_error);
  EXPECT_EQ(a.mag.valid, b.mag.valid);
  EXPECT_EQ(a.mag.hard_iron, b.mag.hard_iron);
  EXPECT_EQ(a.mag.soft_iron, b.mag.soft_iron);
  EXPECT_EQ(a.mag.field_ut, b.mag.field_ut);
  EXPECT_EQ(a.walker.step_k_valid, b.walker.step_k_valid);
  EXPECT_EQ(a.walker.step_k, b.walker.step_k);
  EXPECT_EQ(a.walker.activity_valid, b.walker.activity_valid);
  EXPECT_EQ(a.walker.activity_threshold, b.walker.activity_threshold);
}

std::string parse_error(const std::string& text) {
  Calibration c;
  std::string err;
  EXPECT_FALSE(parse_calibration(text, "cal.toml", &c, &err)) << text;
  return err;
}

constexpr const char* kHead = "[hips-calibration]\nversion = 1\n";

TEST(CalibrationFile, RoundTripIsExact) {
  const Calibration c = sample_calibration();
  const std::string path = test::tmp_path("cal.toml");
  std::string err;
  ASSERT_TRUE(write_calibration(path, c, &err)) << err;
  Calibration back;
  ASSERT_TRUE(read_calibration(path, &back, &err)) << err;
  expect_same(c, back);
  // Writing what was read gives the same text.
  EXPECT_EQ(format_calibration(c), format_calibration(back));
}

TEST(CalibrationFile, PartialFileLeavesOtherSectionsInvalid) {
  Calibration c;
  std::string err;
  ASSERT_TRUE(parse_calibration(
      std::string(kHead) + "[gyroscope]\nscale_error = [0.01, 0, -0.01]\n", "cal.toml", &c, &err))
      << err;
  EXPECT_FALSE(c.accel.valid);
  EXPECT_FALSE(c.mag.valid);
  EXPECT_FALSE(c.gyro.bias_valid);
  EXPECT_TRUE(c.gyro.scale_valid);
  EXPECT_DOUBLE_EQ(c.gyro.scale_error(2), -0.01);  // integers are accepted as numbers
}

TEST(CalibrationFile, ErrorsNameFileLineAndKey) {
  EXPECT_EQ(parse_error(std::string(kHead) + "[accelerometer]\nbias = [1, 2]\nmatrix = 3\n"),
            "cal.toml:4: [accelerometer] bias: expected an array of 3 numbers");
  EXPECT_EQ(
      parse_error(std::string(kHead) +
                  "[accelerometer]\nbias = [0, 0, 0]\n\nmatrix = [[1,0,0],[0,1,0],[0,\"x\",1]]\n"),
      "cal.toml:6: [accelerometer] matrix[2][1]: expected a number");
  EXPECT_EQ(parse_error(std::string(kHead) + "[accelerometer]\nbias = [0, 0, 0]\n"),
            "cal.toml:3: [accelerometer] matrix: missing");
  EXPECT_EQ(parse_error(std::string(kHead) + "[walker]\nstep_k = 0.4\nstep_kk = 1\n"),
            "cal.toml:5: [walker] step_kk: unknown key");
  EXPECT_EQ(parse_error(std::string(kHead) + "[magnetometr]\n"),
            "cal.toml:3: [magnetometr]: unknown section");
  EXPECT_EQ(parse_error("[hips-calibration]\nversion = 2\n"),
            "cal.toml:2: [hips-calibration] version: unsupported version 2 (this build reads 1)");
  EXPECT_EQ(parse_error("[walker]\nstep_k = 0.4\n"),
            "cal.toml:1: [hips-calibration]: missing (not a calibration file?)");
  EXPECT_EQ(parse_error(std::string(kHead) + "[walker]\nstep_k = -0.4\n"),
            "cal.toml:4: [walker] step_k: must be positive");
  EXPECT_EQ(
      parse_error(std::string(kHead) +
                  "[magnetometer]\nhard_iron = [0,0,0]\nsoft_iron = [[1,0,0],[0,-1,0],[0,0,1]]\n"),
      "cal.toml:5: [magnetometer] soft_iron: must have a positive determinant");
  EXPECT_EQ(parse_error(std::string(kHead) + "[gyroscope]\nbias = [nan, 0, 0]\n"),
            "cal.toml:4: [gyroscope] bias[0]: must be finite");
  // TOML syntax errors keep toml++'s description, with the place.
  const std::string syntax = parse_error(std::string(kHead) + "[walker]\nstep_k = = 1\n");
  EXPECT_EQ(syntax.rfind("cal.toml:4: ", 0), 0u) << syntax;
}

TEST(CalibrationFile, MissingFileIsAnErrorNamingThePath) {
  Calibration c;
  std::string err;
  EXPECT_FALSE(read_calibration("/nonexistent/cal.toml", &c, &err));
  EXPECT_NE(err.find("/nonexistent/cal.toml"), std::string::npos) << err;
}

TEST(CalibrationApply, UndoesTheInjectedErrors) {
  const simcal::Truth t;
  const Calibration c = t.ideal_calibration();
  const Mat3 km = c.accel.matrix.inverse();
  const Vec3 f(1.0, -2.0, 9.5), w(0.3, -0.2, 1.1), h(20.0, 10.0, -40.0);
  ImuSample s;
  s.has_acc = s.has_gyr = true;
  s.acc = km * f + t.acc_bias;
  s.gyr = (Vec3::Ones() + t.gyr_scale_error).cwiseProduct(w) + t.gyr_bias;
  apply(c, s);
  EXPECT_LT((s.acc - f).norm(), 1e-12);
  EXPECT_LT((s.gyr - w).norm(), 1e-12);
  MagSample m;
  m.mag = t.soft_iron.inverse() * h + t.hard_iron;
  apply(c, m);
  EXPECT_LT((m.mag - h).norm(), 1e-10);
  // An empty calibration changes nothing; a missing gyro is left alone.
  ImuSample r;
  r.has_acc = true;
  r.acc = f;
  r.gyr = w;
  apply(Calibration{}, r);
  EXPECT_EQ(r.acc, f);
  apply(c, r);
  EXPECT_EQ(r.gyr, w);
}

TEST(CalibrationApply, AllocatesNothing) {
  const Calibration c = simcal::Truth{}.ideal_calibration();
  ImuSample s;
  s.has_acc = s.has_gyr = true;
  MagSample m;
  const long before0 = hips::test::heap_allocations();
  {
    std::vector<int> v(100);  // the counter does count
    v[5] = 3;
    EXPECT_GT(hips::test::heap_allocations(), before0);
  }
  const long before = hips::test::heap_allocations();
  for (int i = 0; i < 1000; ++i) {
    s.acc = Vec3(0.1 * i, 1.0, 9.8);
    s.gyr = Vec3(0.01, -0.02 * i, 0.03);
    m.mag = Vec3(20.0, 5.0 * i, -40.0);
    apply(c, s);
    apply(c, m);
  }
  EXPECT_EQ(hips::test::heap_allocations(), before);
  EXPECT_TRUE(s.acc.allFinite() && m.mag.allFinite());
}

TEST(CalibrationApply, ErrorsConventionRoundTrips) {
  AccelErrors e{Vec3(0.01, -0.02, 0.003), Vec3(0.01, -0.004, 0.002)};
  const AccelErrors back = accel_errors(accel_matrix_from_errors(e));
  EXPECT_LT((back.scale_error - e.scale_error).norm(), 1e-14);
  EXPECT_LT((back.nonorthogonality_rad - e.nonorthogonality_rad).norm(), 1e-14);
  const Mat3 T = accel_matrix_from_errors(e);
  EXPECT_EQ(T(0, 1), 0.0);
  EXPECT_EQ(T(0, 2), 0.0);
  EXPECT_EQ(T(1, 2), 0.0);
}

}  // namespace
}  // namespace hips::calibration
