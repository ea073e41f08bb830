// The LIS3MDL's samples stamped by its own DRDY line where wired, else at read time, never with
// the IMU tick's time: against the simulated chips sampling on their own (80 Hz mag, 104 Hz IMU),
// through a process stall (the line stays high, the chip overwrites) and an edge that rises while
// the outputs are being read.
#include <gtest/gtest.h>

#include <cstdio>
#include <vector>

#include "tests/drivers/imu/autonomous_chips.hpp"

namespace hips::drivers::imu {
namespace {

using namespace test_support;

constexpr int64_t kMagPeriodNs = 12'500'000;

struct MagGot {
  MagSample m;
  int64_t imu_t_us;  ///< the IMU sample it went out with
  int64_t at_us;     ///< the host clock then
};

/// Runs the unit until the clock passes until_ns, keeping every magnetometer sample.
void run_mags(Rig& r, int64_t until_ns, std::vector<MagGot>& out) {
  ImuSample s;
  MagSample m;
  bool fresh = false;
  while (r.rig.clock.now_ns() < until_ns)
    if (r.unit.next(s, m, fresh) == Status::kOk && fresh)
      out.push_back({m, s.t_us, r.rig.clock.now_ns() / 1000});
}

/// The mag sample times the chips produced (their first at `first_ns`, every 12.5 ms), or just
/// after an IMU stamp of the same instant (moved there for time order; the IMU stamps are
/// within a timestamp tick).
bool on_mag_grid(int64_t t_us, int64_t first_ns) {
  return (t_us * 1000 - first_ns) % kMagPeriodNs <= kTickUs * 1000;
}

TEST(MagStamps, WiredTheyAreTheDrdyEdgesTimeAndNotTheImuTicks) {
  Rig r;
  r.unit.set_mag_data_ready(&r.rig.mag_drdy);
  ASSERT_EQ(r.unit.init(), Status::kOk);
  AutonomousChips chips(r.rig, 104.0, 3'000'000);  // mag and IMU not in step
  const int64_t first_ns = chips.next_mag_ns;
  std::vector<MagGot> got;
  got.reserve(200);
  run_mags(r, r.rig.clock.now_ns() + 1'000'000'000, got);
  ASSERT_GE(got.size(), 75u);
  for (const MagGot& g : got) {
    EXPECT_TRUE(on_mag_grid(g.m.t_us, first_ns)) << g.m.t_us;  // the edge: its own time
    EXPECT_NE(g.m.t_us, g.imu_t_us);
    EXPECT_LE((g.m.mag - mag_at(g.m.t_us * 1000)).cwiseAbs().maxCoeff(), 2 * 100.0 / 6842.0);
  }
  EXPECT_EQ(r.unit.health().mag_edge_stamps, got.size());
  EXPECT_EQ(r.unit.health().mag_read_stamps, 0u);
}

TEST(MagStamps, NotWiredTheyAreTheReadTime) {
  Rig r;
  ASSERT_EQ(r.unit.init(), Status::kOk);
  AutonomousChips chips(r.rig, 104.0, 3'000'000);
  const int64_t first_ns = chips.next_mag_ns;
  std::vector<MagGot> got;
  got.reserve(200);
  run_mags(r, r.rig.clock.now_ns() + 1'000'000'000, got);
  ASSERT_GE(got.size(), 75u);
  int64_t worst_lag_us = 0;
  for (const MagGot& g : got) {
    // Read after the chip made it, within an IMU period and a bus read; not the IMU tick's time.
    const int64_t made_ns = first_ns + (g.m.t_us * 1000 - first_ns) / kMagPeriodNs * kMagPeriodNs;
    const int64_t lag_us = g.m.t_us - made_ns / 1000;
    worst_lag_us = std::max(worst_lag_us, lag_us);
    EXPECT_GT(lag_us, 0);
    EXPECT_LE(lag_us, 9'615 + 2'000);
    EXPECT_NE(g.m.t_us, g.imu_t_us);
  }
  std::printf("[figures] mag stamped at read time: up to %.2f ms after the sample\n",
              static_cast<double>(worst_lag_us) / 1e3);
  EXPECT_EQ(r.unit.health().mag_edge_stamps, 0u);
}

TEST(MagStamps, AfterAStallTheOverwrittenSampleGetsItsOwnTimeNotTheFirstEdges) {
  Rig r;
  r.unit.set_mag_data_ready(&r.rig.mag_drdy);
  ASSERT_EQ(r.unit.init(), Status::kOk);
  AutonomousChips chips(r.rig, 104.0, 3'000'000);
  const int64_t first_ns = chips.next_mag_ns;
  std::vector<MagGot> got;
  got.reserve(300);
  run_mags(r, r.rig.clock.now_ns() + 500'000'000, got);
  const std::size_t before = got.size();
  chips.stall(100'000'000);  // 8 mag samples made; DRDY rose at the first and stayed high
  run_mags(r, r.rig.clock.now_ns() + 500'000'000, got);
  ASSERT_GT(got.size(), before);
  const MagGot& after = got[before];
  EXPECT_GE(r.unit.health().mag_overruns, 1u);
  EXPECT_TRUE(on_mag_grid(after.m.t_us, first_ns)) << after.m.t_us;
  EXPECT_GT(after.m.t_us, got[before - 1].m.t_us + 90'000);  // not the stall's first edge
  // The value is the one measured at that stamp.
  EXPECT_LE((after.m.mag - mag_at(after.m.t_us * 1000)).cwiseAbs().maxCoeff(), 2 * 100.0 / 6842.0);
  for (std::size_t i = before + 1; i < got.size(); ++i)
    EXPECT_TRUE(on_mag_grid(got[i].m.t_us, first_ns));
}

TEST(MagStamps, AnEdgeThatRoseDuringTheReadIsTheNextSamples) {
  Rig r;
  ASSERT_EQ(r.unit.init(), Status::kOk);
  sim::SimDataReadyLine line(&r.rig.clock);
  r.unit.set_mag_data_ready(&line);
  r.rig.lis.attach_drdy(nullptr);  // the test raises the line itself
  ImuSample s;
  MagSample m;
  bool fresh = false;
  auto tick = [&](int64_t dt_ns) {
    const int64_t t = r.rig.clock.now_ns() + dt_ns;
    r.rig.clock.set_ns(t);
    r.rig.lsm.push_sample(t, acc_at(t), gyr_at(t));
    fresh = false;
    return r.unit.next(s, m, fresh);
  };
  ASSERT_EQ(tick(9'615'000), Status::kOk);  // the first IMU sample, no mag yet
  const Vec3 a(10.0, 0.0, -40.0), b(-10.0, 5.0, -40.0);
  r.rig.lis.push_sample(a);
  // An edge that rises while the next read is under way (its burst starts ~1 ms after the IMU
  // sample on the 400 kHz bus): it announces the sample after the one being read.
  const int64_t edge_ns = r.rig.clock.now_ns() + 9'615'000 + 5'000'000;
  line.pulse(edge_ns);
  ASSERT_EQ(tick(9'615'000), Status::kOk);
  EXPECT_FALSE(fresh);  // `a`, read after the IMU sample: it goes with the next one
  EXPECT_EQ(r.unit.health().mag_read_stamps, 1u);  // it had no edge of its own: read time
  if (r.rig.clock.now_ns() < edge_ns) r.rig.clock.set_ns(edge_ns);
  r.rig.lis.push_sample(b);  // the sample that edge announced
  ASSERT_EQ(tick(9'615'000), Status::kOk);
  ASSERT_TRUE(fresh);
  EXPECT_EQ(m.t_us, edge_ns / 1000);  // the held edge stamps the sample it announced
  EXPECT_LE((m.mag - b).cwiseAbs().maxCoeff(), 100.0 / 6842.0);
  EXPECT_EQ(r.unit.health().mag_edge_stamps, 1u);
}

}  // namespace
}  // namespace hips::drivers::imu
