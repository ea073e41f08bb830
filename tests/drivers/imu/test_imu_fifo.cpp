// The LSM6DSOX FIFO path of ImuUnit against a simulated chip that samples on its own at the ODR
// while the host waits or sleeps (sim::WaitHook): nothing lost across a stall, overruns counted,
// no timeouts at low rates, chip timestamps mapped to the host clock with drift and jumps, the
// reset sequence that keeps the chip out of I3C-only mode, an SPI unplug seen within 100 ms, and
// the chips' temperatures.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "drivers/imu/imu_unit.hpp"
#include "drivers/imu/sim/sim_imu_rig.hpp"
#include "tests/drivers/imu/autonomous_chips.hpp"

namespace hips::drivers::imu {
namespace {

using hal::Status;
using namespace lsm6dsox;
using namespace test_support;

class FifoStall : public ::testing::TestWithParam<int> {};

TEST_P(FifoStall, A100msStallOfTheProcessLosesNothing) {
  Lsm6dsoxConfig c;
  c.fifo_watermark_samples = static_cast<uint16_t>(GetParam());
  Rig r(c);
  ASSERT_EQ(r.unit.init(), Status::kOk);
  AutonomousChips chips(r.rig, 104.0);
  std::vector<Delivered> got;
  got.reserve(4000);
  const int64_t t0 = r.rig.clock.now_ns();
  r.run(t0 + 1'000'000'000, got);
  chips.stall(100'000'000);
  r.run(t0 + 2'000'000'000, got);
  // Every sample the chip produced up to the last delivered one arrived, once, in order.
  ASSERT_FALSE(got.empty());
  const long first = match(chips, got.front(), kTickUs);
  ASSERT_GE(first, 0);
  for (std::size_t i = 0; i < got.size(); ++i) {
    const long k = first + static_cast<long>(i);
    ASSERT_LT(static_cast<std::size_t>(k), chips.produced.size());
    const int64_t truth_ns = chips.produced[static_cast<std::size_t>(k)];
    ASSERT_NEAR(static_cast<double>(got[i].t_us), static_cast<double>(truth_ns / 1000), kTickUs)
        << i;
    EXPECT_LE((got[i].acc - acc_at(truth_ns)).cwiseAbs().maxCoeff(), kAccLsb) << i;
    EXPECT_LE((got[i].gyr - gyr_at(truth_ns)).cwiseAbs().maxCoeff(), kGyrLsb) << i;
  }
  const ImuUnitHealth& h = r.unit.health();
  EXPECT_EQ(h.gaps, 0u);
  EXPECT_EQ(h.fifo_overruns, 0u);
  EXPECT_GE(h.max_batch, 10u);  // the stall's samples came out of the chip in one batch
  EXPECT_GE(got.size(), 200u);
  std::printf("[figures] watermark %d: %zu samples, largest batch %u, FIFO reads %u\n", GetParam(),
              got.size(), h.max_batch, h.fifo_reads);
}

INSTANTIATE_TEST_SUITE_P(Watermarks, FifoStall, ::testing::Values(1, 4));

TEST(FifoOverrun, AStallLongerThanTheFifoIsCountedAndTheNewestSamplesKeepTheirTimes) {
  Rig r;
  ASSERT_EQ(r.unit.init(), Status::kOk);
  AutonomousChips chips(r.rig, 104.0);
  std::vector<Delivered> got;
  got.reserve(4000);
  const int64_t t0 = r.rig.clock.now_ns();
  r.run(t0 + 500'000'000, got);
  chips.stall(2'000'000'000);  // 208 sets x 3 words > 416 words
  const std::size_t before = got.size();
  r.run(t0 + 3'000'000'000, got);
  const ImuUnitHealth& h = r.unit.health();
  EXPECT_GE(h.fifo_overruns, 1u);
  EXPECT_EQ(h.gaps, 1u);
  EXPECT_GT(r.rig.lsm.fifo_words_lost(), 0u);
  // What did arrive after the stall is real: each sample matches the one produced at its stamp.
  for (std::size_t i = before; i < got.size(); ++i) {
    const long k = match(chips, got[i], kTickUs);
    ASSERT_GE(k, 0) << i;
    const int64_t truth_ns = chips.produced[static_cast<std::size_t>(k)];
    EXPECT_LE((got[i].acc - acc_at(truth_ns)).cwiseAbs().maxCoeff(), kAccLsb) << i;
  }
}

class LowRate : public ::testing::TestWithParam<Odr> {};

TEST_P(LowRate, RunsWithoutATimeout) {
  Lsm6dsoxConfig c;
  c.odr = GetParam();
  Rig r(c);
  ASSERT_EQ(r.unit.init(), Status::kOk);
  const double hz = odr_hz(c.odr);
  AutonomousChips chips(r.rig, hz);
  std::vector<Delivered> got;
  got.reserve(1000);
  const int64_t t0 = r.rig.clock.now_ns();
  r.run(t0 + 10'000'000'000, got);
  const ImuUnitHealth& h = r.unit.health();
  EXPECT_EQ(h.drdy_timeouts, 0u);
  EXPECT_EQ(h.no_data, 0u);
  EXPECT_FALSE(h.polling);
  EXPECT_NEAR(static_cast<double>(got.size()), 10.0 * hz, 1.0);
  EXPECT_EQ(h.edge_samples, got.size());
  std::printf("[figures] %.1f Hz: edge wait timeout %d ms, %zu samples in 10 s\n", hz,
              r.unit.wait_timeout_ms(), got.size());
}

INSTANTIATE_TEST_SUITE_P(Odrs, LowRate, ::testing::Values(Odr::k12_5Hz, Odr::k26Hz));

TEST(ChipTime, StampsAreTheChipCounterMappedWithItsDriftAndAJumpIsCaught) {
  Rig r;
  r.rig.lsm.set_oscillator_error_ppm(1500.0);  // the chip counts 0.15 % fast
  ASSERT_EQ(r.unit.init(), Status::kOk);
  AutonomousChips chips(r.rig, 104.0);
  std::vector<Delivered> got;
  got.reserve(4000);
  const int64_t t0 = r.rig.clock.now_ns();
  r.run(t0 + 20'000'000'000, got);
  // The counter is reset (0xAA to TIMESTAMP2), as a re-synchronising host would do.
  const uint8_t aa = 0xAA;
  ASSERT_EQ(r.rig.lsm_bus.write(reg::TIMESTAMP2, &aa, 1), Status::kOk);
  const std::size_t at_jump = got.size();
  r.run(t0 + 30'000'000'000, got);
  int64_t worst_us = 0, worst_after_jump_us = 0;
  for (std::size_t i = 0; i < got.size(); ++i) {
    const int64_t t_ns = got[i].t_us * 1000;
    if (t_ns - t0 < 3'000'000'000) continue;  // the drift is fitted over >= 2 s
    const long k = match(chips, got[i], 1000);
    ASSERT_GE(k, 0) << i;
    const int64_t err = std::abs(chips.produced[static_cast<std::size_t>(k)] / 1000 - got[i].t_us);
    int64_t& worst = i >= at_jump ? worst_after_jump_us : worst_us;
    worst = std::max(worst, err);
  }
  const ImuUnitHealth& h = r.unit.health();
  std::printf(
      "[figures] chip +1500 ppm: fitted %.1f ppm, worst stamp error %lld us, after the "
      "counter reset %lld us, jumps %u\n",
      h.clock_drift_ppm, static_cast<long long>(worst_us),
      static_cast<long long>(worst_after_jump_us), h.clock_jumps);
  EXPECT_NEAR(h.clock_drift_ppm, 1500.0, 20.0);
  EXPECT_LE(worst_us, kTickUs);  // nominal 25 us ticks would be 30 ms off after 20 s
  EXPECT_LE(worst_after_jump_us, kTickUs);
  EXPECT_EQ(h.clock_jumps, 1u);
  EXPECT_EQ(h.gaps, 0u);
}

TEST(ResetSequence, AResetWithInt1HighAndNoCleanUpLeavesTheChipDeaf) {
  Rig r;
  ASSERT_EQ(r.unit.init(), Status::kOk);
  // Samples nobody reads: the FIFO is over its watermark, INT1 is high.
  for (int i = 1; i <= 3; ++i)
    r.rig.lsm.push_sample(r.rig.clock.now_ns() + i * 9'615'000, acc_at(0), gyr_at(0));
  ASSERT_TRUE(r.rig.lsm.int1_level());
  // A bare SW_RESET, as the driver used to do it.
  const uint8_t reset = bits::CTRL3_C_BDU | bits::CTRL3_C_IF_INC | bits::CTRL3_C_SW_RESET;
  (void)r.rig.lsm_bus.write(reg::CTRL3_C, &reset, 1);
  EXPECT_TRUE(r.rig.lsm.i3c_only());
  uint8_t who = 0;
  EXPECT_EQ(r.rig.lsm_bus.read(reg::WHO_AM_I, &who, 1), Status::kIoError);  // no ACK on I2C
  Lsm6dsox fresh(r.rig.lsm_bus, r.rig.clock);
  EXPECT_NE(fresh.init(), Status::kOk);  // and nothing brings it back short of a power cycle
  r.rig.lsm.power_cycle();
  EXPECT_FALSE(r.rig.lsm.i3c_only());
  EXPECT_EQ(fresh.init(), Status::kOk);
}

TEST(ResetSequence, TheDriversSequenceKeepsTheChipOnTheBus) {
  for (const bool latched_drdy : {false, true}) {
    Rig r;
    ASSERT_EQ(r.unit.init(), Status::kOk);
    if (latched_drdy) {  // someone left a latched data-ready routed to INT1
      const uint8_t drdy = bits::INT1_DRDY_G;
      ASSERT_EQ(r.rig.lsm_bus.write(reg::INT1_CTRL, &drdy, 1), Status::kOk);
    }
    for (int i = 1; i <= 3; ++i)
      r.rig.lsm.push_sample(r.rig.clock.now_ns() + i * 9'615'000, acc_at(0), gyr_at(0));
    ASSERT_TRUE(r.rig.lsm.int1_level());
    r.lsm.request_reset();
    ASSERT_EQ(r.lsm.init(), Status::kOk) << latched_drdy;
    EXPECT_FALSE(r.rig.lsm.i3c_only());
    EXPECT_EQ(r.lsm.health().reinit_count, 1u);
    // And it delivers again.
    AutonomousChips chips(r.rig, 104.0);
    std::vector<Delivered> got;
    r.run(r.rig.clock.now_ns() + 100'000'000, got);
    EXPECT_GE(got.size(), 8u);
  }
}

class SpiUnplug : public ::testing::TestWithParam<uint8_t> {};

TEST_P(SpiUnplug, IsSeenWithin100msAndNoSampleOfTheDeadBusIsDelivered) {
  Rig r({}, hal::BusKind::kSpi);
  ASSERT_EQ(r.unit.init(), Status::kOk);
  AutonomousChips chips(r.rig, 104.0);
  std::vector<Delivered> got;
  got.reserve(2000);
  const int64_t t0 = r.rig.clock.now_ns();
  r.run(t0 + 1'000'000'000, got);
  const std::size_t before = got.size();
  const int64_t t_unplug = r.rig.clock.now_ns();
  r.rig.lsm.unplug(GetParam());
  ImuSample s;
  MagSample m;
  bool fresh = false;
  while (r.lsm.running() && r.rig.clock.now_ns() - t_unplug < 1'000'000'000)
    if (r.unit.next(s, m, fresh) == Status::kOk) got.push_back({s.t_us, s.acc, s.gyr});
  const int64_t seen_ms = (r.rig.clock.now_ns() - t_unplug) / 1'000'000;
  std::printf("[figures] SPI unplug (MISO 0x%02X) seen after %lld ms\n", GetParam(),
              static_cast<long long>(seen_ms));
  EXPECT_FALSE(r.lsm.running());
  EXPECT_LE(seen_ms, 100);
  // Whatever came after the unplug is what the chip had measured (never 0x00/0xFF words).
  for (std::size_t i = before; i < got.size(); ++i) {
    const long k = match(chips, got[i], kTickUs);
    ASSERT_GE(k, 0);
    EXPECT_LE(
        (got[i].acc - acc_at(chips.produced[static_cast<std::size_t>(k)])).cwiseAbs().maxCoeff(),
        kAccLsb);
  }
  // Plugged back in, the unit finds it again on its own (re-init with backoff).
  r.rig.lsm.replug();
  got.clear();
  r.run(r.rig.clock.now_ns() + 1'500'000'000, got);
  EXPECT_TRUE(r.lsm.running());
  EXPECT_GT(got.size(), 50u);
}

INSTANTIATE_TEST_SUITE_P(MisoLevels, SpiUnplug, ::testing::Values(uint8_t{0x00}, uint8_t{0xFF}));

TEST(Temperatures, BothChipsDieTemperaturesWithTheirStamps) {
  Rig r;
  ASSERT_EQ(r.unit.init(), Status::kOk);
  EXPECT_FALSE(r.unit.temperatures().imu_valid);
  EXPECT_FALSE(r.unit.temperatures().mag_valid);
  AutonomousChips chips(r.rig, 104.0);
  std::vector<Delivered> got;
  got.reserve(400);
  r.run(r.rig.clock.now_ns() + 2'000'000'000, got);
  const ChipTemperatures& t = r.unit.temperatures();
  ASSERT_TRUE(t.imu_valid);
  ASSERT_TRUE(t.mag_valid);
  EXPECT_DOUBLE_EQ(t.imu_c, 31.25);  // 256 LSB/°C: exact
  EXPECT_DOUBLE_EQ(t.mag_c, 28.5);   // 8 LSB/°C: exact
  const int64_t now_us = r.rig.clock.now_ns() / 1000;
  EXPECT_LE(now_us - t.imu_t_us, 700'000);  // batched at 1.6 Hz
  EXPECT_LE(now_us - t.mag_t_us, 20'000);
  // A reading no working part gives (the ADC at full scale) is refused, not passed on.
  chips.imu_temp_c = 400.0;
  r.run(r.rig.clock.now_ns() + 1'000'000'000, got);
  EXPECT_FALSE(r.unit.temperatures().imu_valid);
  EXPECT_TRUE(r.unit.temperatures().mag_valid);
}

TEST(Polling, WithoutALineTheStampsAreStillTheChips) {
  Rig r({}, hal::BusKind::kI2c, false);
  ASSERT_EQ(r.unit.init(), Status::kOk);
  AutonomousChips chips(r.rig, 104.0, 3'300'000);  // not in step with the host's sleeps
  std::vector<Delivered> got;
  got.reserve(400);
  ImuSample s;
  MagSample m;
  bool fresh = false;
  int64_t worst_us = 0, worst_read_lag_us = 0;
  while (got.size() < 300) {
    if (r.unit.next(s, m, fresh) != Status::kOk) continue;
    got.push_back({s.t_us, s.acc, s.gyr});
    const long k = match(chips, got.back(), 1000);
    ASSERT_GE(k, 0);
    const int64_t truth_us = chips.produced[static_cast<std::size_t>(k)] / 1000;
    worst_us = std::max(worst_us, std::abs(truth_us - s.t_us));
    worst_read_lag_us = std::max(worst_read_lag_us, r.rig.clock.now_ns() / 1000 - truth_us);
  }
  std::printf("[figures] polling: worst stamp error %lld us; the read came up to %lld us late\n",
              static_cast<long long>(worst_us), static_cast<long long>(worst_read_lag_us));
  EXPECT_LE(worst_us, kTickUs);
  EXPECT_GT(worst_read_lag_us, 1000);  // what read-time stamps would have been off by
  EXPECT_EQ(r.unit.health().polled_samples, 300u);
  EXPECT_EQ(r.unit.health().gaps, 0u);
}

}  // namespace
}  // namespace hips::drivers::imu
