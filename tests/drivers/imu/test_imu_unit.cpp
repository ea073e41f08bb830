// ImuUnit over the simulated rig: a synthetic walk replayed through both chips within one LSB,
// the polling fallback when INT1 stays silent, recovery, and a chip reset mid-run.
#include <gtest/gtest.h>

#include "tests/support/alloc_counter.hpp"

#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <new>
#include <vector>

#include "drivers/imu/imu_unit.hpp"
#include "drivers/imu/sim/sim_imu_rig.hpp"

namespace hips::drivers::imu {
namespace {

using hal::Status;

constexpr double kAccLsb = 0.244e-3 * kGravity;  // ±8 g
constexpr double kGyrLsb = 35e-3 * kDegToRad;    // ±1000 dps
constexpr double kMagLsb = 100.0 / 6842.0;       // ±4 gauss
/// Chip timestamps: 25 us ticks, the counter read somewhere inside a ~0.16 ms transfer.
constexpr double kStampTolUs = 40.0;

/// A walk-like signal: 1.8 Hz steps (vertical and fore-aft bounce), a slow turn, the Earth's
/// field rotating with the heading. Not physics, just realistic ranges and rates.
struct Walk {
  static ImuSample imu(int64_t t_us) {
    const double t = static_cast<double>(t_us) * 1e-6, w = 2.0 * kPi * 1.8;
    ImuSample s;
    s.t_us = t_us;
    s.acc =
        Vec3(2.5 * std::sin(w * t), 0.8 * std::sin(0.5 * w * t), kGravity + 3.0 * std::cos(w * t));
    s.gyr = Vec3(0.4 * std::sin(w * t), 0.3 * std::cos(w * t), 0.35 + 0.2 * std::sin(0.5 * w * t));
    s.has_acc = s.has_gyr = true;
    return s;
  }
  static MagSample mag(int64_t t_us) {
    const double h = 0.35 * static_cast<double>(t_us) * 1e-6;
    MagSample m;
    m.t_us = t_us;
    m.mag = Vec3(20.0 * std::cos(h), -20.0 * std::sin(h), -43.0);
    return m;
  }
};

struct ImuUnitTest : ::testing::Test {
  sim::SimImuRig rig{hal::BusKind::kI2c, 1'000'000'000};
  Lsm6dsox lsm{rig.lsm_bus, rig.clock};
  Lis3mdl lis{rig.lis_bus, rig.clock};
  ImuUnit unit{lsm, &lis, &rig.int1, rig.clock};

  int64_t t0_us = 0;
  int64_t last_us = 0;
  int64_t next_mag_us = 0;
  int imu_k = 0;

  void SetUp() override {
    ASSERT_EQ(unit.init(), Status::kOk);
    t0_us = rig.clock.now_ns() / 1000 + 1000;
    next_mag_us = t0_us;
  }
  /// Feeds the next IMU tick (104 Hz) and every mag sample (80 Hz) due by then. Returns the tick.
  /// When a timed-out wait has moved the clock past the schedule, the tick happens "now": the
  /// simulated chip cannot sample in the past.
  ImuSample feed_tick(bool* mag_fed = nullptr) {
    int64_t t_us = imu_k++ == 0 ? t0_us : last_us + 9615;
    const int64_t now_us = rig.clock.now_ns() / 1000;
    if (t_us <= now_us) t_us = now_us + 1;
    last_us = t_us;
    bool fed = false;
    while (next_mag_us <= t_us) {
      rig.feed(Walk::mag(next_mag_us));
      next_mag_us += 12'500;
      fed = true;
    }
    const ImuSample s = Walk::imu(t_us);
    rig.feed(s);
    if (mag_fed != nullptr) *mag_fed = fed;
    return s;
  }
};

TEST_F(ImuUnitTest, ReplaysAWalkThroughBothChipsWithinOneLsb) {
  unit.set_mag_data_ready(&rig.mag_drdy);  // the board wires the LIS3MDL's DRDY
  int mags = 0;
  double max_acc_err = 0, max_gyr_err = 0, max_mag_err = 0;
  int64_t prev_imu_us = 0;
  for (int k = 0; k < 520; ++k) {  // 5 s
    const ImuSample truth = feed_tick();
    ImuSample got;
    MagSample mag;
    bool fresh = false;
    ASSERT_EQ(unit.next(got, mag, fresh), Status::kOk) << "tick " << k;
    EXPECT_NEAR(static_cast<double>(got.t_us), static_cast<double>(truth.t_us),
                kStampTolUs);  // chip time
    EXPECT_TRUE(got.has_acc && got.has_gyr);
    max_acc_err = std::max(max_acc_err, (got.acc - truth.acc).cwiseAbs().maxCoeff());
    max_gyr_err = std::max(max_gyr_err, (got.gyr - truth.gyr).cwiseAbs().maxCoeff());
    if (fresh) {
      ++mags;
      // Stamped by its own DRDY edge: the time it was sampled, not the IMU tick's.
      // On the 80 Hz grid (or moved just after an IMU stamp that came out a few us late).
      EXPECT_LE((mag.t_us - t0_us) % 12'500, 40) << "tick " << k;
      EXPECT_GT(mag.t_us, prev_imu_us);  // time order with the IMU samples around it
      EXPECT_LE(mag.t_us, got.t_us);
      const MagSample want = Walk::mag(mag.t_us - (mag.t_us - t0_us) % 12'500);
      max_mag_err = std::max(max_mag_err, (mag.mag - want.mag).cwiseAbs().maxCoeff());
    }
    prev_imu_us = got.t_us;
  }
  EXPECT_LE(max_acc_err, kAccLsb);
  EXPECT_LE(max_gyr_err, kGyrLsb);
  EXPECT_LE(max_mag_err, kMagLsb);
  EXPECT_NEAR(mags, 400, 2);  // 80 Hz over 5 s
  EXPECT_EQ(unit.health().samples, 520u);
  EXPECT_EQ(unit.health().edge_samples, 520u);
  EXPECT_EQ(unit.health().polled_samples, 0u);
  EXPECT_EQ(unit.health().mag_overruns, 0u);
  EXPECT_EQ(unit.health().mag_late, 0u);
  EXPECT_EQ(lsm.health().check_mismatches, 0u);
  EXPECT_GT(rig.int1.pulses(), 519u);
}

TEST_F(ImuUnitTest, WithoutAMagLineTheMagIsStampedAtReadTime) {
  int mags = 0;
  int64_t prev_imu_us = 0, fed_us = 0, prev_fed_us = 0;
  for (int k = 0; k < 104; ++k) {
    bool mag_fed = false;
    feed_tick(&mag_fed);
    ImuSample got;
    MagSample mag;
    bool fresh = false;
    if (mag_fed) {
      prev_fed_us = fed_us;
      fed_us = next_mag_us - 12'500;
    }
    ASSERT_EQ(unit.next(got, mag, fresh), Status::kOk);
    if (fresh) {
      ++mags;
      // Read during this next() or the previous one (it waits for an IMU sample not older),
      // after the chip made it: never the sample's own time, never the IMU tick's.
      EXPECT_GT(mag.t_us, prev_fed_us);
      EXPECT_LE(mag.t_us, rig.clock.now_ns() / 1000);
      EXPECT_NE(mag.t_us, got.t_us);
      EXPECT_GT(mag.t_us, prev_imu_us);
      EXPECT_LE(mag.t_us, got.t_us);
    }
    prev_imu_us = got.t_us;
  }
  EXPECT_NEAR(mags, 80, 2);
  EXPECT_EQ(unit.health().mag_overruns, 0u);
}

TEST_F(ImuUnitTest, FallsBackToStatusPollingWhenTheLineStaysSilent) {
  rig.int1.set_disconnected(true);
  int64_t last_t = 0;
  for (int k = 0; k < 100; ++k) {
    const ImuSample truth = feed_tick();
    ImuSample got;
    MagSample mag;
    bool fresh = false;
    ASSERT_EQ(unit.next(got, mag, fresh), Status::kOk) << "tick " << k;
    EXPECT_GT(got.t_us, last_t);
    last_t = got.t_us;
    EXPECT_LE((got.acc - truth.acc).cwiseAbs().maxCoeff(), kAccLsb);
  }
  EXPECT_TRUE(unit.health().polling);
  EXPECT_EQ(unit.health().poll_mode_entries, 1u);
  EXPECT_EQ(unit.health().drdy_timeouts, 3u);
  EXPECT_EQ(unit.health().polled_samples, 100u);
  EXPECT_EQ(unit.health().samples, 100u);
}

TEST_F(ImuUnitTest, LeavesPollingWhenEdgesComeBack) {
  rig.int1.set_disconnected(true);
  ImuSample got;
  MagSample mag;
  bool fresh = false;
  for (int k = 0; k < 10; ++k) {
    feed_tick();
    ASSERT_EQ(unit.next(got, mag, fresh), Status::kOk);
  }
  ASSERT_TRUE(unit.health().polling);
  rig.int1.set_disconnected(false);
  for (int k = 0; k < 10; ++k) {
    const ImuSample truth = feed_tick();
    ASSERT_EQ(unit.next(got, mag, fresh), Status::kOk);
    EXPECT_NEAR(static_cast<double>(got.t_us), static_cast<double>(truth.t_us), kStampTolUs);
  }
  EXPECT_FALSE(unit.health().polling);
  EXPECT_EQ(unit.health().edge_samples, 10u);
}

TEST_F(ImuUnitTest, ChipResetMidRunIsDetectedAndReinitialised) {
  ImuSample got;
  MagSample mag;
  bool fresh = false;
  int ok = 0, missed = 0;
  for (int k = 0; k < 300; ++k) {
    if (k == 100) rig.lsm.reset_to_defaults();  // brown-out: power-down, default config
    if (k == 150) rig.lis.reset_to_defaults();
    feed_tick();
    const Status s = unit.next(got, mag, fresh);
    if (s == Status::kOk) {
      ++ok;
    } else {
      ++missed;
    }
  }
  EXPECT_EQ(lsm.health().check_mismatches, 1u);
  EXPECT_EQ(lsm.health().reinit_count, 1u);
  EXPECT_EQ(lis.health().check_mismatches, 1u);
  EXPECT_EQ(lis.health().reinit_count, 1u);
  EXPECT_TRUE(lsm.running());
  EXPECT_TRUE(lis.running());
  EXPECT_EQ(rig.lsm.peek(lsm6dsox::reg::CTRL1_XL), 0x4C);
  EXPECT_EQ(rig.lis.peek(lis3mdl::reg::CTRL_REG1), 0xFC);
  EXPECT_LE(missed, 5) << "the silent chip must be found within a few ticks";
  EXPECT_GE(ok, 295);
  // And data flows normally afterwards.
  const ImuSample truth = feed_tick();
  ASSERT_EQ(unit.next(got, mag, fresh), Status::kOk);
  EXPECT_LE((got.gyr - truth.gyr).cwiseAbs().maxCoeff(), kGyrLsb);
}

TEST_F(ImuUnitTest, BusFailuresAreCountedAndTheChipComesBack) {
  ImuSample got;
  MagSample mag;
  bool fresh = false;
  for (int k = 0; k < 5; ++k) {
    feed_tick();
    ASSERT_EQ(unit.next(got, mag, fresh), Status::kOk);
  }
  rig.lsm.fail_reads_of(lsm6dsox::reg::FIFO_DATA_OUT_TAG);
  for (uint32_t k = 0; k < ChipDriver::kMaxConsecutiveErrors; ++k) {
    feed_tick();
    EXPECT_EQ(unit.next(got, mag, fresh), Status::kIoError);
  }
  EXPECT_EQ(unit.health().imu_errors, ChipDriver::kMaxConsecutiveErrors);
  EXPECT_FALSE(lsm.running());
  rig.lsm.clear_faults();
  int ok = 0;
  for (int k = 0; k < 40; ++k) {
    feed_tick();
    if (unit.next(got, mag, fresh) == Status::kOk) ++ok;
  }
  EXPECT_TRUE(lsm.running());
  EXPECT_EQ(lsm.health().reinit_count, 1u);
  EXPECT_GE(ok, 35);
}

TEST_F(ImuUnitTest, NextDoesNotAllocate) {
  rig.lsm.set_logging(false);
  rig.lis.set_logging(false);
  ImuSample got;
  MagSample mag;
  bool fresh = false;
  feed_tick();  // warm-up
  ASSERT_EQ(unit.next(got, mag, fresh), Status::kOk);
  int ok = 0;
  const long before = hips::test::heap_allocations();
  for (int k = 0; k < 300; ++k) {
    feed_tick();
    if (unit.next(got, mag, fresh) == Status::kOk) ++ok;
  }
  const long allocs = hips::test::heap_allocations() - before;
  EXPECT_EQ(allocs, 0);
  EXPECT_EQ(ok, 300);
}

TEST_F(ImuUnitTest, AxisMapsPutBothChipsInTheSensorFrame) {
  ImuUnitConfig cfg;
  cfg.mag_axes.index = {1, 0, 2};  // chip y -> x, chip x -> y, z flipped
  cfg.mag_axes.sign = {1, 1, -1};
  ImuUnit mapped(lsm, &lis, &rig.int1, rig.clock, cfg);
  rig.lis.push_sample(Vec3(10.0, 20.0, 30.0));
  rig.lsm.push_sample(rig.clock.now_ns() + 1000, Vec3(1.0, 2.0, 3.0), Vec3::Zero());
  ImuSample got;
  MagSample mag;
  bool fresh = false;
  ASSERT_EQ(mapped.next(got, mag, fresh), Status::kOk);
  // Stamped at read time, after that IMU sample: it goes out with the next one.
  EXPECT_FALSE(fresh);
  rig.lsm.push_sample(rig.clock.now_ns() + 1000, Vec3(1.0, 2.0, 3.0), Vec3::Zero());
  ASSERT_EQ(mapped.next(got, mag, fresh), Status::kOk);
  ASSERT_TRUE(fresh);
  EXPECT_NEAR(mag.mag.x(), 20.0, kMagLsb);
  EXPECT_NEAR(mag.mag.y(), 10.0, kMagLsb);
  EXPECT_NEAR(mag.mag.z(), -30.0, kMagLsb);
  EXPECT_NEAR(got.acc.x(), 1.0, kAccLsb);  // identity for the IMU
}

// Figures for the report; bounds asserted, values printed.
TEST_F(ImuUnitTest, FiguresBusTrafficResetLatencyPolledStampError) {
  ImuSample got;
  MagSample mag;
  bool fresh = false;
  rig.lsm.clear_log();
  rig.lis.clear_log();
  const uint32_t lsm_x0 = rig.lsm_bus.transfers(), lis_x0 = rig.lis_bus.transfers();
  const int n = 1040;  // 10 s
  for (int k = 0; k < n; ++k) {
    feed_tick();
    ASSERT_EQ(unit.next(got, mag, fresh), Status::kOk);
  }
  const double bytes = static_cast<double>(rig.lsm.log().size() + rig.lis.log().size()) / n;
  const double xfers =
      static_cast<double>(rig.lsm_bus.transfers() - lsm_x0 + rig.lis_bus.transfers() - lis_x0) / n;
  std::printf("[figures] register bytes per IMU tick: %.2f, transactions per tick: %.3f\n", bytes,
              xfers);
  // FIFO_STATUS (2) + TIMESTAMP (4) + one set (3 words x 7) + the LIS burst (9), the 1.6 Hz
  // temperature word, WHO_AM_I every 50 ms, one check every 8th tick.
  EXPECT_LT(bytes, 38.0);
  EXPECT_LE(xfers, 4.0 + 1.0 / 5.0 + 1.0 / 8.0 + 1e-9);

  // Reset latency: ticks lost after each chip resets itself.
  rig.lsm.reset_to_defaults();
  int lost = 0;
  while (lsm.health().reinit_count == 0 && lost < 100) {
    feed_tick();
    if (unit.next(got, mag, fresh) != Status::kOk) ++lost;
  }
  rig.lis.reset_to_defaults();
  int mag_ticks = 0;
  while (lis.health().reinit_count == 0 && mag_ticks < 1000) {
    feed_tick();
    (void)unit.next(got, mag, fresh);
    ++mag_ticks;
  }
  std::printf("[figures] LSM6DSOX reset: %d IMU ticks lost; LIS3MDL reset found after %d ticks\n",
              lost, mag_ticks);
  EXPECT_LE(lost, 2);
  EXPECT_LE(mag_ticks, 5 * 2 * 8 + 2);  // 5 registers, every 16th tick

  // Polled stamps: error against the true sample time once in polling mode.
  rig.int1.set_disconnected(true);
  int64_t worst_us = 0;
  for (int k = 0; k < 200; ++k) {
    const ImuSample truth = feed_tick();
    ASSERT_EQ(unit.next(got, mag, fresh), Status::kOk);
    if (k >= 3) worst_us = std::max(worst_us, got.t_us - truth.t_us);
  }
  std::printf("[figures] polling mode: worst stamp lateness %lld us (chip timestamps)\n",
              static_cast<long long>(worst_us));
  EXPECT_LE(worst_us, 40);
  EXPECT_GE(unit.health().gaps, 1u);  // the three timeouts before polling started
}

TEST(ImuUnitNoLine, PollsWhenNoDataReadyLineIsWired) {
  sim::SimImuRig rig;
  Lsm6dsox lsm(rig.lsm_bus, rig.clock);
  ImuUnit unit(lsm, nullptr, nullptr, rig.clock);
  ASSERT_EQ(unit.init(), Status::kOk);
  ImuSample got;
  MagSample mag;
  bool fresh = true;
  // No data at all: a bounded wait, then kTimeout.
  const int64_t t0 = rig.clock.now_ns();
  EXPECT_EQ(unit.next(got, mag, fresh), Status::kTimeout);
  EXPECT_LE(rig.clock.now_ns() - t0, 60'000'000);
  rig.lsm.push_sample(rig.clock.now_ns(), Vec3(0, 0, kGravity), Vec3::Zero());
  ASSERT_EQ(unit.next(got, mag, fresh), Status::kOk);
  EXPECT_FALSE(fresh);
  EXPECT_NEAR(got.acc.z(), kGravity, kAccLsb);
  EXPECT_EQ(unit.health().polled_samples, 1u);
}

}  // namespace
}  // namespace hips::drivers::imu
