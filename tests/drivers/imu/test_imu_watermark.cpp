// The FIFO watermark's depth as derived from the physics (fifo_watermark_for): at each ODR and
// bus the derived depth keeps every sample within 2 ms of its time on the way to the loop and
// loses nothing across a 100 ms stall, and one set deeper breaks the bound. The shipped default
// is the derived depth at the shipped ODR.
#include <gtest/gtest.h>

#include <cstdio>
#include <vector>

#include "tests/drivers/imu/autonomous_chips.hpp"

namespace hips::drivers::imu {
namespace {

using namespace lsm6dsox;
using namespace test_support;

/// Wire time per byte of the simulated buses (SimImuRig: I2C 400 kHz, SPI 10 MHz).
int64_t rig_byte_ns(hal::BusKind k) { return k == hal::BusKind::kSpi ? 800 : 22'500; }

struct StallRun {
  int64_t worst_latency_us = 0;  ///< sample time -> handed out, outside the stall's recovery
  std::size_t delivered = 0;
  bool lost_none = true;
  uint32_t gaps = 0, overruns = 0, timeouts = 0;
};

/// 1 s running, a 100 ms stall of the process, 1.4 s running, at `odr` with watermark `sets`.
StallRun run_with_stall(Odr odr, hal::BusKind bus, uint16_t sets) {
  Lsm6dsoxConfig c;
  c.odr = odr;
  c.fifo_watermark_samples = sets;
  Rig r(c, bus);
  StallRun out;
  if (r.unit.init() != Status::kOk) return out;
  AutonomousChips chips(r.rig, odr_hz(odr));
  std::vector<Delivered> got;
  got.reserve(4000);
  const int64_t t0 = r.rig.clock.now_ns();
  r.run(t0 + 1'000'000'000, got);
  const int64_t stall_from_us = r.rig.clock.now_ns() / 1000;
  chips.stall(100'000'000);
  // Catching up takes a while where reading a sample costs most of its period (833 Hz on I2C).
  const int64_t recovered_us = r.rig.clock.now_ns() / 1000 + 400'000;
  r.run(t0 + 2'500'000'000, got);
  const long first = got.empty() ? -1 : match(chips, got.front(), kTickUs);
  out.lost_none = first >= 0;
  for (std::size_t i = 0; out.lost_none && i < got.size(); ++i) {
    const std::size_t k = static_cast<std::size_t>(first) + i;
    out.lost_none = k < chips.produced.size() &&
                    std::abs(chips.produced[k] / 1000 - got[i].t_us) <= kTickUs &&
                    (got[i].acc - acc_at(chips.produced[k])).cwiseAbs().maxCoeff() <= kAccLsb;
    const int64_t truth_us = out.lost_none ? chips.produced[k] / 1000 : 0;
    if (truth_us < stall_from_us - 20'000 || truth_us > recovered_us)
      out.worst_latency_us = std::max(out.worst_latency_us, got[i].at_us - truth_us);
  }
  out.delivered = got.size();
  out.gaps = r.unit.health().gaps;
  out.overruns = r.unit.health().fifo_overruns;
  out.timeouts = r.unit.health().drdy_timeouts;
  return out;
}

struct Case {
  Odr odr;
  hal::BusKind bus;
};

class WatermarkDepth : public ::testing::TestWithParam<Case> {};

TEST_P(WatermarkDepth, TheDerivedDepthKeepsTheLatencyBoundAndOneDeeperBreaksIt) {
  const Case k = GetParam();
  WatermarkBudget b;
  b.odr_hz = odr_hz(k.odr);
  b.byte_ns = rig_byte_ns(k.bus);
  const uint16_t n = fifo_watermark_for(b);
  const StallRun at = run_with_stall(k.odr, k.bus, n);
  const StallRun deeper = run_with_stall(k.odr, k.bus, static_cast<uint16_t>(n + 1));
  std::printf(
      "[figures] %g Hz %s: derived watermark %u sets: worst latency %.2f ms, %zu samples "
      "across a 100 ms stall; %u sets: %.2f ms\n",
      b.odr_hz, k.bus == hal::BusKind::kSpi ? "SPI" : "I2C", n,
      static_cast<double>(at.worst_latency_us) / 1e3, at.delivered, n + 1,
      static_cast<double>(deeper.worst_latency_us) / 1e3);
  EXPECT_TRUE(at.lost_none);
  EXPECT_EQ(at.gaps, 0u);
  EXPECT_EQ(at.overruns, 0u);
  EXPECT_EQ(at.timeouts, 0u);
  EXPECT_GE(at.delivered, static_cast<std::size_t>(2.4 * b.odr_hz) - 2);
  EXPECT_LE(at.worst_latency_us, b.latency_ns / 1000);
  EXPECT_GT(deeper.worst_latency_us, b.latency_ns / 1000) << "the derivation is not the deepest";
  EXPECT_TRUE(deeper.lost_none);  // deeper only costs latency: the FIFO still holds the stall
}

INSTANTIATE_TEST_SUITE_P(OdrsAndBuses, WatermarkDepth,
                         ::testing::Values(Case{Odr::k104Hz, hal::BusKind::kI2c},
                                           Case{Odr::k208Hz, hal::BusKind::kI2c},
                                           Case{Odr::k417Hz, hal::BusKind::kSpi},
                                           Case{Odr::k833Hz, hal::BusKind::kSpi}));

TEST(WatermarkDepth, TheShippedDefaultIsTheDerivedDepthAtTheShippedOdr) {
  const Lsm6dsoxConfig shipped;
  WatermarkBudget b;
  b.odr_hz = odr_hz(shipped.odr);
  EXPECT_EQ(b.odr_hz, 104.0);
  EXPECT_EQ(shipped.fifo_watermark_samples, fifo_watermark_for(b));
}

TEST(WatermarkDepth, AFastOdrOnSpiBatchesAFewSets) {
  // 833 Hz on an 8 MHz SPI bus: two periods of 1.2 ms fit the bound with the read.
  WatermarkBudget b;
  b.odr_hz = 833.0;
  b.byte_ns = 1000;
  EXPECT_EQ(fifo_watermark_for(b), 2);
  b.latency_ns = 5'000'000;  // a looser bound: deeper
  EXPECT_EQ(fifo_watermark_for(b), 4);
}

TEST(WatermarkDepth, TheFifoMustStillHoldAStall) {
  // 416 words = 138 sets; at 833 Hz a 100 ms stall needs 84 of them.
  EXPECT_EQ(max_fifo_watermark(833.0), 54);
  EXPECT_EQ(max_fifo_watermark(104.0), 69);  // half the FIFO, the driver's cap
  EXPECT_EQ(Lsm6dsox::fifo_watermark_words([] {
              Lsm6dsoxConfig c;
              c.fifo_watermark_samples = 54;
              return c;
            }()),
            162);
}

}  // namespace
}  // namespace hips::drivers::imu
