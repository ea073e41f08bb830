// The part both drivers share: identity check, software reset with timeout, configuration from one
// table written then read back, a periodic one-register-per-call check, an explicit state machine
// and health counters (the PX4 register-check pattern, imu_registers.md / style_notes.md §4).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "drivers/imu/register_config.hpp"
#include "drivers/imu/timebase.hpp"
#include "hal/register_bus.hpp"

namespace hips::drivers::imu {

/// What identifies a chip and how it is reset.
struct ChipIdentity {
  const char* name;
  uint8_t whoami_reg;
  uint8_t whoami_value;
  uint8_t reset_reg;
  uint8_t reset_bit;         ///< self-clearing software-reset bit in reset_reg
  int64_t reset_timeout_ns;  ///< give up when the bit is still set after this long
  int64_t boot_delay_ns;     ///< wait before the very first access after power-up
  uint8_t boot_bit = 0;  ///< self-clearing reboot bit in reset_reg, set after the reset (0: none)
  int64_t boot_wait_ns = 0;  ///< wait at least this long after setting boot_bit
};

class ChipDriver {
 public:
  ChipDriver(const ChipDriver&) = delete;
  ChipDriver& operator=(const ChipDriver&) = delete;
  virtual ~ChipDriver() = default;

  /// Runs the state machine to kRunning or kFailed: WHO_AM_I, quiesce (what the chip needs done
  /// before a reset), software reset (polled every 1 ms up to reset_timeout_ns), reboot (boot_bit,
  /// at least boot_wait_ns, same timeout), configuration table, read-back, drain of stale data.
  /// Blocks at most boot_delay (first call only) + 2 reset timeouts. Returns kOk, kNotFound
  /// (WHO_AM_I), kTimeout (reset), kIoError (bus) or kBadValue (read-back).
  [[nodiscard]] Status init();

  /// One non-blocking step of the state machine (for a loop that must not block). Returns the
  /// failure status when the step failed, kOk otherwise; see state().
  [[nodiscard]] Status step();

  /// Reads the next configured register (round robin) and compares it with the table. On a
  /// mismatch (the chip reset itself: brown-out, ESD) counts it and re-initialises at once.
  /// kOk: register as configured; kBadValue: mismatch found (state() tells whether the reinit
  /// succeeded); kIoError: the check read failed; kNotReady: driver not running.
  [[nodiscard]] Status check_next_register();

  /// Requests a full re-initialisation at the next init()/step().
  void request_reset() { state_ = DriverState::kReset; }

  DriverState state() const { return state_; }
  bool running() const { return state_ == DriverState::kRunning; }
  Status last_error() const { return last_error_; }
  const DriverHealth& health() const { return health_; }
  const ConfigTable& config_table() const { return table_; }
  const char* name() const { return id_.name; }

  /// Read errors in a row after which the driver goes back to kReset.
  static constexpr uint32_t kMaxConsecutiveErrors = 5;

 protected:
  ChipDriver(hal::RegisterBus& bus, Timebase& tb, const ChipIdentity& id, const ConfigTable& table);

  /// A counted read for the data path: errors are counted, kMaxConsecutiveErrors in a row send
  /// the driver back to kReset.
  [[nodiscard]] Status read_data(uint8_t reg, uint8_t* data, std::size_t len);
  void note_good_read() { health_.consecutive_errors = 0; }

  /// Called once the table is written and verified: read the outputs once so a latched interrupt
  /// re-arms and no stale sample is returned.
  [[nodiscard]] virtual Status drain() = 0;
  /// Called after WHO_AM_I, before the software reset: bring the chip to a state in which a reset
  /// is safe (the LSM6DSOX: no interrupt pin asserted). Default: nothing.
  [[nodiscard]] virtual Status quiesce() { return Status::kOk; }

  hal::RegisterBus& bus_;
  Timebase& tb_;
  DriverHealth health_;

 private:
  Status fail(Status s);
  Status start_reset();
  Status wait_self_clearing(uint8_t bit, int64_t min_wait_ns, DriverState next);

  ChipIdentity id_;
  ConfigTable table_;
  DriverState state_ = DriverState::kUninit;
  Status last_error_ = Status::kNotReady;
  int64_t reset_started_ns_ = 0;
  std::size_t check_index_ = 0;
  bool booted_ = false;
  bool ever_running_ = false;
};

}  // namespace hips::drivers::imu
