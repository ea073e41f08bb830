// `hips run` stamps the LIS3MDL's samples by its own DRDY line where [mag] drdy_chip/drdy_line
// wire one, else at read time, never with the IMU tick's time: end to end over the simulated
// chips fed from the bundled walk (the recording's mag rows against the walk's own mag times),
// the log still replaying to the unit's track byte for byte. And the build reaches the real
// libgpiod path for that line: a chip that does not exist is named in a warning.
#include <gtest/gtest.h>

#include <fstream>
#include <iterator>
#include <set>
#include <string>
#include <vector>

#include "firmware/device/sim/sim_board.hpp"
#include "hal/playback/recording_reader.hpp"
#include "tests/device/live_fixture.hpp"
#include "tests/support/scratch.hpp"

namespace hips::device {
namespace {

using namespace test_support;

/// The first `rows` data rows of the bundled walk (its header kept): a few seconds of walking.
std::string short_walk(const std::string& dir, int rows) {
  std::ifstream in(kRecording);
  const std::string out_path = dir + "/walk.csv";
  std::ofstream out(out_path);
  std::string line;
  int data = 0;
  bool in_data = false;
  while (data < rows && std::getline(in, line)) {
    out << line << '\n';
    if (in_data) ++data;
    if (line.rfind("t_us,", 0) == 0) in_data = true;
  }
  return out_path;
}

struct Times {
  std::set<int64_t> mag, imu;
  std::vector<int64_t> mag_in_order;
};

Times times_of(const std::string& recording) {
  hal::RecordingReader r(recording, nullptr);
  EXPECT_TRUE(r.ok()) << recording << ": " << r.error();
  Times t;
  hal::InputEvent e;
  while (r.next(e)) {
    if (e.kind == hal::EventKind::kMag) {
      t.mag.insert(e.t_us());
      t.mag_in_order.push_back(e.t_us());
    } else if (e.kind == hal::EventKind::kImu) {
      t.imu.insert(e.t_us());
    }
  }
  return t;
}

/// `hips <args>` in this process; its stderr in *err.
int run_hips(std::vector<std::string> args, std::string* err) {
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  testing::internal::CaptureStderr();
  const int rc = sim::cmd_run(static_cast<int>(args.size()), argv.data());
  *err = testing::internal::GetCapturedStderr();
  return rc;
}

struct SimRun {
  int exit_code = -1;
  std::string err, recording, track;
};

/// `hips run --simulate WALK --sim-speed 0` in this process, with `mag_keys` in its [mag].
SimRun run_simulated(const std::string& name, const std::string& walk,
                     const std::string& mag_keys) {
  const std::string d = hips::test::fresh_dir("mag_drdy_" + name);
  const std::string cfg = d + "/hips.toml";
  {
    std::ofstream f(cfg);
    f << "[device]\nunit_id = \"m1\"\nlog_dir = \"" << d
      << "/log\"\nrealtime = false\nresume = false\n\n"
      << "[mag]\n"
      << mag_keys << "\n";
  }
  SimRun r;
  r.exit_code = run_hips(
      {"run", "--config", cfg, "--simulate", walk, "--sim-speed", "0", "--no-realtime"}, &r.err);
  r.recording = d + "/log/m1-0001.csv";
  r.track = d + "/log/m1-0001.track.csv";
  return r;
}

struct MagDrdyRun : ::testing::Test {
  static void SetUpTestSuite() {
    walk_ = short_walk(hips::test::scratch_dir("mag_drdy_walk"), 4000);
    source_ = times_of(walk_);
  }
  static std::string walk_;
  static Times source_;
};
std::string MagDrdyRun::walk_;
Times MagDrdyRun::source_;

/// Rows of `got` in [lo, hi].
std::size_t rows_in(const std::set<int64_t>& got, int64_t lo, int64_t hi) {
  return static_cast<std::size_t>(std::distance(got.lower_bound(lo), got.upper_bound(hi)));
}

/// The first 100 ms of the walk lie before the simulated chips finish their start-up (the
/// clock has moved on): those mag samples come out older than an IMU sample already handed out
/// and are dropped for time order (mag_late). Checked from then on.
constexpr int64_t kStartUpUs = 100'000;

TEST_F(MagDrdyRun, WiredTheMagRowsCarryTheDrdyEdgesTimeNotTheImuTicks) {
  ASSERT_GT(source_.mag.size(), 1000u);
  const SimRun r = run_simulated("wired", walk_, "drdy_chip = \"gpiochip0\"\ndrdy_line = 27");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Times got = times_of(r.recording);
  const int64_t from_us = *source_.mag.begin() + kStartUpUs;
  std::size_t checked = 0, at_edge = 0, near_edge = 0;
  for (int64_t t : source_.mag) {
    if (t < from_us) continue;
    ++checked;
    at_edge += got.mag.count(t);  // the simulated chip's edge is the walk's sample time
    // ... or just after an IMU stamp of the same instant, moved there for time order
    near_edge += rows_in(got.mag, t, t + 40);
  }
  std::size_t at_imu_tick = 0;
  for (int64_t t : got.mag) at_imu_tick += got.imu.count(t);
  std::printf(
      "[figures] mag DRDY wired: %zu of %zu mag samples logged at their edge's time, %zu within "
      "40 us after it\n",
      at_edge, checked, near_edge);
  EXPECT_EQ(near_edge, checked);
  EXPECT_GE(at_edge, checked * 99 / 100);
  EXPECT_EQ(at_imu_tick, 0u);
  // The log replays to the unit's track byte for byte.
  EXPECT_TRUE(
      hips::test::slurp(r.track) ==
      replay_track(r.recording, "", hips::test::scratch_dir("mag_drdy_wired") + "/replay.csv"));
}

TEST_F(MagDrdyRun, NotWiredTheMagRowsCarryTheirReadTime) {
  const SimRun r = run_simulated("unwired", walk_, "enabled = true");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Times got = times_of(r.recording);
  ASSERT_GT(got.mag.size(), source_.mag.size() * 99 / 100);
  std::size_t at_sample_time = 0, at_imu_tick = 0, read_after_one = 0;
  for (int64_t t : got.mag) {
    at_sample_time += source_.mag.count(t);
    at_imu_tick += got.imu.count(t);
    // Read after its sample was made, within an IMU period and a bus read.
    if (rows_in(source_.mag, t - 9'615 - 2'000, t - 1) > 0) ++read_after_one;
  }
  std::printf(
      "[figures] mag DRDY not wired: %zu of %zu mag rows at a sample's time, %zu read within "
      "11.6 ms after one\n",
      at_sample_time, got.mag.size(), read_after_one);
  EXPECT_EQ(at_sample_time, 0u);
  EXPECT_EQ(at_imu_tick, 0u);
  EXPECT_EQ(read_after_one, got.mag.size());
}

TEST(DeviceBus, HipsRunReachesGpiodForTheMagDrdyLineAndNamesAMissingChip) {
  const std::string d = hips::test::fresh_dir("mag_drdy_bus");
  const std::string cfg = d + "/hips.toml";
  const std::string chip = "/dev/gpiochip-hips-test-absent";
  {
    std::ofstream f(cfg);
    f << "[device]\nunit_id = \"bus2\"\nlog_dir = \"" << d << "/log\"\nrealtime = false\n\n"
      << "[imu]\nbus = \"i2c\"\ndevice = \"/dev/i2c-hips-test-absent\"\ndrdy_line = -1\n\n"
      << "[mag]\ndrdy_chip = \"" << chip << "\"\ndrdy_line = 27\n";
  }
  std::string err;
  const int rc = run_hips({"run", "--config", cfg, "--no-realtime", "--no-resume"}, &err);
  EXPECT_EQ(rc, 1) << err;  // the IMU bus is absent too: that one is fatal
  EXPECT_NE(err.find("mag.drdy: " + chip + " line 27: cannot open (not-found"), std::string::npos)
      << err;
  EXPECT_NE(err.find("stamped at read time"), std::string::npos) << err;
  EXPECT_EQ(err.find("without libgpiod"), std::string::npos)
      << "built without the gpiod path: " << err;
  EXPECT_EQ(err.find("no Linux bus support"), std::string::npos) << err;
}

}  // namespace
}  // namespace hips::device
