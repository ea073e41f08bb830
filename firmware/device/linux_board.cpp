// The unit's chips on Linux (board.hpp): i2c-dev or spidev buses, libgpiod data-ready lines,
// the tag reader on its serial or HID transport.
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>

#include "firmware/device/board.hpp"

#if HIPS_DEVICE_LINUX_BUS
#include "drivers/rfid/reader_factory.hpp"
#include "drivers/rfid/threaded_tag_reader.hpp"
#include "hal/linux/bus/i2c_register_bus.hpp"
#include "hal/linux/bus/spi_register_bus.hpp"
#include "hal/linux/serial/reader_stream.hpp"
#if HIPS_HAVE_GPIOD
#include "hal/linux/bus/gpiod_data_ready.hpp"
#endif
#endif

namespace hips::device {

#if HIPS_DEVICE_LINUX_BUS
namespace {

/// A data-ready line (`what` names its keys), or nullptr after a warning saying what the unit
/// does without it (`instead`): a line that cannot be opened degrades the unit, never stops it.
std::unique_ptr<hal::DataReadyLine> open_data_ready(const char* what, const std::string& chip,
                                                    int line, const char* consumer,
                                                    const char* instead) {
  if (line < 0) return nullptr;
#if HIPS_HAVE_GPIOD
  auto g = std::make_unique<hal::linux_bus::GpiodDataReady>();
  const hal::Status s = g->open(chip.c_str(), static_cast<unsigned>(line), consumer);
  if (s == hal::Status::kOk) return g;
  std::fprintf(stderr, "hips run: warning: %s: %s line %d: cannot open (%s: %s), %s\n", what,
               chip.c_str(), line, hal::to_string(s), std::strerror(g->stats().last_errno),
               instead);
#else
  (void)consumer;
  std::fprintf(stderr, "hips run: warning: %s: %s line %d: built without libgpiod, %s\n", what,
               chip.c_str(), line, instead);
#endif
  return nullptr;
}

/// One chip's bus: i2c-dev at its address, or its own spidev node. nullptr with *err naming the
/// device when it cannot be opened.
std::unique_ptr<hal::RegisterBus> open_chip_bus(const DeviceConfig& dc, bool mag,
                                                std::string* err) {
  using namespace hal::linux_bus;
  const std::string& dev = mag ? dc.mag_device : dc.imu_device;
  const bool spi = dc.imu_bus == "spi";
  hal::Status s = hal::Status::kNotReady;
  std::unique_ptr<hal::RegisterBus> bus;
  if (!spi) {
    const auto addr = static_cast<uint16_t>(mag ? dc.mag_address : dc.imu_address);
    auto b = std::make_unique<I2cRegisterBus>(
        addr, mag ? hal::address_policy::kLis3mdlI2c : hal::address_policy::kLsm6dsoxI2c);
    s = b->open(dev.c_str());
    bus = std::move(b);
  } else {
    SpiSettings ss;
    ss.speed_hz = static_cast<uint32_t>(dc.imu_spi_hz);
    auto b = std::make_unique<SpiRegisterBus>(
        mag ? hal::address_policy::kLis3mdlSpi : hal::address_policy::kLsm6dsoxSpi, ss);
    s = b->open(dev.c_str());
    bus = std::move(b);
  }
  if (s == hal::Status::kOk) return bus;
  *err = dev + ": cannot open " + (mag ? "the magnetometer" : "the IMU") +
         (spi ? " SPI device" : " bus");
  return nullptr;
}

class LinuxBoard final : public Board {
 public:
  /// Opens the lines (a warning each when one fails), then the buses (false with *err when one
  /// fails: the unit cannot run without them).
  bool open(const DeviceConfig& dc, std::string* err) {
    drdy_ = open_data_ready("imu.drdy", dc.drdy_chip, dc.drdy_line, "hips-imu-drdy",
                            "polling the FIFO instead");
    if (dc.mag_enabled)
      mag_drdy_ = open_data_ready("mag.drdy", dc.mag_drdy_chip, dc.mag_drdy_line, "hips-mag-drdy",
                                  "magnetometer samples stamped at read time");
    lsm_bus_ = open_chip_bus(dc, false, err);
    if (!lsm_bus_) return false;
    if (!dc.mag_enabled) return true;
    lis_bus_ = open_chip_bus(dc, true, err);
    return lis_bus_ != nullptr;
  }
  hal::RegisterBus& imu_bus() override { return *lsm_bus_; }
  hal::RegisterBus* mag_bus() override { return lis_bus_.get(); }
  hal::DataReadyLine* imu_data_ready() override { return drdy_.get(); }
  hal::DataReadyLine* mag_data_ready() override { return mag_drdy_.get(); }
  drivers::imu::Timebase& clock() override { return clock_; }
  bool open_reader(const DeviceConfig& dc, bool, std::string* err) override {
    if (!dc.reader_enabled) return true;
    auto clock_us = [this] { return clock_.now_ns() / 1000; };
    auto stream =
        hal::make_reader_stream(dc.reader.protocol, dc.reader_device, dc.reader_baud, *err);
    if (!stream) return false;
    auto inner = drivers::rfid::make_tag_reader(dc.reader, std::move(stream), clock_us, *err);
    if (!inner) return false;
    reader_ = std::make_unique<drivers::rfid::ThreadedTagReader>(std::move(inner), clock_us);
    reader_->start();
    return true;
  }
  drivers::rfid::TagReader* tag_reader() override { return reader_.get(); }
  void stop_reader() override {
    if (reader_) reader_->stop();
  }
  std::string description(const DeviceConfig& dc) const override {
    return ", LSM6DSOX + LIS3MDL on " + dc.imu_device;
  }

 private:
  std::unique_ptr<hal::RegisterBus> lsm_bus_, lis_bus_;
  std::unique_ptr<hal::DataReadyLine> drdy_, mag_drdy_;
  drivers::imu::SystemTimebase clock_;
  std::unique_ptr<drivers::rfid::ThreadedTagReader> reader_;
};

}  // namespace

std::unique_ptr<Board> open_linux_board(const DeviceConfig& dc, std::string* err) {
  auto board = std::make_unique<LinuxBoard>();
  if (!board->open(dc, err)) return nullptr;
  return board;
}

#else

std::unique_ptr<Board> open_linux_board(const DeviceConfig&, std::string* err) {
  *err = "this build has no Linux bus support (HIPS_WITH_LINUX_HAL=OFF): use --simulate";
  return nullptr;
}

#endif

}  // namespace hips::device
