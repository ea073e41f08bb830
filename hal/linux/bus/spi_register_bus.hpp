// RegisterBus over Linux spidev (/dev/spidevB.C) with SPI_IOC_MESSAGE: the command byte and the
// data are two transfers of one message, chip select held low across both (cs_change = 0).
#pragma once

#include <linux/spi/spidev.h>

#include <array>
#include <cstddef>
#include <cstdint>

#include "hal/linux/bus/unique_fd.hpp"
#include "hal/register_bus.hpp"

namespace hips::hal::linux_bus {

/// Largest register write in one message (command byte + data in a stack buffer).
inline constexpr std::size_t kSpiMaxWrite = 32;
/// Largest read; spidev's default bufsiz is 4096 bytes per message, the command byte included.
inline constexpr std::size_t kSpiMaxRead = 4095;

struct SpiSettings {
  uint8_t mode = 3;  ///< SPI_MODE_3 (CPOL=1, CPHA=1) for ST sensors
  /// ST's sensors of this family allow 10 MHz (LSM9DS1/LIS3DH tables; LSM6DSOX/LIS3MDL:
  /// datasheet: verify); 8 MHz leaves margin for the wiring.
  uint32_t speed_hz = 8'000'000;
  uint8_t bits_per_word = 8;
};

/// Builds the two transfers of a register read: [command byte out] then [len bytes in].
/// `cmd` receives the encoded command and must outlive the transfers. Unused fields are zero
/// (spidev rejects garbage in them). Pure: no I/O.
[[nodiscard]] Status build_spi_read(const AddressPolicy& policy, uint8_t reg, uint8_t* rx,
                                    std::size_t len, uint32_t speed_hz, uint8_t& cmd,
                                    std::array<spi_ioc_transfer, 2>& xfers);

/// Builds the single transfer of a register write: [command, data...] from `tx` (capacity tx_cap).
[[nodiscard]] Status build_spi_write(const AddressPolicy& policy, uint8_t reg, const uint8_t* data,
                                     std::size_t len, uint32_t speed_hz, uint8_t* tx,
                                     std::size_t tx_cap, spi_ioc_transfer& xfer);

class SpiRegisterBus final : public RegisterBus {
 public:
  /// The constructor does no I/O; call open() (or adopt()). ioctl_fn: nullptr = ::ioctl.
  SpiRegisterBus(const AddressPolicy& policy, const SpiSettings& settings = {},
                 IoctlFn ioctl_fn = nullptr);

  /// Opens the device (e.g. "/dev/spidev0.0") and sets mode, word size and clock once.
  [[nodiscard]] Status open(const char* path);
  void adopt(UniqueFd fd) { fd_ = std::move(fd); }
  bool is_open() const { return fd_.valid(); }

  [[nodiscard]] Status read(uint8_t reg, uint8_t* data, std::size_t len) override;
  [[nodiscard]] Status write(uint8_t reg, const uint8_t* data, std::size_t len) override;

  const BusStats& stats() const { return stats_; }

 private:
  AddressPolicy policy_;
  SpiSettings settings_;
  IoctlFn ioctl_;
  UniqueFd fd_;
  BusStats stats_;
};

}  // namespace hips::hal::linux_bus
