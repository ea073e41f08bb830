// DataReadyLine on a GPIO via libgpiod 1.6 (kernel GPIO character device, v1 ABI): rising-edge
// events with kernel timestamps. The .cpp is the only file of the project that includes <gpiod.h>,
// so a port to libgpiod 2.x touches one translation unit.
#pragma once

#include <cstdint>

#include "hal/data_ready.hpp"

struct gpiod_chip;
struct gpiod_line;

namespace hips::hal::linux_bus {

struct DataReadyStats {
  uint64_t edges = 0;        ///< rising edges returned to the caller
  uint64_t extra_edges = 0;  ///< edges drained together with a newer one (samples missed)
  uint64_t timeouts = 0;
  uint64_t errors = 0;
  int last_errno = 0;
};

class GpiodDataReady final : public DataReadyLine {
 public:
  GpiodDataReady() = default;  ///< no I/O; call open()
  ~GpiodDataReady() override;
  GpiodDataReady(const GpiodDataReady&) = delete;
  GpiodDataReady& operator=(const GpiodDataReady&) = delete;

  /// Requests rising-edge events on `offset` of `chip_name` ("gpiochip0" or a /dev path).
  /// kNotFound when the chip or line does not exist, kIoError when the request is refused
  /// (line busy, no permission: see last_errno()).
  [[nodiscard]] Status open(const char* chip_name, unsigned offset,
                            const char* consumer = "hips-imu-drdy");
  void close();
  bool is_open() const { return line_ != nullptr; }

  DataReadyEvent wait(int timeout_ms) override;

  const DataReadyStats& stats() const { return stats_; }

 private:
  gpiod_chip* chip_ = nullptr;
  gpiod_line* line_ = nullptr;
  DataReadyStats stats_;
};

}  // namespace hips::hal::linux_bus
