// LSM6DSOX register map and conversion constants (datasheet names; values from
// /work/shared/style/imu_registers.md §2, cross-checked with ST lsm6dsox-pid v3.3.0).
#pragma once

#include <cstddef>
#include <cstdint>

namespace hips::drivers::imu::lsm6dsox {

namespace reg {
inline constexpr uint8_t FUNC_CFG_ACCESS = 0x01;
inline constexpr uint8_t FIFO_CTRL1 = 0x07;  ///< WTM[7:0], in FIFO words
inline constexpr uint8_t FIFO_CTRL2 = 0x08;  ///< [0] WTM8, [7] STOP_ON_WTM
inline constexpr uint8_t FIFO_CTRL3 = 0x09;  ///< [3:0] BDR_XL, [7:4] BDR_GY
inline constexpr uint8_t FIFO_CTRL4 =
    0x0A;  ///< [2:0] FIFO_MODE, [5:4] ODR_T_BATCH, [7:6] DEC_TS_BATCH
inline constexpr uint8_t COUNTER_BDR_REG1 = 0x0B;
inline constexpr uint8_t INT1_CTRL = 0x0D;
inline constexpr uint8_t INT2_CTRL = 0x0E;
inline constexpr uint8_t WHO_AM_I = 0x0F;
inline constexpr uint8_t CTRL1_XL = 0x10;
inline constexpr uint8_t CTRL2_G = 0x11;
inline constexpr uint8_t CTRL3_C = 0x12;
inline constexpr uint8_t CTRL4_C = 0x13;
inline constexpr uint8_t CTRL5_C = 0x14;
inline constexpr uint8_t CTRL6_C = 0x15;
inline constexpr uint8_t CTRL7_G = 0x16;
inline constexpr uint8_t CTRL8_XL = 0x17;
inline constexpr uint8_t CTRL9_XL = 0x18;
inline constexpr uint8_t CTRL10_C = 0x19;
inline constexpr uint8_t STATUS_REG = 0x1E;
inline constexpr uint8_t OUT_TEMP_L = 0x20;
inline constexpr uint8_t OUTX_L_G = 0x22;
inline constexpr uint8_t OUTX_L_A = 0x28;
inline constexpr uint8_t OUTZ_H_A = 0x2D;
inline constexpr uint8_t FIFO_STATUS1 = 0x3A;       ///< DIFF_FIFO[7:0]
inline constexpr uint8_t FIFO_STATUS2 = 0x3B;       ///< DIFF_FIFO[9:8] and the FIFO flags
inline constexpr uint8_t TIMESTAMP0 = 0x40;         ///< .. TIMESTAMP3 0x43: uint32 LE, 25 us/LSB
inline constexpr uint8_t TIMESTAMP2 = 0x42;         ///< writing 0xAA resets the counter
inline constexpr uint8_t FIFO_DATA_OUT_TAG = 0x78;  ///< then 6 data bytes 0x79..0x7E
inline constexpr uint8_t FIFO_DATA_OUT_Z_H = 0x7E;  ///< reading it pops the word
}  // namespace reg

namespace bits {
inline constexpr uint8_t COUNTER_BDR_REG1_DATAREADY_PULSED = 0x80;
inline constexpr uint8_t INT1_DRDY_XL = 0x01;
inline constexpr uint8_t INT1_DRDY_G = 0x02;
inline constexpr uint8_t INT1_FIFO_TH = 0x08;
inline constexpr uint8_t INT1_FIFO_OVR = 0x10;
inline constexpr uint8_t INT1_FIFO_FULL = 0x20;
inline constexpr uint8_t CTRL3_C_SW_RESET = 0x01;
inline constexpr uint8_t CTRL3_C_IF_INC = 0x04;
inline constexpr uint8_t CTRL3_C_BDU = 0x40;
inline constexpr uint8_t CTRL3_C_BOOT = 0x80;
inline constexpr uint8_t CTRL4_C_I2C_DISABLE = 0x04;
inline constexpr uint8_t CTRL4_C_DRDY_MASK = 0x08;
inline constexpr uint8_t CTRL6_C_XL_HM_MODE = 0x10;  ///< 1 = accel high-performance OFF
inline constexpr uint8_t CTRL7_G_HM_MODE = 0x80;     ///< 1 = gyro high-performance OFF
inline constexpr uint8_t CTRL9_XL_I3C_DISABLE = 0x02;
inline constexpr uint8_t CTRL10_C_TIMESTAMP_EN = 0x20;
inline constexpr uint8_t FIFO_CTRL2_WTM8 = 0x01;
inline constexpr uint8_t FIFO_MODE_MASK = 0x07;
inline constexpr uint8_t FIFO_STATUS2_DIFF_MASK = 0x03;
inline constexpr uint8_t FIFO_STATUS2_OVR_LATCHED = 0x08;  ///< cleared when FIFO_STATUS2 is read
inline constexpr uint8_t FIFO_STATUS2_FULL_IA = 0x20;
inline constexpr uint8_t FIFO_STATUS2_OVR_IA = 0x40;
inline constexpr uint8_t FIFO_STATUS2_WTM_IA = 0x80;
inline constexpr uint8_t STATUS_XLDA = 0x01;
inline constexpr uint8_t STATUS_GDA = 0x02;
inline constexpr uint8_t STATUS_TDA = 0x04;
inline constexpr uint8_t ODR_MASK = 0xF0;
inline constexpr uint8_t FS_XL_MASK = 0x0C;
inline constexpr uint8_t FS_G_MASK = 0x0E;  ///< FS_G[1:0] at bits 3:2 plus FS_125 at bit 1
}  // namespace bits

inline constexpr uint8_t kWhoAmI = 0x6C;  ///< LSM6DSO and LSM6DSOX both answer 0x6C

/// Reset values of the registers the driver and the simulation care about (datasheet register
/// table; CTRL9_XL resets with DEN_X/Y/Z set).
inline constexpr uint8_t kCtrl3CReset = 0x04;
inline constexpr uint8_t kCtrl9XlReset = 0xE0;

/// FIFO_CTRL4.FIFO_MODE codes (bits 2:0).
enum class FifoMode : uint8_t {
  kBypass = 0,
  kFifo = 1,
  kContinuousToFifo = 3,
  kBypassToContinuous = 4,
  kContinuous = 6,
  kBypassToFifo = 7
};
/// FIFO_CTRL4.ODR_T_BATCH (bits 5:4): temperature batching rate.
enum class TempBatch : uint8_t { kOff = 0, k1_6Hz = 1, k12_5Hz = 2, k52Hz = 3 };
/// FIFO_CTRL4.DEC_TS_BATCH (bits 7:6): one timestamp word every 1, 8 or 32 batch events.
enum class TsDecimation : uint8_t { kOff = 0, k1 = 1, k8 = 2, k32 = 3 };

/// FIFO_DATA_OUT_TAG: TAG_SENSOR in bits 7:3, TAG_CNT (time slot, mod 4) in 2:1, parity in 0.
namespace tag {
inline constexpr uint8_t kGyro = 0x01;
inline constexpr uint8_t kAccel = 0x02;
inline constexpr uint8_t kTemperature = 0x03;
inline constexpr uint8_t kTimestamp = 0x04;
inline constexpr uint8_t kConfigChange = 0x05;
constexpr uint8_t sensor(uint8_t tag_byte) { return static_cast<uint8_t>(tag_byte >> 3); }
constexpr uint8_t slot(uint8_t tag_byte) { return static_cast<uint8_t>((tag_byte >> 1) & 0x3); }
}  // namespace tag

inline constexpr std::size_t kFifoWords = 416;      ///< 3 KB physical FIFO, 7-byte words
inline constexpr std::size_t kFifoWordLen = 7;      ///< tag byte + 6 data bytes
inline constexpr int64_t kTimestampLsbNs = 25'000;  ///< TIMESTAMP nominal resolution

/// Output data rates (same codes for CTRL1_XL and CTRL2_G, bits 7:4).
enum class Odr : uint8_t {
  kOff = 0,
  k12_5Hz = 1,
  k26Hz = 2,
  k52Hz = 3,
  k104Hz = 4,
  k208Hz = 5,
  k417Hz = 6,
  k833Hz = 7
};
/// Accelerometer full scale; FS_XL codes are not monotonic (1 = ±16 g).
enum class AccelFs : uint8_t { k2g = 0, k16g = 1, k4g = 2, k8g = 3 };
/// Gyroscope full scale as the 3-bit FS_G:FS_125 code at bits 3:1.
enum class GyroFs : uint8_t { k250dps = 0, k125dps = 1, k500dps = 2, k1000dps = 4, k2000dps = 6 };

/// Nominal rate of an ODR code in Hz (0 for power-down).
constexpr double odr_hz(Odr o) {
  switch (o) {
    case Odr::kOff: return 0.0;
    case Odr::k12_5Hz: return 12.5;
    case Odr::k26Hz: return 26.0;
    case Odr::k52Hz: return 52.0;
    case Odr::k104Hz: return 104.0;
    case Odr::k208Hz: return 208.0;
    case Odr::k417Hz: return 417.0;
    case Odr::k833Hz: return 833.0;
  }
  return 0.0;
}
constexpr uint8_t odr_bits(Odr o) { return static_cast<uint8_t>(static_cast<uint8_t>(o) << 4); }
constexpr uint8_t fs_xl_bits(AccelFs f) {
  return static_cast<uint8_t>(static_cast<uint8_t>(f) << 2);
}
constexpr uint8_t fs_g_bits(GyroFs f) { return static_cast<uint8_t>(static_cast<uint8_t>(f) << 1); }

/// Sensitivities (datasheet table 2, typical): mg/LSB and mdps/LSB.
constexpr double accel_mg_per_lsb(AccelFs f) {
  switch (f) {
    case AccelFs::k2g: return 0.061;
    case AccelFs::k4g: return 0.122;
    case AccelFs::k8g: return 0.244;
    case AccelFs::k16g: return 0.488;
  }
  return 0.0;
}
constexpr double gyro_mdps_per_lsb(GyroFs f) {
  switch (f) {
    case GyroFs::k125dps: return 4.375;
    case GyroFs::k250dps: return 8.75;
    case GyroFs::k500dps: return 17.5;
    case GyroFs::k1000dps: return 35.0;
    case GyroFs::k2000dps: return 70.0;
  }
  return 0.0;
}
/// Decodes FS_XL / FS_G codes from register values (used by the simulation).
constexpr AccelFs accel_fs_from_ctrl1(uint8_t ctrl1_xl) {
  return static_cast<AccelFs>((ctrl1_xl & bits::FS_XL_MASK) >> 2);
}
constexpr GyroFs gyro_fs_from_ctrl2(uint8_t ctrl2_g) {
  const uint8_t code = static_cast<uint8_t>((ctrl2_g & bits::FS_G_MASK) >> 1);
  // Code 1 = FS_125 regardless of FS_G; odd codes other than 1 keep FS_125 dominant.
  if ((code & 0x1) != 0) return GyroFs::k125dps;
  return static_cast<GyroFs>(code);
}

/// Temperature: 256 LSB/°C, 0 LSB = 25 °C.
inline constexpr double kTempLsbPerC = 256.0;
inline constexpr double kTempOffsetC = 25.0;

}  // namespace hips::drivers::imu::lsm6dsox
