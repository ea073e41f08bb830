// LSM6DSOX accelerometer + gyroscope driver over a RegisterBus.
#pragma once

#include <array>
#include <cstdint>

#include "drivers/imu/chip_driver.hpp"
#include "drivers/imu/lsm6dsox_regs.hpp"
#include "firmware/estimation/types.hpp"

namespace hips::drivers::imu {

struct Lsm6dsoxConfig {
  lsm6dsox::Odr odr = lsm6dsox::Odr::k104Hz;  ///< accel and gyro at the same rate (loop rate)
  lsm6dsox::AccelFs accel_fs = lsm6dsox::AccelFs::k8g;
  lsm6dsox::GyroFs gyro_fs = lsm6dsox::GyroFs::k1000dps;
  bool drdy_on_int1 = true;  ///< route gyro data-ready to INT1 (pulsed)
  bool spi_only = false;     ///< set CTRL4_C.I2C_disable (only when wired to SPI)
};

/// One sample in SI units, chip (sensor) frame, plus the raw counts it came from.
struct Lsm6dsoxSample {
  Vec3 acc_mps2 = Vec3::Zero();  ///< specific force, m/s^2 (+g on the up axis at rest)
  Vec3 gyr_rads = Vec3::Zero();  ///< angular rate, rad/s
  double temp_c = 0.0;           ///< die temperature, °C
  std::array<int16_t, 3> raw_acc{};
  std::array<int16_t, 3> raw_gyr{};
  int16_t raw_temp = 0;
};

class Lsm6dsox final : public ChipDriver {
 public:
  /// Bytes of one output burst: OUT_TEMP_L (0x20) .. OUTZ_H_A (0x2D).
  static constexpr std::size_t kBurstLen = 14;

  Lsm6dsox(hal::RegisterBus& bus, Timebase& tb, const Lsm6dsoxConfig& cfg = {});

  /// The configuration table this driver writes (one place; tests assert its bytes).
  static ConfigTable make_config(const Lsm6dsoxConfig& cfg);

  /// Burst-reads temperature, gyro and accel (14 bytes from 0x20) and converts them.
  /// kNotReady when the driver is not running, kIoError on a bus failure (counted).
  [[nodiscard]] Status read(Lsm6dsoxSample& out);
  /// Reads STATUS_REG (XLDA bit0, GDA bit1, TDA bit2).
  [[nodiscard]] Status read_status(uint8_t& status);

  /// Converts one output burst (as laid out from 0x20) to SI. Pure.
  static void decode(const uint8_t* burst14, const Lsm6dsoxConfig& cfg, Lsm6dsoxSample& out);

  const Lsm6dsoxConfig& config() const { return cfg_; }

 private:
  Status drain() override;
  Lsm6dsoxConfig cfg_;
};

}  // namespace hips::drivers::imu
