// LSM6DSOX + LIS3MDL as one source of ImuSample / MagSample (firmware/estimation/types.hpp),
// paced by the data-ready line, with a STATUS_REG polling fallback when the line stays silent.
//
// Wiring on the device (composition root; Adafruit 9-DoF breakout on I2C bus 1, INT1 on GPIO 17):
//   using namespace hips;
//   hal::linux_bus::I2cRegisterBus lsm_bus(0x6A, hal::address_policy::kLsm6dsoxI2c);
//   hal::linux_bus::I2cRegisterBus lis_bus(0x1C, hal::address_policy::kLis3mdlI2c);
//   hal::linux_bus::GpiodDataReady int1;
//   lsm_bus.open("/dev/i2c-1"); lis_bus.open("/dev/i2c-1"); int1.open("gpiochip0", 17);
//   drivers::imu::SystemTimebase tb;
//   drivers::imu::Lsm6dsox lsm(lsm_bus, tb);
//   drivers::imu::Lis3mdl lis(lis_bus, tb);
//   drivers::imu::ImuUnit unit(lsm, &lis, &int1, tb);
//   unit.init();
//   loop: if (unit.next(imu, mag, mag_fresh) == hal::Status::kOk) { feed imu; if (mag_fresh) feed mag; }
// In playback or tests, drivers/imu/sim/SimImuRig stands in for the buses, the line and the clock.
#pragma once

#include <array>
#include <cstdint>

#include "drivers/imu/lis3mdl.hpp"
#include "drivers/imu/lsm6dsox.hpp"
#include "drivers/imu/timebase.hpp"
#include "firmware/estimation/types.hpp"
#include "hal/data_ready.hpp"

namespace hips::drivers::imu {

/// Chip axes -> sensor-frame axes: output axis i is sign[i] * chip axis index[i]. Used when the
/// two chips' axes are not aligned on the board (check the breakout's drawing); the mounting
/// rotation of the whole unit is not this, it comes from the unit's configuration.
struct AxisMap {
  std::array<uint8_t, 3> index{0, 1, 2};
  std::array<int8_t, 3> sign{1, 1, 1};
  Vec3 apply(const Vec3& v) const {
    return Vec3(sign[0] * v[index[0]], sign[1] * v[index[1]], sign[2] * v[index[2]]);
  }
};

struct ImuUnitConfig {
  int drdy_timeout_ms = 30;       ///< ~3 periods at 104 Hz: then read STATUS anyway
  int silent_waits_to_poll = 3;   ///< consecutive timeouts before switching to polling mode
  int edges_to_leave_poll = 3;    ///< consecutive edges (while polling) before trusting the line again
  int poll_slice_ms = 2;          ///< polling: wait this long (on the line if any), then read STATUS
  int poll_max_slices = 25;       ///< polling: give up (kTimeout) after this many empty slices
  int check_every_n = 8;          ///< one periodic register check every n samples (alternating chips)
  /// Between init attempts of a chip that is not running (an init can block up to ~60 ms).
  int64_t reinit_backoff_ns = 500'000'000;
  /// A step between two IMU stamps above this many nominal periods counts as a gap.
  double gap_periods = 1.8;
  AxisMap imu_axes;  ///< LSM6DSOX chip axes -> sensor frame (identity by default)
  AxisMap mag_axes;  ///< LIS3MDL chip axes -> sensor frame (identity by default)
};

struct ImuUnitHealth {
  uint32_t samples = 0;          ///< IMU samples delivered
  uint32_t edge_samples = 0;     ///< ... timestamped by a data-ready edge
  uint32_t polled_samples = 0;   ///< ... found by STATUS polling (timestamp = read time)
  uint32_t drdy_timeouts = 0;    ///< waits in edge mode that saw no edge
  uint32_t drdy_errors = 0;      ///< waits that failed
  uint32_t poll_mode_entries = 0;
  uint32_t no_data = 0;          ///< next() calls that ended in kTimeout
  uint32_t imu_errors = 0;       ///< IMU reads that failed
  uint32_t mag_samples = 0;
  uint32_t mag_errors = 0;
  uint32_t mag_overruns = 0;     ///< LIS3MDL overwrote a sample we never read
  uint32_t backwards_stamps = 0; ///< timestamps not after the previous one (dropped, counted)
  uint32_t gaps = 0;             ///< steps between stamps longer than gap_periods x 1/ODR
  int64_t max_step_ns = 0;       ///< longest step between two delivered IMU stamps
  bool polling = false;          ///< currently in polling mode
};

class ImuUnit {
 public:
  /// mag and drdy may be nullptr (accel/gyro only; pure polling). Nothing is owned.
  ImuUnit(Lsm6dsox& imu, Lis3mdl* mag, hal::DataReadyLine* drdy, Timebase& tb,
          const ImuUnitConfig& cfg = {});

  /// Initialises both chips. The IMU's status is returned; a magnetometer that fails to come up
  /// is not fatal (retried later with backoff, counted in its health).
  [[nodiscard]] Status init();

  /// Waits for the next IMU sample and reads it, plus the magnetometer when it has a new sample
  /// (mag_fresh). Timestamps: the data-ready edge when there was one, otherwise the time the
  /// polled STATUS showed data; the mag sample carries the time of the IMU tick that found it.
  /// kOk, kTimeout (no data within the polling budget), kIoError (IMU read failed),
  /// kNotReady (IMU not running and not yet re-initialised). Does not allocate.
  [[nodiscard]] Status next(ImuSample& imu, MagSample& mag, bool& mag_fresh);

  const ImuUnitHealth& health() const { return health_; }
  const Lsm6dsox& imu() const { return imu_; }
  const Lis3mdl* mag() const { return mag_; }

 private:
  enum class Wait : uint8_t { kEdge, kData, kNothing, kError };
  Wait wait_for_data(int64_t& t_ns);
  Status data_in_status(bool& ready);
  void service_chips();
  Status read_imu(int64_t t_ns, ImuSample& imu);
  void read_mag(int64_t t_ns, MagSample& mag, bool& fresh);

  Lsm6dsox& imu_;
  Lis3mdl* mag_;
  hal::DataReadyLine* drdy_;
  Timebase& tb_;
  ImuUnitConfig cfg_;
  ImuUnitHealth health_;
  int consecutive_timeouts_ = 0;
  int consecutive_edges_in_poll_ = 0;
  uint32_t tick_ = 0;
  int64_t last_imu_t_ns_ = INT64_MIN;
  int64_t nominal_period_ns_ = 0;
  int64_t next_imu_init_ns_ = 0;
  int64_t next_mag_init_ns_ = 0;
};

}  // namespace hips::drivers::imu
