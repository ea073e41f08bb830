#include "drivers/imu/sim/sim_chip.hpp"

#include <cmath>

namespace hips::drivers::imu::sim {

SimRegisterChip::SimRegisterChip(const std::array<uint8_t, 256>& reset_values,
                                 const std::array<uint8_t, 256>& writable_bits)
    : regs_(reset_values), reset_values_(reset_values), writable_(writable_bits) {}

void SimRegisterChip::clear_faults() {
  fail_read_.reset();
  fail_write_.reset();
  stuck_.reset();
  dead_ = false;
  reset_countdown_ = 0;
}

void SimRegisterChip::power_cycle() {
  unplugged_ = false;
  deaf_until_power_cycle_ = false;
  reset_to_defaults();
}

Status SimRegisterChip::deaf_transfer(hal::BusKind kind, uint8_t* data, std::size_t len) const {
  if (kind == hal::BusKind::kI2c) return Status::kIoError;  // no ACK to the address byte
  for (std::size_t i = 0; data != nullptr && i < len; ++i) data[i] = miso_;
  return Status::kOk;
}

void SimRegisterChip::reset_to_defaults() {
  regs_ = reset_values_;
  ++resets_;
  on_reset();
}

std::vector<uint8_t> SimRegisterChip::writes_to(uint8_t reg) const {
  std::vector<uint8_t> v;
  for (const Access& a : log_)
    if (a.write && a.reg == reg) v.push_back(a.value);
  return v;
}

void SimRegisterChip::on_write(uint8_t reg, uint8_t value) {
  regs_[reg] = static_cast<uint8_t>((regs_[reg] & ~writable_[reg]) | (value & writable_[reg]));
}

bool SimRegisterChip::touches_fault(uint8_t reg, bool autoinc, std::size_t len, bool write) const {
  if (dead_) return true;
  const std::bitset<256>& f = write ? fail_write_ : fail_read_;
  if (f.none()) return false;
  const std::size_t n = autoinc ? len : 1;
  uint8_t r = reg;
  for (std::size_t i = 0; i < n; ++i, r = next_register(r))
    if (f[r]) return true;
  return false;
}

void SimRegisterChip::count_access() {
  if (reset_countdown_ > 0 && --reset_countdown_ == 0) reset_to_defaults();
}

void SimRegisterChip::record(bool write, uint8_t reg, uint8_t value) {
  if (!logging_) return;
  if (log_.size() >= kLogMax) log_.erase(log_.begin(), log_.begin() + kLogMax / 2);
  log_.push_back(Access{write, reg, value});
}

Status SimRegisterChip::wire_read(hal::BusKind kind, uint8_t addr, uint8_t* data, std::size_t len) {
  uint8_t reg = 0;
  bool autoinc = false, spi_read = true;
  decode(kind, addr, reg, autoinc, spi_read);
  if (deaf()) return deaf_transfer(kind, data, len);
  if (kind == hal::BusKind::kSpi && !spi_read) {
    // The chip sees a write: MOSI carries zeros during the data phase; MISO stays low.
    ++protocol_errors_;
    for (std::size_t i = 0; i < len; ++i) data[i] = 0;
    const std::vector<uint8_t> zeros(len, 0);
    return wire_write(kind, static_cast<uint8_t>(addr & 0x7F), zeros.data(), len);
  }
  if (touches_fault(reg, autoinc, len, false)) {
    ++faults_hit_;
    return Status::kIoError;
  }
  uint8_t r = reg;
  for (std::size_t i = 0; i < len; ++i) {
    data[i] = stuck_[r] ? stuck_value_[r] : on_read(r);
    record(false, r, data[i]);
    if (autoinc) r = next_register(r);
  }
  count_access();
  return Status::kOk;
}

Status SimRegisterChip::wire_write(hal::BusKind kind, uint8_t addr, const uint8_t* data,
                                   std::size_t len) {
  uint8_t reg = 0;
  bool autoinc = false, spi_read = false;
  decode(kind, addr, reg, autoinc, spi_read);
  if (deaf()) return deaf_transfer(kind, nullptr, 0);
  if (kind == hal::BusKind::kSpi && spi_read) {
    // A write sent with the read bit: the chip drives MISO and ignores MOSI.
    ++protocol_errors_;
    return Status::kOk;
  }
  if (touches_fault(reg, autoinc, len, true)) {
    ++faults_hit_;
    return Status::kIoError;
  }
  uint8_t r = reg;
  for (std::size_t i = 0; i < len; ++i) {
    record(true, r, data[i]);
    if (!stuck_[r]) on_write(r, data[i]);
    if (autoinc) r = next_register(r);
  }
  count_access();
  return Status::kOk;
}

void SimBus::spend_wire_time(std::size_t bytes) {
  if (clock_ != nullptr) clock_->advance_ns(static_cast<int64_t>(bytes) * ns_per_byte_);
}

std::size_t SimBus::address_bytes(bool is_read) const {
  // I2C: device address, register, (repeated start + address for a read); SPI: command byte.
  if (kind_ == hal::BusKind::kSpi) return 1;
  return is_read ? 3 : 2;
}

Status SimBus::read(uint8_t reg, uint8_t* data, std::size_t len) {
  uint8_t a = 0;
  if (data == nullptr || !hal::encode_register_address(policy_, reg, true, len, a))
    return Status::kInvalidArgument;
  // The chip answers once the address phase is over; the data phase follows.
  spend_wire_time(address_bytes(true));
  const Status s = chip_.wire_read(kind_, a, data, len);
  spend_wire_time(len);
  if (s == Status::kOk) {
    ++transfers_;
  } else {
    ++errors_;
  }
  return s;
}

Status SimBus::write(uint8_t reg, const uint8_t* data, std::size_t len) {
  uint8_t a = 0;
  if (data == nullptr || !hal::encode_register_address(policy_, reg, false, len, a))
    return Status::kInvalidArgument;
  spend_wire_time(address_bytes(false) + len);
  const Status s = chip_.wire_write(kind_, a, data, len);
  if (s == Status::kOk) {
    ++transfers_;
  } else {
    ++errors_;
  }
  return s;
}

void SimDataReadyLine::pulse(int64_t t_ns) {
  if (disconnected_) return;
  ++pulses_;
  if (n_ == kQueue) {  // kernel queue full: the oldest edge is lost
    head_ = (head_ + 1) % kQueue;
    --n_;
    ++extra_;
  }
  q_[(head_ + n_) % kQueue] = t_ns;
  ++n_;
}

hal::DataReadyEvent SimDataReadyLine::wait(int timeout_ms) {
  if (n_ == 0 && tb_ != nullptr && timeout_ms > 0) {
    const int64_t until = tb_->now_ns() + static_cast<int64_t>(timeout_ms) * 1000000;
    if (hook_ != nullptr) hook_->run_until(until, true);
    if (n_ == 0 && tb_->now_ns() < until) tb_->set_ns(until);
  }
  if (n_ == 0) return {Status::kTimeout, 0};
  // Same policy as GpiodDataReady: drain, return the newest, count the rest.
  const int64_t t = q_[(head_ + n_ - 1) % kQueue];
  extra_ += n_ - 1;
  n_ = 0;
  head_ = 0;
  if (tb_ != nullptr && tb_->now_ns() < t) tb_->set_ns(t);
  return {Status::kOk, t};
}

int16_t to_counts(double lsb) {
  const double r = std::nearbyint(lsb);
  if (!(r > -32768.0)) return INT16_MIN;  // also NaN
  if (r > 32767.0) return INT16_MAX;
  return static_cast<int16_t>(r);
}

}  // namespace hips::drivers::imu::sim
