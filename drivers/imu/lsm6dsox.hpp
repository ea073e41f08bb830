// LSM6DSOX accelerometer + gyroscope driver over a RegisterBus.
#pragma once

#include <array>
#include <cstdint>

#include "base/types.hpp"
#include "drivers/imu/chip_driver.hpp"
#include "drivers/imu/lsm6dsox_regs.hpp"

namespace hips::drivers::imu {

struct Lsm6dsoxConfig {
  lsm6dsox::Odr odr = lsm6dsox::Odr::k104Hz;  ///< accel and gyro at the same rate (loop rate)
  lsm6dsox::AccelFs accel_fs = lsm6dsox::AccelFs::k8g;
  lsm6dsox::GyroFs gyro_fs = lsm6dsox::GyroFs::k1000dps;
  /// FIFO watermark in sample sets (timestamp + gyro + accel words): INT1 rises when this many
  /// are unread. The first sample of a batch waits (n-1) periods for the rest, so the depth is
  /// the deepest that keeps the loop's 2 ms latency bound: fifo_watermark_for() (imu_unit.hpp),
  /// which is 1 at 104 Hz on I2C (the default here; tested). The FIFO holds ~1.3 s at 104 Hz
  /// whatever the watermark, so a stalled process loses nothing either way.
  uint16_t fifo_watermark_samples = 1;
  lsm6dsox::TempBatch temp_batch = lsm6dsox::TempBatch::k1_6Hz;
  bool int1_watermark = true;  ///< route the FIFO watermark to INT1
  bool spi_only = false;       ///< set CTRL4_C.I2C_disable (only when wired to SPI)
};

/// FIFO_STATUS1/2 decoded.
struct FifoStatus {
  uint16_t words = 0;      ///< DIFF_FIFO: unread words
  bool watermark = false;  ///< WTM_IA
  bool overrun = false;    ///< OVR_IA or OVR_LATCHED: words were overwritten
};

class Lsm6dsox final : public ChipDriver {
 public:
  /// Bytes of one output burst: OUT_TEMP_L (0x20) .. OUTZ_H_A (0x2D).
  static constexpr std::size_t kBurstLen = 14;

  Lsm6dsox(hal::RegisterBus& bus, Timebase& tb, const Lsm6dsoxConfig& cfg = {});

  /// The configuration table this driver writes (one place; tests assert its bytes).
  static ConfigTable make_config(const Lsm6dsoxConfig& cfg);
  /// The FIFO watermark (FIFO_CTRL1/2) in words for cfg.fifo_watermark_samples.
  static uint16_t fifo_watermark_words(const Lsm6dsoxConfig& cfg);

  // Data path (kNotReady when the driver is not running, kIoError on a bus failure, counted;
  // kMaxConsecutiveErrors in a row send the driver back to kReset).
  /// Reads FIFO_STATUS1/2. kBadValue when DIFF_FIFO exceeds the FIFO (a bus reading 0xFF).
  [[nodiscard]] Status read_fifo_status(FifoStatus& out);
  /// Reads `words` FIFO words (7 bytes each) from FIFO_DATA_OUT_TAG into `out`.
  [[nodiscard]] Status read_fifo(uint8_t* out, std::size_t words);
  /// Reads the 32-bit timestamp counter (TIMESTAMP0-3, 25 us/LSB).
  [[nodiscard]] Status read_timestamp(uint32_t& ticks);
  /// Reads WHO_AM_I and says whether it is the chip's (a disconnected SPI chip reads 0x00/0xFF).
  [[nodiscard]] Status check_presence();

  /// Three little-endian int16 (an output block or a FIFO word's data) to SI. Pure.
  static Vec3 accel_si(const uint8_t* data6, const Lsm6dsoxConfig& cfg);
  static Vec3 gyro_si(const uint8_t* data6, const Lsm6dsoxConfig& cfg);
  static double temp_c(const uint8_t* data2);

  const Lsm6dsoxConfig& config() const { return cfg_; }

 private:
  Status drain() override;
  Status quiesce() override;
  Lsm6dsoxConfig cfg_;
};

}  // namespace hips::drivers::imu
