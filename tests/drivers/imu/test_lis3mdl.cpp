// LIS3MDL driver against the simulated chip: configuration bytes, the address-bit auto-increment
// rule on I2C and SPI, decoding, faults, reset detection, round trip.
#include <gtest/gtest.h>

#include <vector>

#include "drivers/imu/lis3mdl.hpp"
#include "drivers/imu/sim/sim_imu_rig.hpp"

namespace hips::drivers::imu {
namespace {

using hal::Status;
using namespace lis3mdl;

struct Lis3mdlTest : ::testing::Test {
  explicit Lis3mdlTest(hal::BusKind kind = hal::BusKind::kI2c) : rig(kind) {}
  sim::SimImuRig rig;
  Lis3mdl drv{rig.lis_bus, rig.clock};
};

TEST_F(Lis3mdlTest, InitWritesTheConfigurationBytes) {
  ASSERT_EQ(drv.init(), Status::kOk);
  EXPECT_EQ(rig.lis.peek(reg::CTRL_REG1), 0xFC);  // temperature on, UHP, 80 Hz
  EXPECT_EQ(rig.lis.peek(reg::CTRL_REG2), 0x00);  // ±4 gauss
  EXPECT_EQ(rig.lis.peek(reg::CTRL_REG3), 0x00);  // continuous
  EXPECT_EQ(rig.lis.peek(reg::CTRL_REG4), 0x0C);  // OMZ UHP, little-endian
  EXPECT_EQ(rig.lis.peek(reg::CTRL_REG5), 0x40);  // BDU
  std::vector<uint8_t> order;
  for (const auto& a : rig.lis.log())
    if (a.write) order.push_back(a.reg);
  // SOFT_RST (read-modify-write of CTRL_REG2), then the table in the ST example's order.
  EXPECT_EQ(order, (std::vector<uint8_t>{0x21, 0x20, 0x23, 0x21, 0x24, 0x22}));
  EXPECT_EQ(rig.lis.writes_to(reg::CTRL_REG2), (std::vector<uint8_t>{0x04, 0x00}));
}

TEST(Lis3mdlConfig, FortyHertzAndOtherScales) {
  Lis3mdlConfig c;
  c.odr = Odr::k40Hz;
  EXPECT_EQ(Lis3mdl::make_config(c).value_of(reg::CTRL_REG1), 0xF8);
  c.mode = Mode::kHigh;
  c.fs = Fs::k16G;
  const ConfigTable t = Lis3mdl::make_config(c);
  EXPECT_EQ(t.value_of(reg::CTRL_REG1), 0xD8);
  c.temperature = false;
  EXPECT_EQ(Lis3mdl::make_config(c).value_of(reg::CTRL_REG1), 0x58);
  EXPECT_EQ(t.value_of(reg::CTRL_REG4), 0x08);
  EXPECT_EQ(t.value_of(reg::CTRL_REG2), 0x60);
}

TEST_F(Lis3mdlTest, I2cBurstSetsTheAutoIncrementBit) {
  ASSERT_EQ(drv.init(), Status::kOk);
  rig.lis.clear_log();
  rig.lis.push_sample(Vec3(10.0, -20.0, 30.0));
  Lis3mdlSample s;
  bool fresh = false;
  ASSERT_EQ(drv.read(s, fresh), Status::kOk);
  ASSERT_EQ(rig.lis.log().size(), 9u);  // STATUS, X/Y/Z, TEMP_OUT
  for (std::size_t i = 0; i < 9; ++i) EXPECT_EQ(rig.lis.log()[i].reg, 0x27 + i);
  EXPECT_TRUE(fresh);
}

TEST_F(Lis3mdlTest, WithoutTheAutoIncrementBitABurstRereadsOneRegister) {
  // The classic LIS3MDL bug, reproduced by the simulation: an LSM6DSOX-style policy (no bit)
  // on the LIS3MDL reads STATUS_REG seven times.
  ASSERT_EQ(drv.init(), Status::kOk);
  rig.lis.push_sample(Vec3(10.0, -20.0, 30.0));
  sim::SimBus wrong(rig.lis, hal::BusKind::kI2c, hal::address_policy::kLsm6dsoxI2c);
  uint8_t b[7] = {};
  ASSERT_EQ(wrong.read(reg::STATUS_REG, b, 7), Status::kOk);
  for (uint8_t v : b) EXPECT_EQ(v, b[0]);
}

struct Lis3mdlSpiTest : Lis3mdlTest {
  Lis3mdlSpiTest() : Lis3mdlTest(hal::BusKind::kSpi) {}
};

TEST_F(Lis3mdlSpiTest, SpiUsesReadAndMultiBits) {
  ASSERT_EQ(drv.init(), Status::kOk);
  EXPECT_EQ(rig.lis.protocol_errors(), 0u);
  rig.lis.push_sample(Vec3(-5.0, 5.0, 45.0));
  Lis3mdlSample s;
  bool fresh = false;
  ASSERT_EQ(drv.read(s, fresh), Status::kOk);
  EXPECT_TRUE(fresh);
  EXPECT_NEAR(s.mag_ut[2], 45.0, 100.0 / 6842.0);
}

TEST_F(Lis3mdlSpiTest, AnSpiPolicyWithoutTheReadBitNeverFindsTheChip) {
  sim::SimBus no_read_bit(rig.lis, hal::BusKind::kSpi, hal::address_policy::kLis3mdlI2c);
  Lis3mdl bad(no_read_bit, rig.clock);
  EXPECT_EQ(bad.init(), Status::kNotFound);  // WHO_AM_I clocked in as a write: reads 0
  EXPECT_GE(rig.lis.protocol_errors(), 1u);
}

TEST(Lis3mdlDecode, HandMadeBytesIncludingNegativeAndFullScale) {
  const uint8_t b[9] = {0x08,         // ZYXDA
                        0xBA, 0x1A,   // x +6842 -> +1 gauss = 100 uT
                        0x46, 0xE5,   // y -6842 -> -100 uT
                        0xFF, 0x7F,   // z +32767 (full scale)
                        0xF8, 0xFF};  // TEMP_OUT -8 -> 24 °C
  Lis3mdlSample s;
  Lis3mdl::decode(b, Lis3mdlConfig{}, s);
  EXPECT_EQ(s.raw[0], 6842);
  EXPECT_EQ(s.raw[1], -6842);
  EXPECT_EQ(s.raw[2], 32767);
  EXPECT_DOUBLE_EQ(s.mag_ut[0], 100.0);
  EXPECT_DOUBLE_EQ(s.mag_ut[1], -100.0);
  EXPECT_NEAR(s.mag_ut[2], 478.9096755334698, 1e-12);
  EXPECT_FALSE(s.overrun);
  EXPECT_DOUBLE_EQ(s.temp_c, 24.0);

  Lis3mdlConfig wide;
  wide.fs = Fs::k16G;
  const uint8_t n[9] = {0x88, 0x00, 0x80, 0xD2, 0x04,
                        0x00, 0x00, 0x00, 0x00};  // overrun; x -32768, y 1234
  Lis3mdl::decode(n, wide, s);
  EXPECT_TRUE(s.overrun);
  EXPECT_NEAR(s.mag_ut[0], -1915.1373465809468, 1e-9);
  EXPECT_NEAR(s.mag_ut[1], 1234.0 / 1711.0 * 100.0, 1e-12);
}

TEST(Lis3mdlFaults, InitReportsBusFaultOnEveryConfiguredRegister) {
  const ConfigTable t = Lis3mdl::make_config({});
  ASSERT_EQ(t.n, 5u);
  for (std::size_t i = 0; i < t.n; ++i) {
    for (bool write : {true, false}) {
      sim::SimImuRig rig;
      Lis3mdl drv(rig.lis_bus, rig.clock);
      const uint8_t r = t.regs[i].reg;
      if (write) {
        rig.lis.fail_writes_of(r);
      } else {
        rig.lis.fail_reads_of(r);
      }
      EXPECT_EQ(drv.init(), Status::kIoError)
          << (write ? "write" : "read") << " fault on reg 0x" << std::hex << int(r);
      EXPECT_GE(drv.health().bus_errors, 1u);
    }
  }
}

TEST_F(Lis3mdlTest, ForeignWhoAmIAndStuckResetAreReported) {
  rig.lis.stick(reg::WHO_AM_I, 0x33);
  EXPECT_EQ(drv.init(), Status::kNotFound);
  rig.lis.clear_faults();
  rig.lis.set_reset_busy_reads(-1);
  EXPECT_EQ(drv.init(), Status::kTimeout);
  EXPECT_EQ(drv.health().reset_timeouts, 1u);
  rig.lis.set_reset_busy_reads(3);
  EXPECT_EQ(drv.init(), Status::kOk);
}

TEST_F(Lis3mdlTest, PeriodicCheckDetectsAChipThatResetItself) {
  ASSERT_EQ(drv.init(), Status::kOk);
  rig.lis.reset_to_defaults();  // CTRL_REG1 0x10, CTRL_REG3 0x03 (power-down)
  int mismatches = 0;
  for (std::size_t i = 0; i < drv.config_table().n; ++i)
    if (drv.check_next_register() == Status::kBadValue) ++mismatches;
  EXPECT_EQ(mismatches, 1);
  EXPECT_EQ(drv.health().reinit_count, 1u);
  EXPECT_EQ(rig.lis.peek(reg::CTRL_REG3), 0x00);
  EXPECT_EQ(rig.lis.peek(reg::CTRL_REG1), 0xFC);
}

TEST_F(Lis3mdlTest, RoundTripWithinOneLsbAndFreshness) {
  ASSERT_EQ(drv.init(), Status::kOk);
  const double lsb = 100.0 / 6842.0;
  const Vec3 fields[] = {{22.1, -5.3, -41.7}, {-399.0, 399.0, 0.01}, {0.0, 0.0, 0.0}};
  for (const Vec3& f : fields) {
    ASSERT_TRUE(rig.lis.push_sample(f, 31.5));
    Lis3mdlSample s;
    bool fresh = false;
    ASSERT_EQ(drv.read(s, fresh), Status::kOk);
    EXPECT_TRUE(fresh);
    EXPECT_DOUBLE_EQ(s.temp_c, 31.5);  // TEMP_OUT: 8 LSB/°C around 25 °C
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(s.mag_ut[i], f[i], lsb);
    // Read again without new data: not fresh, counted.
    ASSERT_EQ(drv.read(s, fresh), Status::kOk);
    EXPECT_FALSE(fresh);
  }
  EXPECT_EQ(drv.health().samples, 3u);
  EXPECT_EQ(drv.health().not_ready, 3u);
  // Two samples without a read in between: overrun reported.
  rig.lis.push_sample(fields[0]);
  rig.lis.push_sample(fields[1]);
  Lis3mdlSample s;
  bool fresh = false;
  ASSERT_EQ(drv.read(s, fresh), Status::kOk);
  EXPECT_TRUE(s.overrun);
  EXPECT_NEAR(s.mag_ut[0], fields[1][0], lsb);
}

}  // namespace
}  // namespace hips::drivers::imu
