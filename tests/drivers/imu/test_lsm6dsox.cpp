// LSM6DSOX driver against the register-level simulated chip: configuration bytes, decoding of
// hand-made bytes, fault injection on every configured register, reset detection, round trip.
#include <gtest/gtest.h>

#include <vector>

#include "drivers/imu/lsm6dsox.hpp"
#include "drivers/imu/sim/sim_imu_rig.hpp"

namespace hips::drivers::imu {
namespace {

using hal::Status;
using namespace lsm6dsox;

struct Lsm6dsoxTest : ::testing::Test {
  explicit Lsm6dsoxTest(hal::BusKind kind = hal::BusKind::kI2c) : rig(kind) {}
  sim::SimImuRig rig;
  Lsm6dsox drv{rig.lsm_bus, rig.clock};
};

std::vector<uint8_t> written_regs(const sim::SimRegisterChip& chip) {
  std::vector<uint8_t> v;
  for (const auto& a : chip.log())
    if (a.write) v.push_back(a.reg);
  return v;
}

TEST_F(Lsm6dsoxTest, InitWritesTheConfigurationBytesAndReadsThemBack) {
  ASSERT_EQ(drv.init(), Status::kOk);
  EXPECT_EQ(drv.state(), DriverState::kRunning);
  // Final register bytes (imu_registers.md §2, at 104 Hz / ±8 g / ±1000 dps).
  EXPECT_EQ(rig.lsm.peek(reg::CTRL3_C), 0x44);    // BDU | IF_INC
  EXPECT_EQ(rig.lsm.peek(reg::CTRL9_XL), 0xE2);   // DEN reset bits kept, I3C off
  EXPECT_EQ(rig.lsm.peek(reg::INT1_CTRL), 0x08);  // FIFO watermark on INT1
  EXPECT_EQ(rig.lsm.peek(reg::INT2_CTRL), 0x00);
  EXPECT_EQ(rig.lsm.peek(reg::CTRL4_C), 0x08);     // DRDY_MASK
  EXPECT_EQ(rig.lsm.peek(reg::CTRL10_C), 0x20);    // TIMESTAMP_EN
  EXPECT_EQ(rig.lsm.peek(reg::FIFO_CTRL1), 0x03);  // watermark: one set = 3 words
  EXPECT_EQ(rig.lsm.peek(reg::FIFO_CTRL2), 0x00);
  EXPECT_EQ(rig.lsm.peek(reg::FIFO_CTRL3), 0x44);  // BDR_GY = BDR_XL = 104 Hz
  EXPECT_EQ(rig.lsm.peek(reg::FIFO_CTRL4), 0x56);  // continuous, T at 1.6 Hz, TS every set
  EXPECT_EQ(rig.lsm.peek(reg::CTRL1_XL), 0x4C);    // 104 Hz, ±8 g
  EXPECT_EQ(rig.lsm.peek(reg::CTRL2_G), 0x48);     // 104 Hz, ±1000 dps
  // Exact write sequence: the quiet-down before the reset (CTRL3_C, INT1/INT2 routing off, ODRs
  // off, FIFO bypass), SW_RESET and BOOT (read-modify-write of CTRL3_C), then the table in order.
  const std::vector<uint8_t> expect_regs{0x12, 0x0D, 0x0E, 0x10, 0x11, 0x0A, 0x12, 0x12,
                                         0x12, 0x18, 0x0D, 0x0E, 0x13, 0x15, 0x16, 0x19,
                                         0x07, 0x08, 0x09, 0x0A, 0x10, 0x11};
  EXPECT_EQ(written_regs(rig.lsm), expect_regs);
  EXPECT_EQ(rig.lsm.writes_to(reg::CTRL3_C), (std::vector<uint8_t>{0x44, 0x45, 0x84, 0x44}));
  EXPECT_EQ(rig.lsm.writes_to(reg::CTRL9_XL), (std::vector<uint8_t>{0xE2}));
  EXPECT_EQ(rig.lsm.protocol_errors(), 0u);
  EXPECT_EQ(drv.health().init_attempts, 1u);
  EXPECT_EQ(drv.health().reinit_count, 0u);
}

TEST_F(Lsm6dsoxTest, ConfigTableFollowsTheRequestedRates) {
  Lsm6dsoxConfig c;
  c.odr = Odr::k208Hz;
  c.accel_fs = AccelFs::k16g;
  c.gyro_fs = GyroFs::k2000dps;
  c.spi_only = true;
  const ConfigTable t = Lsm6dsox::make_config(c);
  EXPECT_EQ(t.value_of(reg::CTRL1_XL), 0x54);  // 208 Hz | FS_XL=01 (±16 g)
  EXPECT_EQ(t.value_of(reg::CTRL2_G), 0x5C);   // 208 Hz | FS_G=11 (±2000 dps)
  EXPECT_EQ(t.value_of(reg::CTRL4_C), 0x0C);   // DRDY_MASK | I2C_disable
  c.gyro_fs = GyroFs::k125dps;
  EXPECT_EQ(Lsm6dsox::make_config(c).value_of(reg::CTRL2_G), 0x52);  // FS_125
}

struct Lsm6dsoxSpiTest : Lsm6dsoxTest {
  Lsm6dsoxSpiTest() : Lsm6dsoxTest(hal::BusKind::kSpi) {}
};

TEST_F(Lsm6dsoxSpiTest, InitOverSpiProducesTheSameBytes) {
  ASSERT_EQ(drv.init(), Status::kOk);
  EXPECT_EQ(rig.lsm.peek(reg::CTRL3_C), 0x44);
  EXPECT_EQ(rig.lsm.peek(reg::CTRL1_XL), 0x4C);
  EXPECT_EQ(rig.lsm.peek(reg::CTRL2_G), 0x48);
  EXPECT_EQ(rig.lsm.protocol_errors(), 0u);
}

TEST_F(Lsm6dsoxTest, ForeignWhoAmIIsNotFound) {
  rig.lsm.stick(reg::WHO_AM_I, 0x6B);  // an ISM330DHCX / LSM6DSR answers 0x6B
  EXPECT_EQ(drv.init(), Status::kNotFound);
  EXPECT_EQ(drv.state(), DriverState::kFailed);
  EXPECT_EQ(drv.health().whoami_mismatches, 1u);
  EXPECT_EQ(drv.health().last_bad_value, 0x6B);
  EXPECT_TRUE(written_regs(rig.lsm).empty()) << "nothing may be written to a foreign chip";
}

TEST_F(Lsm6dsoxTest, StuckResetBitTimesOut) {
  rig.lsm.set_reset_busy_reads(-1);
  const int64_t t0 = rig.clock.now_ns();
  EXPECT_EQ(drv.init(), Status::kTimeout);
  EXPECT_EQ(drv.health().reset_timeouts, 1u);
  const int64_t waited = rig.clock.now_ns() - t0;
  EXPECT_GE(waited, 50'000'000);   // the timeout
  EXPECT_LT(waited, 100'000'000);  // and not much more
}

TEST(Lsm6dsoxFaults, InitReportsBusFaultOnEveryConfiguredRegister) {
  const ConfigTable t = Lsm6dsox::make_config({});
  ASSERT_GE(t.n, 8u);
  for (std::size_t i = 0; i < t.n; ++i) {
    for (bool write : {true, false}) {
      sim::SimImuRig rig;
      Lsm6dsox drv(rig.lsm_bus, rig.clock);
      const uint8_t r = t.regs[i].reg;
      if (write) {
        rig.lsm.fail_writes_of(r);
      } else {
        rig.lsm.fail_reads_of(r);
      }
      EXPECT_EQ(drv.init(), Status::kIoError)
          << (write ? "write" : "read") << " fault on reg 0x" << std::hex << int(r);
      EXPECT_EQ(drv.state(), DriverState::kFailed);
      EXPECT_GE(drv.health().bus_errors, 1u);
      EXPECT_GE(rig.lsm.faults_hit(), 1u);
    }
  }
}

TEST_F(Lsm6dsoxTest, ReadBackMismatchIsBadValue) {
  rig.lsm.stick(reg::CTRL2_G, 0x00);  // gyro never leaves power-down
  EXPECT_EQ(drv.init(), Status::kBadValue);
  EXPECT_EQ(drv.health().readback_mismatches, 1u);
  EXPECT_EQ(drv.health().last_bad_reg, reg::CTRL2_G);
}

TEST(Lsm6dsoxDecode, HandMadeBytesIncludingNegativeAndFullScale) {
  // Three little-endian int16, as in OUTX/Y/Z and in a FIFO word's data; OUT_TEMP alike.
  const uint8_t g[6] = {0xFF, 0x7F,                           // +32767 (positive full scale)
                        0x00, 0x80,                           // -32768 (negative full scale)
                        0xFF, 0xFF};                          // -1
  const uint8_t a[6] = {0x00, 0x10, 0x00, 0xF0, 0x01, 0x00};  // +4096, -4096, +1
  const uint8_t t[2] = {0x00, 0x01};                          // +256 -> 26 °C
  const Vec3 gyr = Lsm6dsox::gyro_si(g, Lsm6dsoxConfig{});
  const Vec3 acc = Lsm6dsox::accel_si(a, Lsm6dsoxConfig{});
  EXPECT_DOUBLE_EQ(Lsm6dsox::temp_c(t), 26.0);
  // ±1000 dps: 35 mdps/LSB; ±8 g: 0.244 mg/LSB (values worked out by hand from those).
  EXPECT_NEAR(gyr[0], 20.016221260034367, 1e-12);
  EXPECT_NEAR(gyr[1], -20.01683212527257, 1e-12);
  EXPECT_NEAR(gyr[2], -0.0006108652381980154, 1e-15);
  EXPECT_NEAR(acc[0], 9.8010013696, 1e-12);
  EXPECT_NEAR(acc[1], -9.8010013696, 1e-12);
  EXPECT_NEAR(acc[2], 0.0023928226, 1e-10);

  Lsm6dsoxConfig wide;
  wide.accel_fs = AccelFs::k16g;
  wide.gyro_fs = GyroFs::k2000dps;
  const uint8_t fs[6] = {0xFF, 0x7F, 0x00, 0x80, 0, 0};
  EXPECT_NEAR(Lsm6dsox::gyro_si(fs, wide)[0], 40.032442520068734, 1e-12);
  EXPECT_NEAR(Lsm6dsox::accel_si(fs, wide)[0], 156.81123626839997, 1e-10);
  EXPECT_NEAR(Lsm6dsox::accel_si(fs, wide)[1], -32768 * 0.488e-3 * 9.80665, 1e-10);
}

/// One FIFO set as the driver reads it: the words after a push, by tag.
struct FifoSet {
  uint16_t words = 0;
  bool ts = false, gyro = false, accel = false, temp = false;
  Vec3 g = Vec3::Zero(), a = Vec3::Zero();
  double temp_c = 0.0;
  int16_t raw_g0 = 0, raw_a1 = 0;
};

FifoSet read_set(Lsm6dsox& drv) {
  FifoSet f;
  FifoStatus st;
  EXPECT_EQ(drv.read_fifo_status(st), Status::kOk);
  f.words = st.words;
  uint8_t w[kFifoWords * kFifoWordLen];
  EXPECT_EQ(drv.read_fifo(w, st.words), Status::kOk);
  for (std::size_t i = 0; i < st.words; ++i) {
    const uint8_t* p = w + i * kFifoWordLen;
    switch (tag::sensor(p[0])) {
      case tag::kTimestamp: f.ts = true; break;
      case tag::kGyro:
        f.gyro = true;
        f.g = Lsm6dsox::gyro_si(p + 1, drv.config());
        f.raw_g0 = le16(p + 1);
        break;
      case tag::kAccel:
        f.accel = true;
        f.a = Lsm6dsox::accel_si(p + 1, drv.config());
        f.raw_a1 = le16(p + 3);
        break;
      case tag::kTemperature:
        f.temp = true;
        f.temp_c = Lsm6dsox::temp_c(p + 1);
        break;
      default: ADD_FAILURE() << "tag byte " << int{p[0]}; break;
    }
  }
  return f;
}

TEST_F(Lsm6dsoxTest, SiRoundTripThroughTheFifoWithinOneLsb) {
  rig.lsm.set_logging(false);
  ASSERT_EQ(drv.init(), Status::kOk);
  const double acc_lsb = 0.244e-3 * kGravity, gyr_lsb = 35e-3 * kDegToRad;
  const Vec3 accs[] = {{0.1, -0.2, 9.81}, {-40.0, 25.5, -3.3}, {78.0, -78.0, 0.0}};
  const Vec3 gyrs[] = {{0.01, -0.02, 0.03}, {5.5, -10.0, 19.9}, {-19.99, 0.0, 1e-4}};
  for (int k = 0; k < 3; ++k) {
    ASSERT_TRUE(rig.lsm.push_sample(1'000'000 * k, accs[k], gyrs[k], 31.5));
    const FifoSet f = read_set(drv);
    ASSERT_TRUE(f.ts && f.gyro && f.accel) << k;
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(f.a[i], accs[k][i], acc_lsb) << k << "," << i;
      EXPECT_NEAR(f.g[i], gyrs[k][i], gyr_lsb) << k << "," << i;
    }
    if (k == 0) {  // batched at 1.6 Hz: with the first set only
      ASSERT_TRUE(f.temp);
      EXPECT_NEAR(f.temp_c, 31.5, 1.0 / 256.0);
    }
  }
  // Beyond full scale the chip saturates; so does the simulation.
  ASSERT_TRUE(rig.lsm.push_sample(5'000'000, Vec3(200.0, -200.0, 0.0), Vec3(50.0, -50.0, 0.0)));
  const FifoSet f = read_set(drv);
  EXPECT_EQ(f.raw_g0, 32767);
  EXPECT_EQ(f.raw_a1, -32768);
}

TEST_F(Lsm6dsoxTest, FifoStatusFollowsBatchingAndReads) {
  ASSERT_EQ(drv.init(), Status::kOk);
  FifoStatus st;
  ASSERT_EQ(drv.read_fifo_status(st), Status::kOk);
  EXPECT_EQ(st.words, 0);  // emptied by the bypass before the reset
  EXPECT_FALSE(st.watermark);
  rig.lsm.push_sample(1, Vec3::Zero(), Vec3::Zero());
  ASSERT_EQ(drv.read_fifo_status(st), Status::kOk);
  EXPECT_EQ(st.words, 4);  // timestamp, gyro, accel, temperature
  EXPECT_TRUE(st.watermark);
  EXPECT_TRUE(rig.lsm.int1_level());
  uint8_t w[4 * kFifoWordLen];
  ASSERT_EQ(drv.read_fifo(w, 4), Status::kOk);
  ASSERT_EQ(drv.read_fifo_status(st), Status::kOk);
  EXPECT_EQ(st.words, 0);
  EXPECT_FALSE(rig.lsm.int1_level());
  EXPECT_EQ(tag::sensor(w[0]), tag::kTimestamp);
  EXPECT_EQ(tag::sensor(w[kFifoWordLen]), tag::kGyro);
  EXPECT_EQ(tag::sensor(w[2 * kFifoWordLen]), tag::kAccel);
}

TEST_F(Lsm6dsoxTest, PeriodicCheckDetectsAChipThatResetItselfAndReinitialises) {
  ASSERT_EQ(drv.init(), Status::kOk);
  // GIVEN a running chip WHEN it silently returns to its power-on defaults
  for (std::size_t i = 0; i < drv.config_table().n; ++i)
    ASSERT_EQ(drv.check_next_register(), Status::kOk);
  rig.lsm.reset_to_defaults();
  EXPECT_EQ(rig.lsm.peek(reg::CTRL1_XL), 0x00);
  // THEN one pass of the one-register-per-call check finds it and re-initialises the chip
  int mismatches = 0;
  for (std::size_t i = 0; i < drv.config_table().n; ++i)
    if (drv.check_next_register() == Status::kBadValue) ++mismatches;
  EXPECT_EQ(mismatches, 1);
  EXPECT_EQ(drv.health().check_mismatches, 1u);
  EXPECT_EQ(drv.health().reinit_count, 1u);
  EXPECT_EQ(drv.state(), DriverState::kRunning);
  EXPECT_EQ(rig.lsm.peek(reg::CTRL3_C), 0x44);
  EXPECT_EQ(rig.lsm.peek(reg::CTRL1_XL), 0x4C);
  EXPECT_EQ(rig.lsm.peek(reg::CTRL2_G), 0x48);
}

TEST_F(Lsm6dsoxTest, ResetAfterSomeAccessesIsAlsoCaught) {
  ASSERT_EQ(drv.init(), Status::kOk);
  rig.lsm.reset_after_accesses(7);
  int found = 0;
  for (int i = 0; i < 40; ++i) {
    rig.lsm.push_sample(i, Vec3::Zero(), Vec3::Zero());
    FifoStatus st;
    (void)drv.read_fifo_status(st);
    if (drv.check_next_register() == Status::kBadValue) ++found;
  }
  EXPECT_EQ(found, 1);
  EXPECT_EQ(drv.health().reinit_count, 1u);
  EXPECT_TRUE(drv.running());
}

TEST_F(Lsm6dsoxTest, RepeatedReadErrorsSendTheDriverBackToReset) {
  ASSERT_EQ(drv.init(), Status::kOk);
  rig.lsm.fail_reads_of(reg::FIFO_DATA_OUT_TAG);
  uint8_t w[kFifoWordLen];
  for (uint32_t i = 0; i < ChipDriver::kMaxConsecutiveErrors; ++i)
    EXPECT_EQ(drv.read_fifo(w, 1), Status::kIoError);
  EXPECT_EQ(drv.state(), DriverState::kReset);
  EXPECT_EQ(drv.read_fifo(w, 1), Status::kNotReady);
  EXPECT_EQ(drv.health().bus_errors, ChipDriver::kMaxConsecutiveErrors);
  rig.lsm.clear_faults();
  ASSERT_EQ(drv.init(), Status::kOk);
  EXPECT_EQ(drv.health().reinit_count, 1u);
  rig.lsm.push_sample(1, Vec3::Zero(), Vec3::Zero());
  EXPECT_EQ(drv.read_fifo(w, 1), Status::kOk);
}

TEST_F(Lsm6dsoxTest, StepDrivesTheStateMachineWithoutBlocking) {
  EXPECT_EQ(drv.state(), DriverState::kUninit);
  ASSERT_EQ(drv.step(), Status::kOk);
  EXPECT_EQ(drv.state(), DriverState::kWaitReset);
  int steps = 0;
  while (drv.state() == DriverState::kWaitReset && steps++ < 10) ASSERT_EQ(drv.step(), Status::kOk);
  EXPECT_EQ(drv.state(), DriverState::kWaitBoot);
  // BOOT needs its 10 ms: the caller's clock moves between the steps.
  steps = 0;
  while (drv.state() == DriverState::kWaitBoot && steps++ < 20) {
    rig.clock.advance_ns(1'000'000);
    ASSERT_EQ(drv.step(), Status::kOk);
  }
  EXPECT_GE(steps, 10);
  EXPECT_EQ(drv.state(), DriverState::kConfigure);
  ASSERT_EQ(drv.step(), Status::kOk);
  EXPECT_EQ(drv.state(), DriverState::kRunning);
}

}  // namespace
}  // namespace hips::drivers::imu
