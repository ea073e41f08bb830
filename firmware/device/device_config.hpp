// The device sections of the unit's configuration file ([device] [imu] [mag] [reader] [output]),
// key tables for the one loader (firmware/app/config_file.hpp), and the whole file as `hips run`
// reads it. Documented in docs/configuration.md, docs/device.md and deploy/hips.toml.example.
#pragma once

#include <string>
#include <vector>

#include "drivers/rfid/reader_factory.hpp"
#include "firmware/app/config.hpp"
#include "firmware/device/recorder.hpp"
#include "firmware/exports/cot_output.hpp"

namespace hips::device {

struct DeviceConfig {
  // [device]
  std::string unit_id = "hips1";
  std::string log_dir = "/var/lib/hips";  ///< recordings, tracks, the state file
  std::string state_file;                 ///< default <log_dir>/state.txt
  double state_period_s = 2.0;
  bool resume = true;
  double walk_speed_mps = 1.5;
  double max_downtime_s = 3600.0;
  bool realtime = true;
  int rt_priority = 50;
  double health_period_s = 1.0;
  /// 0: the watchdog is fed while the loop runs, whatever the IMU does (the unit re-initialises
  /// a dead IMU itself); > 0: also stopped after this long without a sample (systemd restarts).
  double watchdog_imu_timeout_s = 0.0;
  LogPolicy log_policy;  ///< log_max_file_mb, log_retention_days, log_min_free_mb
  // [imu]
  std::string imu_bus = "i2c";            ///< "i2c" | "spi"
  std::string imu_device = "/dev/i2c-1";  ///< i2c adapter or spidev node
  int imu_address = 0x6A;
  int imu_spi_hz = 8'000'000;
  double imu_odr_hz = 104.0;  ///< 12.5 26 52 104 208 417 833
  std::string drdy_chip = "gpiochip0";
  int drdy_line = 17;  ///< -1: no line, poll STATUS
  /// FIFO watermark in sample sets; 0: derived from the ODR and the bus (imu_fifo_watermark()).
  int imu_fifo_watermark = 0;
  // [mag]
  bool mag_enabled = true;
  std::string mag_device;  ///< default: the IMU's bus device (required on SPI)
  int mag_address = 0x1C;
  /// The LIS3MDL's DRDY pin, where the board wires it (both or neither; not the IMU's line):
  /// its edges stamp the mag samples. Not wired: stamped at read time.
  std::string mag_drdy_chip;
  int mag_drdy_line = -1;  ///< -1: not wired
  // [reader]
  bool reader_enabled = false;
  std::string reader_device;
  int reader_baud = 115200;
  drivers::rfid::ReaderSettings reader;
  // [output]
  bool track = true;  ///< <log_dir>/<unit>-NNNN.track.csv
  double pose_rate_hz = 1.0;
  std::string serial;  ///< tty path (UART, /dev/rfcomm0), empty = off
  int serial_baud = 115200;
  // [output] udp is the shared sections' (app::Config::pose_udp), cot* UnitConfig::cot
};

/// Where the keys checked against each other were set (0: not set).
struct KeyLines {
  long bus = 0, fifo_watermark = 0, mag_drdy_chip = 0, mag_drdy_line = 0;
};

/// The key tables of the device sections, storing into `cfg`, `at` and `cot` (which must outlive
/// them).
std::vector<app::SectionSpec> device_sections(DeviceConfig& cfg, KeyLines& at,
                                              exports::CotOutputSettings& cot);

/// The whole configuration file of a unit.
struct UnitConfig {
  app::Config app;                 ///< the sections replay reads too
  DeviceConfig device;             ///< [device] [imu] [mag] [reader] [output]
  exports::CotOutputSettings cot;  ///< [output] cot*
};

/// Reads every section of `path` in one pass, then checks the keys that involve each other.
/// False with *err naming file, line and key.
bool load_unit_config(const std::string& path, UnitConfig& cfg, std::string* err);

/// What `hips replay --config` reads of a unit's file: the shared sections, the device's skipped.
bool load_replay_config(const std::string& path, app::Config& cfg, std::string* err);

/// LSM6DSOX ODR code for a rate in Hz; false when the chip has no such rate.
bool lsm6dsox_odr_from_hz(double hz, int* code);

/// The FIFO watermark the unit runs with: imu.fifo_watermark when set, else the deepest that
/// keeps the 2 ms latency bound at the configured ODR and bus (drivers::imu::fifo_watermark_for,
/// I2C taken at 400 kHz).
int imu_fifo_watermark(const DeviceConfig& cfg);

/// True when two GPIO chip names denote one chip ("gpiochip0", "/dev/gpiochip0", "0").
bool same_gpio_chip(const std::string& a, const std::string& b);

}  // namespace hips::device
