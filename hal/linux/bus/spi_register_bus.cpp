#include "hal/linux/bus/spi_register_bus.hpp"

#include <fcntl.h>
#include <sys/ioctl.h>

#include <cerrno>
#include <cstring>

namespace hips::hal::linux_bus {
namespace {

int sys_ioctl(int fd, unsigned long request, void* arg) { return ::ioctl(fd, request, arg); }

uint64_t user_ptr(const void* p) { return static_cast<uint64_t>(reinterpret_cast<uintptr_t>(p)); }

}  // namespace

Status build_spi_read(const AddressPolicy& policy, uint8_t reg, uint8_t* rx, std::size_t len,
                      uint32_t speed_hz, uint8_t& cmd, std::array<spi_ioc_transfer, 2>& xfers) {
  if (rx == nullptr || len > kSpiMaxRead) return Status::kInvalidArgument;
  if (!encode_register_address(policy, reg, true, len, cmd)) return Status::kInvalidArgument;
  std::memset(xfers.data(), 0, sizeof(spi_ioc_transfer) * xfers.size());
  xfers[0].tx_buf = user_ptr(&cmd);
  xfers[0].len = 1;
  xfers[0].speed_hz = speed_hz;
  xfers[0].bits_per_word = 8;
  // tx_buf = 0: spidev clocks out zeros while reading.
  xfers[1].rx_buf = user_ptr(rx);
  xfers[1].len = static_cast<uint32_t>(len);
  xfers[1].speed_hz = speed_hz;
  xfers[1].bits_per_word = 8;
  return Status::kOk;
}

Status build_spi_write(const AddressPolicy& policy, uint8_t reg, const uint8_t* data,
                       std::size_t len, uint32_t speed_hz, uint8_t* tx, std::size_t tx_cap,
                       spi_ioc_transfer& xfer) {
  if (data == nullptr || tx == nullptr || len + 1 > tx_cap) return Status::kInvalidArgument;
  uint8_t cmd = 0;
  if (!encode_register_address(policy, reg, false, len, cmd)) return Status::kInvalidArgument;
  tx[0] = cmd;
  std::memcpy(tx + 1, data, len);
  std::memset(&xfer, 0, sizeof xfer);
  xfer.tx_buf = user_ptr(tx);
  xfer.len = static_cast<uint32_t>(len + 1);
  xfer.speed_hz = speed_hz;
  xfer.bits_per_word = 8;
  return Status::kOk;
}

SpiRegisterBus::SpiRegisterBus(const AddressPolicy& policy, const SpiSettings& settings,
                               IoctlFn ioctl_fn)
    : policy_(policy), settings_(settings), ioctl_(ioctl_fn != nullptr ? ioctl_fn : &sys_ioctl) {}

Status SpiRegisterBus::open(const char* path) {
  UniqueFd fd(::open(path, O_RDWR | O_CLOEXEC));
  if (!fd.valid()) {
    stats_.last_errno = errno;
    return Status::kNotFound;
  }
  // The mode is set once here, not per transfer.
  uint8_t mode = settings_.mode;
  uint8_t bits = settings_.bits_per_word;
  uint32_t hz = settings_.speed_hz;
  if (ioctl_(fd.get(), SPI_IOC_WR_MODE, &mode) < 0 ||
      ioctl_(fd.get(), SPI_IOC_WR_BITS_PER_WORD, &bits) < 0 ||
      ioctl_(fd.get(), SPI_IOC_WR_MAX_SPEED_HZ, &hz) < 0) {
    stats_.last_errno = errno;
    return Status::kIoError;
  }
  fd_ = std::move(fd);
  return Status::kOk;
}

Status SpiRegisterBus::read(uint8_t reg, uint8_t* data, std::size_t len) {
  if (!fd_.valid()) {
    ++stats_.rejected;
    return Status::kNotReady;
  }
  std::array<spi_ioc_transfer, 2> xfers{};
  uint8_t cmd = 0;
  const Status s = build_spi_read(policy_, reg, data, len, settings_.speed_hz, cmd, xfers);
  if (s != Status::kOk) {
    ++stats_.rejected;
    return s;
  }
  // SPI_IOC_MESSAGE returns the number of bytes clocked.
  const int r = ioctl_(fd_.get(), SPI_IOC_MESSAGE(2), xfers.data());
  if (r != static_cast<int>(len + 1)) {
    ++stats_.errors;
    stats_.last_errno = r < 0 ? errno : EIO;
    return Status::kIoError;
  }
  ++stats_.transfers;
  return Status::kOk;
}

Status SpiRegisterBus::write(uint8_t reg, const uint8_t* data, std::size_t len) {
  if (!fd_.valid()) {
    ++stats_.rejected;
    return Status::kNotReady;
  }
  std::array<uint8_t, kSpiMaxWrite + 1> tx{};
  spi_ioc_transfer xfer{};
  const Status s =
      build_spi_write(policy_, reg, data, len, settings_.speed_hz, tx.data(), tx.size(), xfer);
  if (s != Status::kOk) {
    ++stats_.rejected;
    return s;
  }
  const int r = ioctl_(fd_.get(), SPI_IOC_MESSAGE(1), &xfer);
  if (r != static_cast<int>(len + 1)) {
    ++stats_.errors;
    stats_.last_errno = r < 0 ? errno : EIO;
    return Status::kIoError;
  }
  ++stats_.transfers;
  return Status::kOk;
}

}  // namespace hips::hal::linux_bus
