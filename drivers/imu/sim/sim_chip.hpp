// Register-level simulated chips for tests and playback: a register file with reset values,
// the chip's own address-byte rules (read bit, auto-increment), and fault injection on any
// register access. SimBus puts an AddressPolicy in front, exactly as the Linux buses do, so a
// driver talks to a simulated chip through the same wire encoding as to a real one.
#pragma once

#include <array>
#include <bitset>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "drivers/imu/timebase.hpp"
#include "hal/data_ready.hpp"
#include "hal/register_bus.hpp"

namespace hips::drivers::imu::sim {

using hal::Status;

class SimRegisterChip {
 public:
  struct Access {
    bool write;
    uint8_t reg;
    uint8_t value;  ///< byte written, or byte returned
  };

  virtual ~SimRegisterChip() = default;

  /// The host reads `len` bytes after sending address byte `addr` (I2C: sub-address; SPI:
  /// command byte, whose bit7 the chip takes as the direction). kIoError when a fault is injected
  /// on any register the access touches (like a NACK / a dead bus).
  [[nodiscard]] Status wire_read(hal::BusKind kind, uint8_t addr, uint8_t* data, std::size_t len);
  /// The host writes `len` bytes after address byte `addr`.
  [[nodiscard]] Status wire_write(hal::BusKind kind, uint8_t addr, const uint8_t* data,
                                  std::size_t len);

  /// Direct register access for tests: no side effects, no faults, not logged.
  uint8_t peek(uint8_t reg) const { return regs_[reg]; }
  void poke(uint8_t reg, uint8_t value) { regs_[reg] = value; }

  // Fault injection.
  void fail_reads_of(uint8_t reg, bool on = true) { fail_read_[reg] = on; }
  void fail_writes_of(uint8_t reg, bool on = true) { fail_write_[reg] = on; }
  void fail_everything(bool on = true) { dead_ = on; }  ///< chip gone from the bus
  /// The register ignores writes and always reads `value` (a stuck bit / damaged chip).
  void stick(uint8_t reg, uint8_t value) {
    stuck_[reg] = true;
    stuck_value_[reg] = value;
  }
  void clear_faults();
  /// The chip leaves the bus (unplugged connector, broken wire): on I2C nothing acknowledges
  /// (kIoError); on SPI every transfer "succeeds" and each byte read is `miso` (0x00 with a
  /// pull-down, 0xFF with a pull-up), writes go nowhere. replug() undoes it.
  void unplug(uint8_t miso) {
    unplugged_ = true;
    miso_ = miso;
  }
  void replug() { unplugged_ = false; }
  /// Power off and on: every register back to reset, every latched mode (I3C-only) gone.
  void power_cycle();
  /// True while the chip ignores I2C/SPI (unplugged, or a mode only a power cycle leaves).
  bool deaf() const { return unplugged_ || deaf_until_power_cycle_; }
  /// Spontaneous reset to power-on defaults (brown-out, ESD): the configuration is lost.
  void reset_to_defaults();
  /// Spontaneous reset after `n` more register accesses (0 = cancel).
  void reset_after_accesses(uint32_t n) { reset_countdown_ = n; }

  /// Every register byte moved, in order (bounded: the oldest are dropped past kLogMax).
  const std::vector<Access>& log() const { return log_; }
  /// Logging on by default; off for long replays (and for allocation-free runs).
  void set_logging(bool on) { logging_ = on; }
  void clear_log() { log_.clear(); }
  /// Values written to `reg`, in order.
  std::vector<uint8_t> writes_to(uint8_t reg) const;

  uint32_t faults_hit() const { return faults_hit_; }
  /// Accesses whose direction bit contradicted the transfer (an SPI read sent without bit7 is a
  /// write on the wire: the chip stores the zeros clocked out during the data phase).
  uint32_t protocol_errors() const { return protocol_errors_; }
  uint32_t resets() const { return resets_; }

  static constexpr std::size_t kLogMax = 100000;

 protected:
  SimRegisterChip(const std::array<uint8_t, 256>& reset_values,
                  const std::array<uint8_t, 256>& writable_bits);

  /// Chip-specific address rules: from the address byte, the register and whether a multi-byte
  /// access increments. `spi_read` is set from bit7 for SPI.
  virtual void decode(hal::BusKind kind, uint8_t addr, uint8_t& reg, bool& autoinc,
                      bool& spi_read) const = 0;
  /// Register side effects. Defaults: store the writable bits / return the byte.
  virtual void on_write(uint8_t reg, uint8_t value);
  virtual uint8_t on_read(uint8_t reg) { return regs_[reg]; }
  virtual void on_reset() {}
  /// The register after `reg` in an auto-incremented burst (a chip may wrap, e.g. a FIFO port).
  virtual uint8_t next_register(uint8_t reg) const { return static_cast<uint8_t>(reg + 1); }
  /// Stops answering on I2C/SPI until power_cycle() (SPI reads then return `miso`).
  void go_deaf_until_power_cycle(uint8_t miso) {
    deaf_until_power_cycle_ = true;
    miso_ = miso;
  }

  std::array<uint8_t, 256> regs_{};
  const std::array<uint8_t, 256> reset_values_;
  const std::array<uint8_t, 256> writable_;

 private:
  bool touches_fault(uint8_t reg, bool autoinc, std::size_t len, bool write) const;
  /// A transfer to a deaf chip: NACK on I2C, `miso_` bytes on SPI.
  Status deaf_transfer(hal::BusKind kind, uint8_t* data, std::size_t len) const;
  void count_access();
  void record(bool write, uint8_t reg, uint8_t value);

  std::bitset<256> fail_read_, fail_write_, stuck_;
  std::array<uint8_t, 256> stuck_value_{};
  bool dead_ = false;
  bool unplugged_ = false;
  bool deaf_until_power_cycle_ = false;
  uint8_t miso_ = 0x00;
  bool logging_ = true;
  uint32_t reset_countdown_ = 0;
  uint32_t faults_hit_ = 0;
  uint32_t protocol_errors_ = 0;
  uint32_t resets_ = 0;
  std::vector<Access> log_;
};

class ManualTimebase;

/// RegisterBus onto a simulated chip through an AddressPolicy (the Linux buses' encoding).
class SimBus final : public hal::RegisterBus {
 public:
  SimBus(SimRegisterChip& chip, hal::BusKind kind, const hal::AddressPolicy& policy)
      : chip_(chip), kind_(kind), policy_(policy) {}
  /// Transfers take time on `clock`: ns_per_byte for every byte on the wire, address bytes
  /// included (I2C at 400 kHz: 22.5 us; SPI at 10 MHz: 0.8 us). Off by default.
  void set_wire_time(ManualTimebase* clock, int64_t ns_per_byte) {
    clock_ = clock;
    ns_per_byte_ = ns_per_byte;
  }
  [[nodiscard]] Status read(uint8_t reg, uint8_t* data, std::size_t len) override;
  [[nodiscard]] Status write(uint8_t reg, const uint8_t* data, std::size_t len) override;
  uint32_t transfers() const { return transfers_; }
  uint32_t errors() const { return errors_; }

 private:
  void spend_wire_time(std::size_t bytes);
  std::size_t address_bytes(bool is_read) const;

  SimRegisterChip& chip_;
  hal::BusKind kind_;
  hal::AddressPolicy policy_;
  ManualTimebase* clock_ = nullptr;
  int64_t ns_per_byte_ = 0;
  uint32_t transfers_ = 0;
  uint32_t errors_ = 0;
};

/// What goes on outside the host while it waits: a test's autonomous chip producing samples at
/// its ODR. run_until() may move the clock up to `t_ns`; with stop_at_edge it returns as soon as
/// an edge is pending on the line it feeds.
class WaitHook {
 public:
  virtual ~WaitHook() = default;
  virtual void run_until(int64_t t_ns, bool stop_at_edge) = 0;
};

/// A timebase that only moves when told to (sleep advances it). Playback and tests.
class ManualTimebase final : public Timebase {
 public:
  explicit ManualTimebase(int64_t start_ns = 0) : t_ns_(start_ns) {}
  int64_t now_ns() override { return t_ns_; }
  void sleep_ns(int64_t ns) override {
    if (ns <= 0) return;
    const int64_t until = t_ns_ + ns;
    if (hook_ != nullptr) hook_->run_until(until, false);
    if (t_ns_ < until) t_ns_ = until;
  }
  /// While sleeping, let `hook` run the world up to the wake-up time (nullptr: nothing happens).
  void set_sleep_hook(WaitHook* hook) { hook_ = hook; }
  void set_ns(int64_t t) { t_ns_ = t; }
  void advance_ns(int64_t d) { t_ns_ += d; }

 private:
  int64_t t_ns_;
  WaitHook* hook_ = nullptr;
};

/// A simulated data-ready GPIO: the chip pulses it, wait() returns the edges. A timeout advances
/// the (optional) manual timebase by the timeout, as a real wait would take that long.
class SimDataReadyLine final : public hal::DataReadyLine {
 public:
  explicit SimDataReadyLine(ManualTimebase* tb = nullptr) : tb_(tb) {}
  /// A rising edge at t_ns (ignored while disconnected).
  void pulse(int64_t t_ns);
  /// Broken wire / wrong pin: edges never arrive.
  void set_disconnected(bool d) { disconnected_ = d; }
  /// A wait that finds no edge lets `hook` run the chip up to the timeout first.
  void set_wait_hook(WaitHook* hook) { hook_ = hook; }
  hal::DataReadyEvent wait(int timeout_ms) override;
  std::size_t pending() const { return n_; }
  uint64_t extra_edges() const { return extra_; }
  uint64_t pulses() const { return pulses_; }

 private:
  static constexpr std::size_t kQueue = 64;
  ManualTimebase* tb_;
  WaitHook* hook_ = nullptr;
  std::array<int64_t, kQueue> q_{};
  std::size_t head_ = 0, n_ = 0;
  bool disconnected_ = false;
  uint64_t extra_ = 0, pulses_ = 0;
};

/// Rounds a value in LSB to int16 with saturation (what the chip's ADC output does at full scale).
int16_t to_counts(double lsb);

}  // namespace hips::drivers::imu::sim
