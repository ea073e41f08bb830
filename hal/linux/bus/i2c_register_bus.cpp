#include "hal/linux/bus/i2c_register_bus.hpp"

#include <fcntl.h>
#include <linux/i2c-dev.h>
#include <sys/ioctl.h>

#include <cerrno>
#include <cstring>

namespace hips::hal::linux_bus {
namespace {

int sys_ioctl(int fd, unsigned long request, void* arg) { return ::ioctl(fd, request, arg); }

}  // namespace

Status build_i2c_read(uint16_t addr7, const AddressPolicy& policy, uint8_t reg, uint8_t* rx,
                      std::size_t len, uint8_t& subaddr, std::array<i2c_msg, 2>& msgs) {
  if (addr7 > 0x7F || rx == nullptr || len > kI2cMaxRead) return Status::kInvalidArgument;
  // On I2C the R/W direction travels in the address byte, so the policy's read bit is for SPI
  // only; an I2C policy has read_bit == 0.
  if (!encode_register_address(policy, reg, true, len, subaddr)) return Status::kInvalidArgument;
  msgs[0] = i2c_msg{addr7, 0, 1, &subaddr};
  msgs[1] = i2c_msg{addr7, I2C_M_RD, static_cast<uint16_t>(len), rx};
  return Status::kOk;
}

Status build_i2c_write(uint16_t addr7, const AddressPolicy& policy, uint8_t reg,
                       const uint8_t* data, std::size_t len, uint8_t* tx, std::size_t tx_cap,
                       i2c_msg& msg) {
  if (addr7 > 0x7F || data == nullptr || tx == nullptr || len + 1 > tx_cap)
    return Status::kInvalidArgument;
  uint8_t subaddr = 0;
  if (!encode_register_address(policy, reg, false, len, subaddr)) return Status::kInvalidArgument;
  tx[0] = subaddr;
  std::memcpy(tx + 1, data, len);
  msg = i2c_msg{addr7, 0, static_cast<uint16_t>(len + 1), tx};
  return Status::kOk;
}

I2cRegisterBus::I2cRegisterBus(uint16_t addr7, const AddressPolicy& policy, IoctlFn ioctl_fn)
    : addr7_(addr7), policy_(policy), ioctl_(ioctl_fn != nullptr ? ioctl_fn : &sys_ioctl) {}

Status I2cRegisterBus::open(const char* path) {
  UniqueFd fd(::open(path, O_RDWR | O_CLOEXEC));
  if (!fd.valid()) {
    stats_.last_errno = errno;
    return Status::kNotFound;
  }
  unsigned long funcs = 0;
  if (ioctl_(fd.get(), I2C_FUNCS, &funcs) < 0) {
    stats_.last_errno = errno;
    return Status::kIoError;
  }
  if ((funcs & I2C_FUNC_I2C) == 0) return Status::kInvalidArgument;
  fd_ = std::move(fd);
  return Status::kOk;
}

Status I2cRegisterBus::transfer(i2c_msg* msgs, uint32_t n) {
  i2c_rdwr_ioctl_data xfer{msgs, n};
  // I2C_RDWR returns the number of messages transferred.
  const int r = ioctl_(fd_.get(), I2C_RDWR, &xfer);
  if (r != static_cast<int>(n)) {
    ++stats_.errors;
    stats_.last_errno = r < 0 ? errno : EIO;
    return Status::kIoError;
  }
  ++stats_.transfers;
  return Status::kOk;
}

Status I2cRegisterBus::read(uint8_t reg, uint8_t* data, std::size_t len) {
  if (!fd_.valid()) {
    ++stats_.rejected;
    return Status::kNotReady;
  }
  std::array<i2c_msg, 2> msgs{};
  uint8_t subaddr = 0;
  const Status s = build_i2c_read(addr7_, policy_, reg, data, len, subaddr, msgs);
  if (s != Status::kOk) {
    ++stats_.rejected;
    return s;
  }
  return transfer(msgs.data(), 2);
}

Status I2cRegisterBus::write(uint8_t reg, const uint8_t* data, std::size_t len) {
  if (!fd_.valid()) {
    ++stats_.rejected;
    return Status::kNotReady;
  }
  std::array<uint8_t, kI2cMaxWrite + 1> tx{};
  i2c_msg msg{};
  const Status s = build_i2c_write(addr7_, policy_, reg, data, len, tx.data(), tx.size(), msg);
  if (s != Status::kOk) {
    ++stats_.rejected;
    return s;
  }
  return transfer(&msg, 1);
}

}  // namespace hips::hal::linux_bus
