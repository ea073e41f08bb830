// The simulated chips themselves: reset values, auto-increment rules, INT1 pulsed vs latched,
// fault injection. (The driver tests rely on these behaviours, so they are pinned here.)
#include <gtest/gtest.h>

#include "drivers/imu/sim/sim_imu_rig.hpp"

namespace hips::drivers::imu::sim {
namespace {

using hal::Status;

TEST(SimLsm6dsox, ResetValuesAndReadOnlyRegisters) {
  SimLsm6dsox c;
  SimBus bus(c, hal::BusKind::kI2c, hal::address_policy::kLsm6dsoxI2c);
  uint8_t v = 0;
  ASSERT_EQ(bus.read(0x0F, &v, 1), Status::kOk);
  EXPECT_EQ(v, 0x6C);
  ASSERT_EQ(bus.read(0x12, &v, 1), Status::kOk);
  EXPECT_EQ(v, 0x04);
  ASSERT_EQ(bus.read(0x18, &v, 1), Status::kOk);
  EXPECT_EQ(v, 0xE0);
  const uint8_t w = 0x55;
  ASSERT_EQ(bus.write(0x0F, &w, 1), Status::kOk);  // WHO_AM_I is read-only
  EXPECT_EQ(c.peek(0x0F), 0x6C);
}

TEST(SimLsm6dsox, BurstsIncrementOnlyWithIfInc) {
  SimLsm6dsox c;
  SimBus bus(c, hal::BusKind::kI2c, hal::address_policy::kLsm6dsoxI2c);
  for (uint8_t r = 0x20; r <= 0x2D; ++r) c.poke(r, r);
  uint8_t b[4] = {};
  ASSERT_EQ(bus.read(0x22, b, 4), Status::kOk);
  EXPECT_EQ(b[0], 0x22);
  EXPECT_EQ(b[3], 0x25);
  const uint8_t no_inc = 0x40;  // BDU only
  ASSERT_EQ(bus.write(0x12, &no_inc, 1), Status::kOk);
  ASSERT_EQ(bus.read(0x22, b, 4), Status::kOk);
  EXPECT_EQ(b[0], 0x22);
  EXPECT_EQ(b[3], 0x22);
}

TEST(SimLsm6dsox, PulsedModeGivesAnEdgePerSampleLatchedModeStallsUntilRead) {
  ManualTimebase tb;
  SimDataReadyLine line(&tb);
  SimLsm6dsox c;
  c.attach_int1(&line);
  c.poke(0x11, 0x48);  // gyro on
  c.poke(0x0D, 0x02);  // DRDY_G on INT1
  // Latched (COUNTER_BDR_REG1 = 0): three samples, nobody reads -> one edge only.
  for (int i = 0; i < 3; ++i) c.push_sample(i, Vec3::Zero(), Vec3::Zero());
  EXPECT_EQ(line.pulses(), 1u);
  EXPECT_TRUE(c.int1_level());
  SimBus bus(c, hal::BusKind::kI2c, hal::address_policy::kLsm6dsoxI2c);
  uint8_t b[12];
  ASSERT_EQ(bus.read(0x22, b, 12), Status::kOk);  // reading re-arms
  EXPECT_FALSE(c.int1_level());
  c.push_sample(10, Vec3::Zero(), Vec3::Zero());
  EXPECT_EQ(line.pulses(), 2u);
  // Pulsed: one edge per sample regardless of reads.
  c.poke(0x0B, 0x80);
  for (int i = 0; i < 3; ++i) c.push_sample(20 + i, Vec3::Zero(), Vec3::Zero());
  EXPECT_EQ(line.pulses(), 5u);
  // The line drains to the newest edge and counts the rest as missed.
  const hal::DataReadyEvent ev = line.wait(10);
  EXPECT_EQ(ev.status, Status::kOk);
  EXPECT_EQ(ev.t_ns, 22);
  EXPECT_EQ(line.extra_edges(), 4u);
  EXPECT_EQ(line.wait(10).status, Status::kTimeout);
  EXPECT_EQ(tb.now_ns(), 22 + 10'000'000);
}

TEST(SimChip, FaultsHitAnyAccessTouchingTheRegister) {
  SimLsm6dsox c;
  SimBus bus(c, hal::BusKind::kI2c, hal::address_policy::kLsm6dsoxI2c);
  c.fail_reads_of(0x25);
  uint8_t b[12];
  EXPECT_EQ(bus.read(0x22, b, 12), Status::kIoError);  // burst covers 0x25
  EXPECT_EQ(bus.read(0x26, b, 2), Status::kOk);
  c.fail_writes_of(0x10);
  const uint8_t v = 0x4C;
  EXPECT_EQ(bus.write(0x10, &v, 1), Status::kIoError);
  EXPECT_EQ(bus.read(0x10, b, 1), Status::kOk);  // reads of it still work
  c.fail_everything();
  EXPECT_EQ(bus.read(0x0F, b, 1), Status::kIoError);
  c.clear_faults();
  EXPECT_EQ(bus.read(0x0F, b, 1), Status::kOk);
  EXPECT_EQ(c.faults_hit(), 3u);
  EXPECT_EQ(bus.errors(), 3u);
}

TEST(SimLis3mdl, AutoIncrementComesFromTheAddressBit) {
  SimLis3mdl c;
  for (uint8_t r = 0x27; r <= 0x2D; ++r) c.poke(r, r);
  uint8_t b[3];
  ASSERT_EQ(c.wire_read(hal::BusKind::kI2c, 0x28 | 0x80, b, 3), Status::kOk);
  EXPECT_EQ(b[2], 0x2A);
  ASSERT_EQ(c.wire_read(hal::BusKind::kI2c, 0x28, b, 3), Status::kOk);
  EXPECT_EQ(b[2], 0x28);
  ASSERT_EQ(c.wire_read(hal::BusKind::kSpi, 0x28 | 0xC0, b, 3), Status::kOk);
  EXPECT_EQ(b[2], 0x2A);
  ASSERT_EQ(c.wire_read(hal::BusKind::kSpi, 0x28 | 0x80, b, 3), Status::kOk);
  EXPECT_EQ(b[2], 0x28);
  EXPECT_EQ(c.protocol_errors(), 0u);
}

TEST(SimLis3mdl, ResetValuesAndPowerDown) {
  SimLis3mdl c;
  EXPECT_EQ(c.peek(0x0F), 0x3D);
  EXPECT_EQ(c.peek(0x20), 0x10);
  EXPECT_EQ(c.peek(0x22), 0x03);
  EXPECT_EQ(c.peek(0x30), 0xE8);
  EXPECT_FALSE(c.push_sample(Vec3(1, 2, 3)));  // power-down at reset: no conversions
  c.poke(0x22, 0x00);
  EXPECT_TRUE(c.push_sample(Vec3(1, 2, 3)));
  EXPECT_EQ(c.peek(0x27), 0x0F);
}

TEST(SimRig, FeedsRecordedSamplesAtTheirTimes) {
  SimImuRig rig(hal::BusKind::kSpi, 0);
  rig.lsm.poke(0x10, 0x4C);
  rig.lsm.poke(0x11, 0x48);
  rig.lsm.poke(0x0D, 0x02);
  rig.lsm.poke(0x0B, 0x80);
  ImuSample s;
  s.t_us = 12345;
  s.acc = Vec3(0, 0, 9.8);
  s.has_acc = s.has_gyr = true;
  rig.feed(s);
  EXPECT_EQ(rig.clock.now_ns(), 12'345'000);
  const hal::DataReadyEvent ev = rig.int1.wait(0);
  EXPECT_EQ(ev.status, Status::kOk);
  EXPECT_EQ(ev.t_ns, 12'345'000);
}

}  // namespace
}  // namespace hips::drivers::imu::sim
