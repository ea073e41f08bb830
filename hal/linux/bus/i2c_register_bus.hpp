// RegisterBus over Linux i2c-dev (/dev/i2c-N) with I2C_RDWR: a register read is one combined
// transfer (write the sub-address, repeated START, read), so no other master can slip in between.
#pragma once

#include <linux/i2c.h>

#include <array>
#include <cstddef>
#include <cstdint>

#include "hal/linux/bus/unique_fd.hpp"
#include "hal/register_bus.hpp"

namespace hips::hal::linux_bus {

/// Largest register write in one message (sub-address byte + data live in a stack buffer).
inline constexpr std::size_t kI2cMaxWrite = 32;
/// Largest register read in one message (i2c_msg.len is 16 bits; the LSM6DSOX FIFO needs ~3 KB).
inline constexpr std::size_t kI2cMaxRead = 4096;

/// Builds the two messages of a register read: {addr, write, 1 byte: sub-address},
/// {addr, I2C_M_RD, len bytes into rx}. `subaddr` receives the encoded sub-address and must
/// outlive the messages (msgs[0].buf points at it). Pure: no I/O.
[[nodiscard]] Status build_i2c_read(uint16_t addr7, const AddressPolicy& policy, uint8_t reg,
                                    uint8_t* rx, std::size_t len, uint8_t& subaddr,
                                    std::array<i2c_msg, 2>& msgs);

/// Builds the single message of a register write: {addr, write, [sub-address, data...]} using
/// `tx` (capacity tx_cap) as the wire buffer. Pure: no I/O.
[[nodiscard]] Status build_i2c_write(uint16_t addr7, const AddressPolicy& policy, uint8_t reg,
                                     const uint8_t* data, std::size_t len, uint8_t* tx,
                                     std::size_t tx_cap, i2c_msg& msg);

class I2cRegisterBus final : public RegisterBus {
 public:
  /// addr7: 7-bit device address (0x6A, not ST's 8-bit 0xD5). ioctl_fn: nullptr = ::ioctl.
  /// The constructor does no I/O; call open() (or adopt()).
  I2cRegisterBus(uint16_t addr7, const AddressPolicy& policy, IoctlFn ioctl_fn = nullptr);

  /// Opens the adapter (e.g. "/dev/i2c-1") and checks it supports plain I2C transfers
  /// (I2C_FUNCS & I2C_FUNC_I2C; SMBus-only adapters reject I2C_RDWR). kNotFound if the file
  /// cannot be opened, kIoError if I2C_FUNCS fails, kInvalidArgument if I2C_RDWR is unsupported.
  [[nodiscard]] Status open(const char* path);
  /// Uses an already open descriptor (tests, or a descriptor shared by the caller).
  void adopt(UniqueFd fd) { fd_ = std::move(fd); }
  bool is_open() const { return fd_.valid(); }

  [[nodiscard]] Status read(uint8_t reg, uint8_t* data, std::size_t len) override;
  [[nodiscard]] Status write(uint8_t reg, const uint8_t* data, std::size_t len) override;

  const BusStats& stats() const { return stats_; }
  uint16_t address() const { return addr7_; }

 private:
  Status transfer(i2c_msg* msgs, uint32_t n);

  uint16_t addr7_;
  AddressPolicy policy_;
  IoctlFn ioctl_;
  UniqueFd fd_;
  BusStats stats_;
};

}  // namespace hips::hal::linux_bus
