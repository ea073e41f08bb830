// Register-mapped device access (I2C or SPI) as the drivers see it, plus the description of how a
// chip wants its register address encoded on the wire (AddressPolicy). The drivers only ever call
// RegisterBus::read/write with plain register numbers; the concrete bus applies the policy.
#pragma once

#include <cstddef>
#include <cstdint>

namespace hips::hal {

/// Result of every I/O call in the HAL and the drivers. Never thrown; always returned.
enum class Status : uint8_t {
  kOk,               ///< done
  kTimeout,          ///< nothing happened within the allowed time (no edge, reset bit stuck)
  kIoError,          ///< the transfer failed (NACK, ioctl error, short transfer)
  kNotFound,         ///< the device did not identify itself (WHO_AM_I mismatch, no such file)
  kBadValue,         ///< a register read back a value other than the one configured
  kInvalidArgument,  ///< the request cannot be expressed on this bus (length, address bits)
  kNotReady,         ///< the device or bus is not open / not initialised, or no new data
};

/// Stable text for logs ("ok", "timeout", ...).
constexpr const char* to_string(Status s) {
  switch (s) {
    case Status::kOk: return "ok";
    case Status::kTimeout: return "timeout";
    case Status::kIoError: return "io-error";
    case Status::kNotFound: return "not-found";
    case Status::kBadValue: return "bad-value";
    case Status::kInvalidArgument: return "invalid-argument";
    case Status::kNotReady: return "not-ready";
  }
  return "unknown";
}

/// One register-mapped device. `reg` is the chip's register number (datasheet address); `len`
/// consecutive registers are transferred starting there. Read-bit and auto-increment quirks are
/// the concrete bus's business (AddressPolicy), never the driver's.
class RegisterBus {
 public:
  virtual ~RegisterBus() = default;
  [[nodiscard]] virtual Status read(uint8_t reg, uint8_t* data, std::size_t len) = 0;
  [[nodiscard]] virtual Status write(uint8_t reg, const uint8_t* data, std::size_t len) = 0;
};

enum class BusKind : uint8_t { kI2c, kSpi };

/// How one chip encodes the register address byte on one bus (the first byte after the device
/// address on I2C, the command byte on SPI). Pure data, shared by the Linux buses and the
/// simulated buses so both apply the same rules.
struct AddressPolicy {
  uint8_t reg_mask = 0xFF;   ///< bits that carry the register number; others must be zero
  uint8_t read_bit = 0x00;   ///< OR'ed into the address byte of a read (SPI: 0x80)
  uint8_t multi_bit = 0x00;  ///< OR'ed when more than one register is transferred
  /// True when the chip increments the register pointer by its own configuration instead of an
  /// address bit (LSM6DSOX CTRL3_C.IF_INC, set at reset and kept by the driver's config table).
  bool autoinc_by_chip_config = false;
};

/// Encodes the address byte of a transfer of `len` registers from `reg`. Returns false (and leaves
/// `out` alone) when `reg` does not fit the policy's address bits or `len` is zero.
[[nodiscard]] constexpr bool encode_register_address(const AddressPolicy& p, uint8_t reg,
                                                     bool is_read, std::size_t len, uint8_t& out) {
  if (len == 0 || (reg & static_cast<uint8_t>(~p.reg_mask)) != 0) return false;
  uint8_t a = reg;
  if (is_read) a = static_cast<uint8_t>(a | p.read_bit);
  if (len > 1) a = static_cast<uint8_t>(a | p.multi_bit);
  out = a;
  return true;
}

/// The address quirks of the chips we drive (imu_registers.md sections 2-3, ST drivers).
namespace address_policy {
/// LSM6DSOX on I2C: plain 8-bit sub-address; auto-increment from CTRL3_C.IF_INC.
inline constexpr AddressPolicy kLsm6dsoxI2c{0xFF, 0x00, 0x00, true};
/// LSM6DSOX on SPI: bit7 = read, 7 address bits; auto-increment from CTRL3_C.IF_INC.
inline constexpr AddressPolicy kLsm6dsoxSpi{0x7F, 0x80, 0x00, true};
/// LIS3MDL on I2C: bit7 of the sub-address requests auto-increment (reads and writes).
inline constexpr AddressPolicy kLis3mdlI2c{0x7F, 0x00, 0x80, false};
/// LIS3MDL on SPI: bit7 = read, bit6 (MS) = auto-increment, 6 address bits.
inline constexpr AddressPolicy kLis3mdlSpi{0x3F, 0x80, 0x40, false};
}  // namespace address_policy

}  // namespace hips::hal
