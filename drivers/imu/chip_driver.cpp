#include "drivers/imu/chip_driver.hpp"

namespace hips::drivers::imu {
namespace {
constexpr int64_t kResetPollNs = 1'000'000;  // 1 ms between reads of the reset bit
}

ChipDriver::ChipDriver(hal::RegisterBus& bus, Timebase& tb, const ChipIdentity& id,
                       const ConfigTable& table)
    : bus_(bus), tb_(tb), id_(id), table_(table) {}

Status ChipDriver::fail(Status s) {
  state_ = DriverState::kFailed;
  last_error_ = s;
  ++health_.init_failures;
  return s;
}

Status ChipDriver::init() {
  if (!booted_) {
    tb_.sleep_ns(id_.boot_delay_ns);
    booted_ = true;
  }
  state_ = DriverState::kReset;
  // Each step either advances or (in kWaitReset) polls; the reset timeout bounds the loop.
  while (state_ != DriverState::kRunning && state_ != DriverState::kFailed) {
    const DriverState before = state_;
    const Status s = step();
    if (s != Status::kOk) return s;
    const bool waiting = state_ == DriverState::kWaitReset || state_ == DriverState::kWaitBoot;
    if (waiting && state_ == before) tb_.sleep_ns(kResetPollNs);
  }
  return state_ == DriverState::kRunning ? Status::kOk : last_error_;
}

Status ChipDriver::step() {
  switch (state_) {
    case DriverState::kUninit:
    case DriverState::kFailed:
    case DriverState::kReset: return start_reset();
    case DriverState::kWaitReset:
      return wait_self_clearing(
          id_.reset_bit, 0, id_.boot_bit != 0 ? DriverState::kWaitBoot : DriverState::kConfigure);
    case DriverState::kWaitBoot:
      return wait_self_clearing(id_.boot_bit, id_.boot_wait_ns, DriverState::kConfigure);
    case DriverState::kConfigure: {
      Status s = apply_config(bus_, table_.regs.data(), table_.n, health_);
      if (s != Status::kOk) return fail(s);
      s = drain();
      if (s != Status::kOk) {
        ++health_.bus_errors;
        return fail(s);
      }
      state_ = DriverState::kRunning;
      last_error_ = Status::kOk;
      health_.consecutive_errors = 0;
      check_index_ = 0;
      if (ever_running_) ++health_.reinit_count;
      ever_running_ = true;
      return Status::kOk;
    }
    case DriverState::kRunning: return Status::kOk;
  }
  return Status::kOk;
}

Status ChipDriver::start_reset() {
  ++health_.init_attempts;
  uint8_t who = 0;
  Status s = bus_.read(id_.whoami_reg, &who, 1);
  if (s != Status::kOk) {
    ++health_.bus_errors;
    return fail(s);
  }
  if (who != id_.whoami_value) {
    ++health_.whoami_mismatches;
    health_.last_bad_reg = id_.whoami_reg;
    health_.last_bad_value = who;
    return fail(Status::kNotFound);
  }
  s = quiesce();
  if (s == Status::kOk)
    s = write_setting(bus_, RegSetting{id_.reset_reg, id_.reset_bit, id_.reset_bit});
  if (s != Status::kOk) {
    ++health_.bus_errors;
    return fail(s);
  }
  reset_started_ns_ = tb_.now_ns();
  state_ = DriverState::kWaitReset;
  return Status::kOk;
}

Status ChipDriver::wait_self_clearing(uint8_t bit, int64_t min_wait_ns, DriverState next) {
  uint8_t v = 0;
  Status s = bus_.read(id_.reset_reg, &v, 1);
  if (s != Status::kOk) {
    ++health_.bus_errors;
    return fail(s);
  }
  const int64_t waited = tb_.now_ns() - reset_started_ns_;
  if ((v & bit) == 0 && waited >= min_wait_ns) {
    if (next == DriverState::kWaitBoot) {
      // The reset is done: reload the trimming values (the part's documented reset sequence).
      s = write_setting(bus_, RegSetting{id_.reset_reg, id_.boot_bit, id_.boot_bit});
      if (s != Status::kOk) {
        ++health_.bus_errors;
        return fail(s);
      }
      reset_started_ns_ = tb_.now_ns();
    }
    state_ = next;
  } else if (waited > id_.reset_timeout_ns + min_wait_ns) {
    ++health_.reset_timeouts;
    return fail(Status::kTimeout);
  }
  return Status::kOk;
}

Status ChipDriver::check_next_register() {
  if (state_ != DriverState::kRunning || table_.n == 0) return Status::kNotReady;
  const RegSetting& s = table_.regs[check_index_];
  check_index_ = (check_index_ + 1) % table_.n;
  uint8_t got = 0;
  const Status r = verify_setting(bus_, s, &got);
  if (r == Status::kOk) return r;
  if (r != Status::kBadValue) {
    ++health_.bus_errors;
    return r;
  }
  ++health_.check_mismatches;
  health_.last_bad_reg = s.reg;
  health_.last_bad_value = got;
  // The chip lost its configuration (it reset itself): a full reset + configure brings it back to
  // a known state rather than patching the one register we happened to look at.
  const Status again = init();
  (void)again;  // outcome visible in state() / health()
  return Status::kBadValue;
}

Status ChipDriver::read_data(uint8_t reg, uint8_t* data, std::size_t len) {
  const Status s = bus_.read(reg, data, len);
  if (s == Status::kOk) return s;
  ++health_.bus_errors;
  if (++health_.consecutive_errors >= kMaxConsecutiveErrors) state_ = DriverState::kReset;
  return s;
}

}  // namespace hips::drivers::imu
