// LIS3MDL magnetometer driver over a RegisterBus.
#pragma once

#include <array>
#include <cstdint>

#include "base/types.hpp"
#include "drivers/imu/chip_driver.hpp"
#include "drivers/imu/lis3mdl_regs.hpp"

namespace hips::drivers::imu {

struct Lis3mdlConfig {
  lis3mdl::Odr odr = lis3mdl::Odr::k80Hz;
  lis3mdl::Mode mode =
      lis3mdl::Mode::kUltraHigh;      ///< UHP: lowest noise; 80 Hz is its top non-fast rate
  lis3mdl::Fs fs = lis3mdl::Fs::k4G;  ///< Earth field is 0.25-0.65 G
  bool temperature = true;            ///< CTRL_REG1.TEMP_EN: die temperature sensor on
};

/// One sample in uT, chip (sensor) frame, with the raw counts and the status byte.
struct Lis3mdlSample {
  Vec3 mag_ut = Vec3::Zero();
  std::array<int16_t, 3> raw{};
  uint8_t status = 0;    ///< STATUS_REG as read with the sample
  bool overrun = false;  ///< ZYXOR: a sample was overwritten before it was read
  double temp_c = 0.0;   ///< die temperature (TEMP_OUT), °C; meaningful with TEMP_EN only
};

class Lis3mdl final : public ChipDriver {
 public:
  /// Bytes of one burst: STATUS_REG (0x27) .. OUT_Z_H (0x2D), TEMP_OUT_L/H (0x2E-0x2F).
  static constexpr std::size_t kBurstLen = 9;

  Lis3mdl(hal::RegisterBus& bus, Timebase& tb, const Lis3mdlConfig& cfg = {});

  static ConfigTable make_config(const Lis3mdlConfig& cfg);

  /// One burst of status + outputs. `fresh` is true when STATUS.ZYXDA said the sample is new;
  /// `out` is filled either way. kNotReady when the driver is not running.
  [[nodiscard]] Status read(Lis3mdlSample& out, bool& fresh);

  /// Converts one burst (status byte, X/Y/Z then temperature, little-endian) to uT / °C. Pure.
  static void decode(const uint8_t* burst9, const Lis3mdlConfig& cfg, Lis3mdlSample& out);
  /// The configured output period, ns.
  int64_t period_ns() const;

  const Lis3mdlConfig& config() const { return cfg_; }

 private:
  Status drain() override;
  Lis3mdlConfig cfg_;
};

}  // namespace hips::drivers::imu
