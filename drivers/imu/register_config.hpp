// Pieces shared by the two drivers: the configuration table entry, the state machine states and
// the health counters, and the table write / read-back helpers.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "hal/register_bus.hpp"

namespace hips::drivers::imu {

using hal::Status;

/// One line of a driver's configuration table: the bits we own (mask) and their value. Bits
/// outside the mask keep the chip's value (read-modify-write) and are not checked.
struct RegSetting {
  uint8_t reg;
  uint8_t mask;
  uint8_t value;
};

/// Largest configuration table a driver may have.
inline constexpr std::size_t kMaxConfig = 16;

/// A driver's whole configuration: written in order at init, read back, re-checked at runtime.
struct ConfigTable {
  std::array<RegSetting, kMaxConfig> regs{};
  std::size_t n = 0;
  constexpr void add(uint8_t reg, uint8_t mask, uint8_t value) {
    if (n < kMaxConfig) regs[n++] = RegSetting{reg, mask, value};
  }
  /// The configured value of `reg` (the masked bits), or -1 when the table does not hold it.
  constexpr int value_of(uint8_t reg) const {
    for (std::size_t i = 0; i < n; ++i)
      if (regs[i].reg == reg) return regs[i].value;
    return -1;
  }
};

/// Driver life cycle: kReset -> kWaitReset -> (kWaitBoot) -> kConfigure -> kRunning; any failure
/// -> kFailed.
/// A mismatch found by the periodic check, or too many read errors in a row, goes back to kReset.
enum class DriverState : uint8_t {
  kUninit,
  kReset,
  kWaitReset,
  kWaitBoot,
  kConfigure,
  kRunning,
  kFailed
};

constexpr const char* to_string(DriverState s) {
  switch (s) {
    case DriverState::kUninit: return "uninit";
    case DriverState::kReset: return "reset";
    case DriverState::kWaitReset: return "wait-reset";
    case DriverState::kWaitBoot: return "wait-boot";
    case DriverState::kConfigure: return "configure";
    case DriverState::kRunning: return "running";
    case DriverState::kFailed: return "failed";
  }
  return "unknown";
}

/// Health counters of one chip (plain integers; logged at 1 Hz by the loop).
struct DriverHealth {
  uint32_t bus_errors = 0;           ///< failed register reads/writes, all causes
  uint32_t whoami_mismatches = 0;    ///< WHO_AM_I read a foreign value
  uint32_t reset_timeouts = 0;       ///< the software-reset bit did not clear in time
  uint32_t readback_mismatches = 0;  ///< init: a configured register read back wrong
  uint32_t check_mismatches = 0;     ///< runtime: the periodic check found a register changed
  uint32_t init_attempts = 0;        ///< init sequences started
  uint32_t init_failures = 0;        ///< init sequences that ended in kFailed
  uint32_t reinit_count = 0;         ///< successful inits after the first one
  uint32_t samples = 0;              ///< output bursts read successfully
  uint32_t not_ready = 0;            ///< reads that found no new data (status bits clear)
  uint32_t consecutive_errors = 0;   ///< read errors since the last good read
  uint8_t last_bad_reg = 0;          ///< register of the last read-back / check mismatch
  uint8_t last_bad_value = 0;        ///< value it read
};

/// Writes one table entry: a plain write when the mask covers the whole register, otherwise
/// read-modify-write. Does not read back.
[[nodiscard]] Status write_setting(hal::RegisterBus& bus, const RegSetting& s);

/// Reads one entry's register and compares the owned bits. kBadValue on mismatch (value in *got).
[[nodiscard]] Status verify_setting(hal::RegisterBus& bus, const RegSetting& s, uint8_t* got);

/// Writes every entry in order, then reads every entry back. Stops at the first failure; counts
/// into `health`. kIoError (bus), kBadValue (read-back mismatch).
[[nodiscard]] Status apply_config(hal::RegisterBus& bus, const RegSetting* table, std::size_t n,
                                  DriverHealth& health);

/// Little-endian signed 16-bit from two bytes (L at the lower address).
constexpr int16_t le16(const uint8_t* p) {
  return static_cast<int16_t>(static_cast<uint16_t>(p[0] | (p[1] << 8)));
}

/// Little-endian unsigned 32-bit from four bytes.
constexpr uint32_t le32(const uint8_t* p) {
  return static_cast<uint32_t>(p[0] | (p[1] << 8) | (p[2] << 16)) |
         (static_cast<uint32_t>(p[3]) << 24);
}

}  // namespace hips::drivers::imu
