// The [imu] and [mag] keys of the unit's configuration that wire the chips: the LIS3MDL's DRDY
// line (both keys or neither, never the IMU's interrupt line) and the FIFO watermark (range,
// room for a stall, the derived default). Every refusal names file, line and key.
#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include "firmware/device/device_config.hpp"
#include "tests/support/scratch.hpp"

namespace hips::device {
namespace {

struct Loaded {
  bool ok = false;
  std::string err;
  DeviceConfig cfg;
  std::string path;
};

Loaded load(const std::string& name, const std::string& text) {
  Loaded r;
  r.path = hips::test::scratch_dir("device_config") + "/" + name + ".toml";
  {
    std::ofstream f(r.path);
    f << text;
  }
  UnitConfig u;
  r.ok = load_unit_config(r.path, u, &r.err);
  r.cfg = u.device;
  return r;
}

void expect_refused(const Loaded& r, const std::string& where, const std::string& what) {
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.err.find(r.path + ":" + where), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(what), std::string::npos) << r.err;
}

TEST(DeviceConfigWiring, TheMagDrdyLineIsNotWiredByDefault) {
  const Loaded r = load("defaults", "[mag]\nenabled = true\n");
  ASSERT_TRUE(r.ok) << r.err;
  EXPECT_TRUE(r.cfg.mag_drdy_chip.empty());
  EXPECT_EQ(r.cfg.mag_drdy_line, -1);
}

TEST(DeviceConfigWiring, AMagDrdyLineWithItsChipLoads) {
  const Loaded r = load("wired", "[mag]\ndrdy_chip = \"gpiochip0\"\ndrdy_line = 27\n");
  ASSERT_TRUE(r.ok) << r.err;
  EXPECT_EQ(r.cfg.mag_drdy_chip, "gpiochip0");
  EXPECT_EQ(r.cfg.mag_drdy_line, 27);
}

TEST(DeviceConfigWiring, ALineWithoutAChipAndAChipWithoutALineAreRefused) {
  expect_refused(load("no_chip", "[imu]\nodr_hz = 104\n\n[mag]\ndrdy_line = 27\n"),
                 "5: mag.drdy_line", "needs mag.drdy_chip");
  expect_refused(load("no_line", "[mag]\nenabled = true\ndrdy_chip = \"gpiochip0\"\n"),
                 "3: mag.drdy_chip", "needs mag.drdy_line");
}

TEST(DeviceConfigWiring, TheImusInterruptLineIsRefusedUnderAnyNameOfItsChip) {
  // The IMU's INT1 defaults to gpiochip0 line 17.
  expect_refused(load("same_default", "[mag]\ndrdy_chip = \"gpiochip0\"\ndrdy_line = 17\n"),
                 "3: mag.drdy_line", "is the IMU's interrupt");
  expect_refused(load("same_path",
                      "[imu]\ndrdy_chip = \"gpiochip4\"\ndrdy_line = 22\n\n"
                      "[mag]\ndrdy_chip = \"/dev/gpiochip4\"\ndrdy_line = 22\n"),
                 "7: mag.drdy_line", "is the IMU's interrupt");
  expect_refused(load("same_number", "[mag]\ndrdy_chip = \"0\"\ndrdy_line = 17\n"),
                 "3: mag.drdy_line", "is the IMU's interrupt");
  // Another chip's line 17, or line 17 while the IMU polls: fine.
  EXPECT_TRUE(load("other_chip", "[mag]\ndrdy_chip = \"gpiochip1\"\ndrdy_line = 17\n").ok);
  EXPECT_TRUE(load("imu_polls",
                   "[imu]\ndrdy_line = -1\n\n[mag]\ndrdy_chip = \"gpiochip0\"\ndrdy_line = 17\n")
                  .ok);
}

TEST(DeviceConfigWiring, BadMagDrdyValuesAreRefused) {
  expect_refused(load("line_range", "[mag]\ndrdy_chip = \"gpiochip0\"\ndrdy_line = 5000\n"),
                 "3: mag.drdy_line", "bad value");
  expect_refused(load("line_type", "[mag]\ndrdy_chip = \"gpiochip0\"\ndrdy_line = \"27\"\n"),
                 "3: mag.drdy_line", "bad value");
  expect_refused(load("chip_empty", "[mag]\ndrdy_chip = \"\"\ndrdy_line = 27\n"),
                 "2: mag.drdy_chip", "bad value");
}

TEST(DeviceConfigWatermark, DerivedFromTheOdrAndTheBusWhenNotSet) {
  Loaded r = load("wtm_default", "[imu]\nodr_hz = 104\n");
  ASSERT_TRUE(r.ok) << r.err;
  EXPECT_EQ(r.cfg.imu_fifo_watermark, 0);
  EXPECT_EQ(imu_fifo_watermark(r.cfg), 1);  // 104 Hz: a second set would wait 9.6 ms
  r = load("wtm_fast_spi",
           "[imu]\nbus = \"spi\"\nodr_hz = 833\nspi_hz = 8000000\n\n[mag]\ndevice = "
           "\"/dev/spidev0.1\"\n");
  ASSERT_TRUE(r.ok) << r.err;
  EXPECT_EQ(imu_fifo_watermark(r.cfg), 2);  // two 1.2 ms periods and the read fit 2 ms
  r = load("wtm_fast_i2c", "[imu]\nodr_hz = 833\n");
  ASSERT_TRUE(r.ok) << r.err;
  EXPECT_EQ(imu_fifo_watermark(r.cfg), 1);  // on I2C the read of a second set does not fit
}

TEST(DeviceConfigWatermark, ASetValueIsUsedWithinItsRange) {
  const Loaded r = load("wtm_set", "[imu]\nodr_hz = 104\nfifo_watermark = 4\n");
  ASSERT_TRUE(r.ok) << r.err;
  EXPECT_EQ(imu_fifo_watermark(r.cfg), 4);
  expect_refused(load("wtm_zero", "[imu]\nfifo_watermark = 0\n"), "2: imu.fifo_watermark",
                 "1 to 69");
  expect_refused(load("wtm_big", "[imu]\nfifo_watermark = 70\n"), "2: imu.fifo_watermark",
                 "1 to 69");
  expect_refused(load("wtm_text", "[imu]\nfifo_watermark = \"4\"\n"), "2: imu.fifo_watermark",
                 "1 to 69");
  expect_refused(load("wtm_float", "[imu]\nfifo_watermark = 4.5\n"), "2: imu.fifo_watermark",
                 "1 to 69");
}

TEST(DeviceConfigWatermark, AWatermarkThatLeavesNoRoomForAStallIsRefused) {
  // 833 Hz: a 100 ms stall takes 84 of the FIFO's 138 sets, so at most 54 (odr_hz after it).
  expect_refused(load("wtm_stall", "[imu]\nfifo_watermark = 60\nodr_hz = 833\n"),
                 "2: imu.fifo_watermark", "at most 54");
  EXPECT_TRUE(load("wtm_stall_ok", "[imu]\nfifo_watermark = 54\nodr_hz = 833\n").ok);
  EXPECT_TRUE(load("wtm_slow_ok", "[imu]\nfifo_watermark = 60\nodr_hz = 104\n").ok);
}

TEST(DeviceConfigWatermark, TheShippedConfigurationsLoadWithTheDerivedDefault) {
  for (const char* f : {"/deploy/hips.toml.example", "/data/demo-unit.toml"}) {
    UnitConfig u;
    std::string err;
    ASSERT_TRUE(load_unit_config(std::string(HIPS_SOURCE_DIR) + f, u, &err)) << f << ": " << err;
    const DeviceConfig& dc = u.device;
    EXPECT_EQ(dc.imu_fifo_watermark, 0) << f;  // commented out: derived
    EXPECT_EQ(dc.mag_drdy_line, -1) << f;      // commented out: not wired
  }
}

// One file, one loader: `hips run` checks every section in one pass, a replay reads the shared
// ones and skips the device's keys unchecked (a unit's file replays as it is).
TEST(UnitConfig, RunChecksTheDeviceSectionsReplaySkipsThem) {
  const std::string path = hips::test::scratch_dir("device_config") + "/unit_replay.toml";
  std::ofstream(path) << "[walker]\nstep_k = 0.5\n[imu]\nodr_hz = 100\n[output]\ntrack = false\n";
  app::Config cfg;
  std::string err;
  ASSERT_TRUE(load_replay_config(path, cfg, &err)) << err;
  EXPECT_EQ(cfg.step_k.value_or(0.0), 0.5);
  UnitConfig u;
  EXPECT_FALSE(load_unit_config(path, u, &err));
  EXPECT_NE(err.find(path + ":4: imu.odr_hz: expected one of"), std::string::npos) << err;

  std::ofstream(path) << "[walker]\nstep = 0.5\n[imu]\nodr_hz = 104\n";
  EXPECT_FALSE(load_replay_config(path, cfg, &err));
  EXPECT_NE(err.find(path + ":2: walker.step: unknown key"), std::string::npos) << err;
  EXPECT_FALSE(load_unit_config(path, u, &err));
  EXPECT_NE(err.find(path + ":2: walker.step: unknown key"), std::string::npos) << err;

  std::ofstream(path)
      << "[output]\nudp = \"10.0.0.1:5000\"\ntrack = false\ncot = \"239.2.3.1:6969\"\ncot_origin = "
         "[51.5, -0.1]\n[mount]\nrpy_deg = [1, 2, 3]\n";
  ASSERT_TRUE(load_unit_config(path, u, &err)) << err;
  EXPECT_EQ(u.app.pose_udp, "10.0.0.1:5000");  // [output] has keys in both tables
  EXPECT_FALSE(u.device.track);
  EXPECT_EQ(u.cot.target, "239.2.3.1:6969");
  ASSERT_TRUE(u.app.mount_rpy_deg.has_value());  // [mount] read once, for both
  EXPECT_EQ((*u.app.mount_rpy_deg)[1], 2.0);
  EXPECT_TRUE(u.app.mount_set);
}

// The CoT keys are in [output]'s table like every other key: each refusal names its line, an
// unknown cot_ key is unknown, and the keys are then checked together (a target needs an origin).
TEST(UnitConfig, TheCotKeysAreReadByTheOneLoader) {
  const std::string ok =
      "[output]\ncot = \"239.2.3.1:6969\"\ncot_origin = [48.8583, 2.2945, 35]\n"
      "cot_ttl = 4\ncot_callsign = \"ENGINE-7\"\n";
  const std::string path = hips::test::scratch_dir("device_config") + "/cot.toml";
  UnitConfig u;
  std::string err;
  std::ofstream(path) << ok;
  ASSERT_TRUE(load_unit_config(path, u, &err)) << err;
  EXPECT_EQ(u.cot.target, "239.2.3.1:6969");
  EXPECT_EQ(u.cot.multicast_ttl, 4);
  EXPECT_EQ(u.cot.callsign, "ENGINE-7");
  EXPECT_DOUBLE_EQ(u.cot.origin.lat_deg, 48.8583);
  EXPECT_DOUBLE_EQ(u.cot.origin.alt_m, 35.0);
  expect_refused(load("cot_ttl", "[output]\ncot_ttl = 0\n"), "2: output.cot_ttl:", "bad value");
  expect_refused(load("cot_origin", "[output]\ncot_origin = [48.8]\n"),
                 "2: output.cot_origin:", "bad value");
  expect_refused(load("cot_unknown", "[output]\n\ncot_colour = \"red\"\n"),
                 "3: output.cot_colour:", "unknown key");
  expect_refused(load("cot_no_origin", "[output]\ncot = \"239.2.3.1:6969\"\n"), " ",
                 "output.cot_origin");
}

}  // namespace
}  // namespace hips::device
