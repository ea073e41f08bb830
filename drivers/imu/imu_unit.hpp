// LSM6DSOX + LIS3MDL as one source of ImuSample / MagSample (firmware/estimation/types.hpp).
//
// The LSM6DSOX runs its FIFO in continuous mode: gyro and accel batched at the ODR, a timestamp
// word with every set, the temperature at 1.6 Hz. INT1 carries the FIFO watermark; next() sleeps
// on that line (timeout derived from the ODR), reads the whole FIFO in one go into fixed storage
// and hands the samples out one per call, so a stalled process finds its samples in the chip
// (416 words: ~1.3 s at 104 Hz) instead of losing them. Sample times are the chip's timestamp
// counter mapped to CLOCK_MONOTONIC (ChipClock: offset and drift fitted, jumps detected). Without
// a line (or while it stays silent) the FIFO is polled on an ODR-derived slice; the stamps stay
// the chip's. The LIS3MDL is stamped by its DRDY line where one is wired, else at read time.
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
//   loop: if (unit.next(imu, mag, mag_fresh) == hal::Status::kOk) { if (mag_fresh) feed mag; feed
//   imu; }
// In playback or tests, drivers/imu/sim/SimImuRig stands in for the buses, the line and the clock.
#pragma once

#include <array>
#include <cstdint>

#include "base/types.hpp"
#include "drivers/imu/chip_clock.hpp"
#include "drivers/imu/lis3mdl.hpp"
#include "drivers/imu/lsm6dsox.hpp"
#include "drivers/imu/timebase.hpp"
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
  int silent_waits_to_poll = 3;  ///< consecutive timeouts before switching to polling mode
  int edges_to_leave_poll =
      3;  ///< consecutive edges (while polling) before trusting the line again
  /// Edge wait: the watermark's fill time plus this many ODR periods, then look anyway.
  int wait_extra_periods = 2;
  int poll_slices_per_period = 2;  ///< polling: look at the FIFO this often per ODR period
  int poll_budget_periods = 4;     ///< polling: give up (kTimeout) after this many empty periods
  int check_every_n = 8;  ///< one periodic register check every n samples (alternating chips)
  /// WHO_AM_I read at least this often: an SPI chip that is gone reads 0x00/0xFF without any
  /// bus error, and this bounds how long that goes unseen (with the FIFO plausibility checks).
  int64_t presence_check_ns = 50'000'000;
  /// Between init attempts of a chip that is not running (an init can block up to ~110 ms).
  int64_t reinit_backoff_ns = 500'000'000;
  /// A step between two IMU stamps above this many nominal periods counts as a gap.
  double gap_periods = 1.8;
  AxisMap imu_axes;  ///< LSM6DSOX chip axes -> sensor frame (identity by default)
  AxisMap mag_axes;  ///< LIS3MDL chip axes -> sensor frame (identity by default)
};

struct ImuUnitHealth {
  uint32_t samples = 0;         ///< IMU samples delivered
  uint32_t edge_samples = 0;    ///< ... from a FIFO read woken by the watermark edge
  uint32_t polled_samples = 0;  ///< ... from a FIFO read found by polling or after a timeout
  uint32_t drdy_timeouts = 0;   ///< waits in edge mode that saw no edge
  uint32_t drdy_errors = 0;     ///< waits that failed
  uint32_t poll_mode_entries = 0;
  uint32_t no_data = 0;          ///< next() calls that ended in kTimeout
  uint32_t imu_errors = 0;       ///< IMU reads that failed
  uint32_t fifo_reads = 0;       ///< FIFO batches read
  uint32_t fifo_overruns = 0;    ///< batches in which the chip had overwritten unread words
  uint32_t max_batch = 0;        ///< most samples found in one FIFO read
  uint32_t bad_words = 0;        ///< FIFO words with no valid tag (or no partner), not delivered
  uint32_t implausible = 0;      ///< FIFO levels / WHO_AM_I answers no chip gives (bus gone)
  uint32_t clock_jumps = 0;      ///< chip timestamp jumps (counter or chip reset)
  double clock_drift_ppm = 0.0;  ///< the chip oscillator against CLOCK_MONOTONIC
  uint32_t mag_samples = 0;
  uint32_t mag_errors = 0;
  uint32_t mag_overruns = 0;      ///< LIS3MDL overwrote a sample we never read
  uint32_t mag_late = 0;          ///< mag samples stamped before an IMU sample already delivered
  uint32_t mag_edge_stamps = 0;   ///< mag samples stamped by their DRDY edge
  uint32_t mag_read_stamps = 0;   ///< ... at read time although a DRDY line is wired (no edge)
  uint32_t backwards_stamps = 0;  ///< timestamps not after the previous one (dropped, counted)
  uint32_t gaps = 0;              ///< steps between stamps longer than gap_periods x 1/ODR
  int64_t max_step_ns = 0;        ///< longest step between two delivered IMU stamps
  bool polling = false;           ///< currently in polling mode
};

/// The chips' last die temperatures (°C), with their CLOCK_MONOTONIC stamps in us. A value is
/// valid only once the chip reported one inside the parts' range (-40..+85 °C, with margin).
struct ChipTemperatures {
  double imu_c = 0.0;
  int64_t imu_t_us = 0;
  bool imu_valid = false;
  double mag_c = 0.0;
  int64_t mag_t_us = 0;
  bool mag_valid = false;
};

/// What the FIFO watermark's depth is derived from (docs/device.md, "FIFO watermark"). The loop
/// runs once per sample, so its rate is the ODR: the watermark only saves wake-ups, and costs
/// the first sample of every batch (n-1) periods of waiting for the rest.
struct WatermarkBudget {
  double odr_hz = 104.0;
  /// One byte on the bus: I2C at 400 kHz 22.5 us (9 clocks), SPI 8 clocks at its clock rate.
  int64_t byte_ns = 22'500;
  int64_t latency_ns = 2'000'000;  ///< sample -> navigator, the loop's bound
  int64_t wake_ns = 200'000;       ///< edge -> loop thread running (SCHED_FIFO on the unit)
};

/// Bytes on the bus before the first sample of an n-set batch reaches the loop: FIFO_STATUS,
/// TIMESTAMP0-3, the n sets, a WHO_AM_I, the magnetometer's burst, 3 address bytes a transfer.
int64_t batch_read_bytes(int64_t sets);
/// The deepest watermark (sample sets, >= 1) whose first sample still reaches the loop within
/// the budget: (n-1) periods waiting + the wake-up + the batch's read <= latency_ns.
uint16_t fifo_watermark_for(const WatermarkBudget& b);
/// The deepest watermark that still leaves `stall_ns` of FIFO (416 words, 3 a set) for a stalled
/// process at odr_hz, and never more than the driver's cap (half the FIFO).
uint16_t max_fifo_watermark(double odr_hz, int64_t stall_ns = 100'000'000);

class ImuUnit {
 public:
  /// mag and drdy may be nullptr (accel/gyro only; pure polling). Nothing is owned.
  ImuUnit(Lsm6dsox& imu, Lis3mdl* mag, hal::DataReadyLine* drdy, Timebase& tb,
          const ImuUnitConfig& cfg = {});

  /// The LIS3MDL's DRDY pin, where the board wires it: its edges stamp the mag samples (an
  /// overrun sample gets the edge plus whole mag periods). nullptr: stamped at read time.
  void set_mag_data_ready(hal::DataReadyLine* line) {
    mag_drdy_ = line;
    mag_edge_held_ = false;
  }

  /// Initialises both chips. The IMU's status is returned; a magnetometer that fails to come up
  /// is not fatal (retried later with backoff, counted in its health).
  [[nodiscard]] Status init();

  /// The next IMU sample, from the buffered FIFO batch or, when that is used up, from the next
  /// batch (waiting for the watermark edge or polling). mag_fresh when a magnetometer sample
  /// goes with it: its stamp is its own (DRDY edge or read time), never after the IMU sample's,
  /// so a consumer that writes the mag before the IMU sample keeps time order.
  /// kOk, kTimeout (no data within the ODR-derived budget), kIoError (IMU read failed or the
  /// chip is gone), kNotReady (IMU not running and not yet re-initialised). Does not allocate.
  [[nodiscard]] Status next(ImuSample& imu, MagSample& mag, bool& mag_fresh);

  const ImuUnitHealth& health() const { return health_; }
  const ChipTemperatures& temperatures() const { return temps_; }
  const Lsm6dsox& imu() const { return imu_; }
  const Lis3mdl* mag() const { return mag_; }
  /// The edge wait's timeout and the polling slice, as derived from the ODR (ms).
  int wait_timeout_ms() const { return wait_timeout_ms_; }
  int64_t period_ns() const { return period_ns_; }

 private:
  enum class Wait : uint8_t { kEdge, kData, kNothing, kError };
  Wait wait_for_batch();
  Wait poll_for_batch();
  Status fetch_batch(bool& got);
  void parse_batch(std::size_t words);
  void emit(int64_t ticks);
  Status check_presence_if_due();
  void service_chips();
  void sweep_registers();
  Status deliver(ImuSample& imu, MagSample& mag, bool& mag_fresh);
  bool read_mag(MagSample& out);
  int64_t mag_stamp_ns(int64_t read_start_ns, bool overrun);
  void pair_mag(int64_t imu_t_us, MagSample& mag, bool& fresh);
  void note_temperature(bool imu_chip, double c, int64_t t_ns);

  static constexpr std::size_t kMaxBatch = lsm6dsox::kFifoWords / 2;

  Lsm6dsox& imu_;
  Lis3mdl* mag_;
  hal::DataReadyLine* drdy_;
  hal::DataReadyLine* mag_drdy_ = nullptr;
  Timebase& tb_;
  ImuUnitConfig cfg_;
  ImuUnitHealth health_;
  ChipTemperatures temps_;
  ChipClock chip_clock_{lsm6dsox::kTimestampLsbNs};
  int64_t period_ns_ = 0;
  int64_t period_ticks_ = 0;
  int wait_timeout_ms_ = 0;
  int64_t poll_slice_ns_ = 0;

  std::array<uint8_t, lsm6dsox::kFifoWords * lsm6dsox::kFifoWordLen> words_{};
  std::array<ImuSample, kMaxBatch> batch_{};
  std::size_t batch_n_ = 0, batch_i_ = 0;
  bool batch_from_edge_ = false;
  // Parser state (kept across batches: a set may straddle two reads).
  int64_t ts_ticks_ = 0;
  bool have_ts_ = false;
  int sets_since_ts_ = 0;
  bool have_g_ = false, have_a_ = false;
  Vec3 g_ = Vec3::Zero(), a_ = Vec3::Zero();

  int64_t mag_edge_ns_ = 0;  ///< a DRDY edge that rose during a read: the next sample's
  bool mag_edge_held_ = false;
  MagSample held_mag_;
  bool mag_held_ = false;

  int consecutive_timeouts_ = 0;
  int consecutive_edges_in_poll_ = 0;
  uint32_t tick_ = 0;
  int64_t last_imu_t_ns_ = INT64_MIN;
  int64_t last_presence_ns_ = INT64_MIN;
  int64_t next_imu_init_ns_ = 0;
  int64_t next_mag_init_ns_ = 0;
};

}  // namespace hips::drivers::imu
