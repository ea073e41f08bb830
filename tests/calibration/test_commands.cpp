// The subcommands: exit codes 0/1/2, one-line reason, -o merging, and hips-sim-calib's files.
#include <gtest/gtest.h>

#include <fstream>
#include <vector>

#include "firmware/calibration/calibration_file.hpp"
#include "firmware/calibration/commands.hpp"
#include "tests/calibration/calib_test_util.hpp"

namespace hips::calibration {
namespace {

using Cmd = int (*)(int, char**);

int run(Cmd cmd, std::vector<std::string> args, std::string* err_out = nullptr) {
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  ::testing::internal::CaptureStderr();
  ::testing::internal::CaptureStdout();
  const int rc = cmd(static_cast<int>(args.size()), argv.data());
  const std::string out = ::testing::internal::GetCapturedStdout();
  const std::string err = ::testing::internal::GetCapturedStderr();
  if (err_out) *err_out = err;
  return rc;
}

std::string last_line(const std::string& s) {
  std::string t = s;
  while (!t.empty() && t.back() == '\n') t.pop_back();
  const auto p = t.rfind('\n');
  return p == std::string::npos ? t : t.substr(p + 1);
}

simcal::Options bad(const std::string& b) {
  simcal::Options o;
  o.bad = b;
  return o;
}

TEST(Commands, UsageErrorsExitTwo) {
  EXPECT_EQ(run(cmd_calibrate_imu, {"calibrate-imu"}), 2);
  EXPECT_EQ(run(cmd_calibrate_imu, {"calibrate-imu", "a.csv", "--bogus"}), 2);
  EXPECT_EQ(run(cmd_calibrate_imu, {"calibrate-imu", "a.csv", "-o"}), 2);
  EXPECT_EQ(run(cmd_calibrate_gyro_scale, {"calibrate-gyro-scale", "a.csv"}), 2);
  EXPECT_EQ(run(cmd_calibrate_gyro_scale, {"calibrate-gyro-scale", "a.csv", "--rate", "x"}), 2);
  EXPECT_EQ(run(cmd_calibrate_mag, {"calibrate-mag", "a.csv", "b.csv"}), 2);
  EXPECT_EQ(run(cmd_calibrate_mag, {"calibrate-mag", "--help"}), 0);
}

TEST(Commands, UnreadableRecordingExitsOneWithTheReason) {
  std::string err;
  EXPECT_EQ(run(cmd_calibrate_imu, {"calibrate-imu", "/nonexistent.csv"}, &err), 1);
  EXPECT_NE(last_line(err).find("/nonexistent.csv"), std::string::npos) << err;
}

TEST(Commands, EmptyRecordingIsRefusedNamingTheFile) {
  const std::string path = test::tmp_path("empty.csv");
  {
    std::ofstream f(path);
    f << "# hips-recording 1\nt_us,kind,v1,v2,v3\n";
  }
  std::string err;
  EXPECT_EQ(run(cmd_calibrate_imu, {"calibrate-imu", path}, &err), 1);
  EXPECT_NE(last_line(err).find(path + ": no usable"), std::string::npos) << err;
  EXPECT_EQ(run(cmd_calibrate_mag, {"calibrate-mag", path}, &err), 1);
}

TEST(Commands, DamagedRowsAreSkippedAndTheCalibrationStillWorks) {
  const simcal::Truth t;
  const std::string six = test::simulate("six-position", t, simcal::Options{}, "six.csv");
  // Every 500th line garbled, a NaN, a clock step back, and a power cut mid-line at the end.
  std::ifstream in(six);
  const std::string damaged = test::tmp_path("damaged.csv");
  std::ofstream out(damaged);
  std::string line;
  long n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (n > 10 && n % 500 == 0) line = "12x,acc,1,2";
    if (n == 4001) line = "999999999,acc,nan,0,9.8";
    if (n == 6001) line = "5,acc,0,0,9.8";
    out << line << "\n";
  }
  out << "99999999999,acc,0.1";
  out.close();
  std::string err;
  const std::string cal = test::tmp_path("cal.toml");
  ASSERT_EQ(run(cmd_calibrate_imu, {"calibrate-imu", damaged, "-o", cal}, &err), 0) << err;
  Calibration c;
  ASSERT_TRUE(read_calibration(cal, &c, &err)) << err;
  EXPECT_LT((c.accel.bias - t.acc_bias).cwiseAbs().maxCoeff(), 0.01);
}

TEST(Commands, FullCalibrationMergesIntoOneFile) {
  const simcal::Truth t;
  const std::string six = test::simulate("six-position", t, simcal::Options{}, "six.csv");
  const std::string turn = test::simulate("turntable", t, simcal::Options{}, "turn.csv");
  const std::string mag = test::simulate("mag-rotation", t, simcal::Options{}, "mag.csv");
  const std::string walk = test::simulate("walk", t, simcal::Options{}, "walk.csv");
  const std::string out = test::tmp_path("unit.toml");
  std::string err;
  ASSERT_EQ(run(cmd_calibrate_imu, {"calibrate-imu", six, "-o", out}, &err), 0) << err;
  ASSERT_EQ(run(cmd_calibrate_gyro_scale, {"calibrate-gyro-scale", turn, "--rate", "90", "-o", out},
                &err),
            0)
      << err;
  ASSERT_EQ(run(cmd_calibrate_mag, {"calibrate-mag", mag, "--field", "48", "-o", out}, &err), 0)
      << err;
  ASSERT_EQ(
      run(cmd_calibrate_walker, {"calibrate-walker", walk, "--step-k", "0.47", "-o", out}, &err), 0)
      << err;
  Calibration c;
  ASSERT_TRUE(read_calibration(out, &c, &err)) << err;
  ASSERT_TRUE(c.accel.valid && c.gyro.bias_valid && c.gyro.scale_valid && c.mag.valid &&
              c.walker.step_k_valid && c.walker.activity_valid);
  EXPECT_LT((c.accel.bias - t.acc_bias).cwiseAbs().maxCoeff(), 0.01);
  EXPECT_LT((c.gyro.bias - t.gyr_bias).cwiseAbs().maxCoeff(), 0.02 * kDegToRad);
  EXPECT_LT((c.gyro.scale_error - t.gyr_scale_error).cwiseAbs().maxCoeff(), 0.001);
  EXPECT_LT((c.mag.hard_iron - t.hard_iron).cwiseAbs().maxCoeff(), 0.5);
  EXPECT_DOUBLE_EQ(c.walker.step_k, 0.47);
  // A later calibrate-imu keeps the turntable's scale.
  ASSERT_EQ(run(cmd_calibrate_imu, {"calibrate-imu", six, "-o", out}, &err), 0) << err;
  Calibration again;
  ASSERT_TRUE(read_calibration(out, &again, &err)) << err;
  EXPECT_TRUE(again.gyro.scale_valid);
  EXPECT_EQ(again.gyro.scale_error, c.gyro.scale_error);
  EXPECT_TRUE(again.mag.valid);
}

TEST(Commands, RefusalsExitOneWithAOneLineReason) {
  const simcal::Truth t;
  std::string err;
  EXPECT_EQ(run(cmd_calibrate_imu,
                {"calibrate-imu", test::simulate("six-position", t, bad("motion"), "m.csv")}, &err),
            1);
  EXPECT_NE(last_line(err).find("refused:"), std::string::npos) << err;
  EXPECT_NE(last_line(err).find("moving"), std::string::npos) << err;
  EXPECT_EQ(
      run(cmd_calibrate_mag,
          {"calibrate-mag", test::simulate("mag-rotation", t, bad("one-plane"), "p.csv")}, &err),
      1);
  EXPECT_NE(last_line(err).find("coverage too poor"), std::string::npos) << err;
  EXPECT_EQ(run(cmd_calibrate_gyro_scale,
                {"calibrate-gyro-scale", test::simulate("turntable", t, simcal::Options{}, "t.csv"),
                 "--rate", "60"},
                &err),
            1);
  EXPECT_NE(last_line(err).find("rate inconsistent"), std::string::npos) << err;
}

TEST(Commands, AMalformedOutputFileIsNotOverwritten) {
  const std::string out = test::tmp_path("bad.toml");
  {
    std::ofstream f(out);
    f << "[hips-calibration]\nversion = 1\n[walker]\nstep_k = \"tall\"\n";
  }
  std::string err;
  const std::string six =
      test::simulate("six-position", simcal::Truth{}, simcal::Options{}, "six.csv");
  EXPECT_EQ(run(cmd_calibrate_imu, {"calibrate-imu", six, "-o", out}, &err), 1);
  EXPECT_NE(last_line(err).find(out + ":4: [walker] step_k: expected a number"), std::string::npos)
      << err;
}

TEST(SimCalib, TruthFileIsValidToml) {
  const std::string s = simcal::format_truth(simcal::Truth{}, "six-position", simcal::Options{});
  EXPECT_NE(s.find("[hips-calibration-truth]"), std::string::npos);
  EXPECT_NE(s.find("nonorthogonality_deg = [0.4, -0.3, 0.25]"), std::string::npos) << s;
  std::string err;
  EXPECT_FALSE(simcal::write_recording("spin", simcal::Truth{}, simcal::Options{},
                                       test::tmp_path("x.csv"), &err));
  EXPECT_NE(err.find("unknown scenario"), std::string::npos);
  EXPECT_FALSE(simcal::write_recording("turntable", simcal::Truth{}, bad("one-plane"),
                                       test::tmp_path("x.csv"), &err));
}

}  // namespace
}  // namespace hips::calibration
