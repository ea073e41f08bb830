// Label "data": real public walks (Oxford step-counter set, phone accelerometer, 100-400 Hz)
// replayed through the simulated LSM6DSOX and the real driver + ImuUnit: every sample must come
// back with its edge timestamp and within one LSB (or saturated at ±8 g where the phone saw more).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "drivers/imu/imu_unit.hpp"
#include "drivers/imu/sim/sim_imu_rig.hpp"

namespace hips::drivers::imu {
namespace {

using hal::Status;

struct ReplayFigures {
  long rows = 0, bad_rows = 0, delivered = 0, within_lsb = 0, saturated = 0, dropped = 0;
  double max_err = 0.0;
};

ReplayFigures replay_walk(const std::string& path) {
  ReplayFigures f;
  std::FILE* in = std::fopen(path.c_str(), "r");
  if (in == nullptr) return f;
  sim::SimImuRig rig;
  rig.lsm.set_logging(false);
  Lsm6dsox lsm(rig.lsm_bus, rig.clock);
  ImuUnitConfig cfg;
  cfg.check_every_n = 8;
  ImuUnit unit(lsm, nullptr, &rig.int1, rig.clock, cfg);
  const double lsb = 0.244e-3 * kGravity, full = 32767 * lsb;
  char line[256];
  long line_no = 0;
  bool started = false;
  while (std::fgets(line, sizeof line, in) != nullptr) {
    ++line_no;
    long long t_ns = 0;
    int accuracy = 0;
    double ax = 0, ay = 0, az = 0;
    if (std::sscanf(line, "%lld,%d,%lf,%lf,%lf", &t_ns, &accuracy, &ax, &ay, &az) != 5 ||
        !std::isfinite(ax) || !std::isfinite(ay) || !std::isfinite(az)) {
      ++f.bad_rows;
      std::fprintf(stderr, "%s:%ld: unparsable row skipped\n", path.c_str(), line_no);
      continue;
    }
    ++f.rows;
    ImuSample s;
    s.t_us = t_ns / 1000;
    s.acc = Vec3(ax, ay, az);
    s.has_acc = true;
    if (!started) {
      // Power up and configure the simulated unit just before the first sample.
      rig.clock.set_ns(t_ns - 200'000'000);
      if (unit.init() != Status::kOk) break;
      started = true;
    }
    rig.feed(s);
    ImuSample got;
    MagSample mag;
    bool fresh = false;
    if (unit.next(got, mag, fresh) != Status::kOk) {
      ++f.dropped;  // e.g. two phone samples in the same microsecond
      continue;
    }
    ++f.delivered;
    // Stamped from the chip's 25 us counter, read inside a ~0.16 ms bus transfer.
    bool ok = std::abs(got.t_us - s.t_us) <= 40;
    for (int i = 0; i < 3; ++i) {
      if (std::abs(s.acc[i]) >= full) {
        ++f.saturated;
        ok = ok && std::abs(got.acc[i]) >= full - lsb;
        continue;
      }
      const double e = std::abs(got.acc[i] - s.acc[i]);
      f.max_err = std::max(f.max_err, e);
      ok = ok && e <= lsb;
    }
    if (ok) ++f.within_lsb;
  }
  std::fclose(in);
  return f;
}

class OxfordWalk : public ::testing::TestWithParam<const char*> {};

TEST_P(OxfordWalk, ReplaysThroughTheSimulatedChipWithinOneLsb) {
  const std::string path = std::string(HIPS_SHARED_DIR) +
                           "/data/oxford-step-counter/optimisation/data/" + GetParam() +
                           "/accelerometer.csv";
  if (std::FILE* probe = std::fopen(path.c_str(), "r")) {
    std::fclose(probe);
  } else {
    GTEST_SKIP() << "data set not present: " << path;
  }
  const ReplayFigures f = replay_walk(path);
  std::printf(
      "[figures] %s: rows %ld, delivered %ld, dropped %ld, within 1 LSB %ld, "
      "saturated axes %ld, max error %.6f m/s^2\n",
      GetParam(), f.rows, f.delivered, f.dropped, f.within_lsb, f.saturated, f.max_err);
  ASSERT_GT(f.rows, 10000);
  EXPECT_EQ(f.bad_rows, 0);
  EXPECT_EQ(f.within_lsb, f.delivered);
  EXPECT_LE(f.dropped, f.rows / 1000);  // only same-microsecond duplicates may be dropped
  EXPECT_LE(f.max_err, 0.244e-3 * kGravity / 2 + 1e-9);  // round-to-nearest: half an LSB
}

INSTANTIATE_TEST_SUITE_P(Walks, OxfordWalk,
                         ::testing::Values("Pixel_Jamie_Hard_InHand_3",
                                           "Pixel_Jamie_Hard_SwingingArm_1",
                                           "Samsung_Dario_Hard_BackPocket_1"));

}  // namespace
}  // namespace hips::drivers::imu
