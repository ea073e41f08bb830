// LIS3MDL register map and conversion constants (datasheet names; values from
// /work/shared/style/imu_registers.md §3, ST lis3mdl-pid, reset values from the datasheet
// register table).
#pragma once

#include <cstdint>

namespace hips::drivers::imu::lis3mdl {

namespace reg {
inline constexpr uint8_t WHO_AM_I = 0x0F;
inline constexpr uint8_t CTRL_REG1 = 0x20;
inline constexpr uint8_t CTRL_REG2 = 0x21;
inline constexpr uint8_t CTRL_REG3 = 0x22;
inline constexpr uint8_t CTRL_REG4 = 0x23;
inline constexpr uint8_t CTRL_REG5 = 0x24;
inline constexpr uint8_t STATUS_REG = 0x27;
inline constexpr uint8_t OUT_X_L = 0x28;
inline constexpr uint8_t OUT_Z_H = 0x2D;
inline constexpr uint8_t TEMP_OUT_L = 0x2E;
inline constexpr uint8_t INT_CFG = 0x30;
}  // namespace reg

namespace bits {
inline constexpr uint8_t CTRL_REG1_TEMP_EN = 0x80;
inline constexpr uint8_t CTRL_REG1_OM_MASK = 0x60;
inline constexpr uint8_t CTRL_REG1_DO_MASK = 0x1C;
inline constexpr uint8_t CTRL_REG1_FAST_ODR = 0x02;
inline constexpr uint8_t CTRL_REG2_FS_MASK = 0x60;
inline constexpr uint8_t CTRL_REG2_REBOOT = 0x08;
inline constexpr uint8_t CTRL_REG2_SOFT_RST = 0x04;
inline constexpr uint8_t CTRL_REG3_MD_MASK = 0x03;
inline constexpr uint8_t CTRL_REG4_OMZ_MASK = 0x0C;
inline constexpr uint8_t CTRL_REG4_BLE = 0x02;
inline constexpr uint8_t CTRL_REG5_BDU = 0x40;
inline constexpr uint8_t STATUS_ZYXDA = 0x08;
inline constexpr uint8_t STATUS_ZYXOR = 0x80;
}  // namespace bits

inline constexpr uint8_t kWhoAmI = 0x3D;

/// Reset values (datasheet register table).
inline constexpr uint8_t kCtrlReg1Reset = 0x10;
inline constexpr uint8_t kCtrlReg3Reset = 0x03;  ///< power-down
inline constexpr uint8_t kIntCfgReset = 0xE8;

/// Nominal rate of a DO code in Hz.
constexpr double odr_hz_of_code(uint8_t code) {
  constexpr double kHz[8] = {0.625, 1.25, 2.5, 5.0, 10.0, 20.0, 40.0, 80.0};
  return kHz[code & 0x7];
}

/// Output data rate (DO, bits 4:2 of CTRL_REG1, FAST_ODR off). The loop uses 80 or 40 Hz.
enum class Odr : uint8_t { k10Hz = 4, k20Hz = 5, k40Hz = 6, k80Hz = 7 };
/// Operating mode of X/Y (CTRL_REG1.OM) and Z (CTRL_REG4.OMZ).
enum class Mode : uint8_t { kLowPower = 0, kMedium = 1, kHigh = 2, kUltraHigh = 3 };
/// Full scale (CTRL_REG2.FS, bits 6:5).
enum class Fs : uint8_t { k4G = 0, k8G = 1, k12G = 2, k16G = 3 };

/// Sensitivity (datasheet table 3): LSB per gauss; 1 gauss = 100 uT.
constexpr double lsb_per_gauss(Fs f) {
  switch (f) {
    case Fs::k4G: return 6842.0;
    case Fs::k8G: return 3421.0;
    case Fs::k12G: return 2281.0;
    case Fs::k16G: return 1711.0;
  }
  return 1.0;
}
inline constexpr double kUtPerGauss = 100.0;
/// TEMP_OUT: 8 LSB/°C, 0 LSB = 25 °C (lis3mdl_from_lsb_to_celsius).
inline constexpr double kTempLsbPerC = 8.0;
inline constexpr double kTempOffsetC = 25.0;

constexpr Fs fs_from_ctrl2(uint8_t ctrl2) {
  return static_cast<Fs>((ctrl2 & bits::CTRL_REG2_FS_MASK) >> 5);
}

}  // namespace hips::drivers::imu::lis3mdl
