// A data-ready interrupt line (a GPIO wired to the IMU's INT1), as the drivers' loop sees it.
#pragma once

#include <cstdint>

#include "hal/register_bus.hpp"

namespace hips::hal {

/// Outcome of one wait. On kOk, t_ns is the CLOCK_MONOTONIC time of the (newest) rising edge as
/// captured by the kernel, not the time the wait returned. On kTimeout / kIoError t_ns is 0.
struct DataReadyEvent {
  Status status = Status::kTimeout;
  int64_t t_ns = 0;
};

class DataReadyLine {
 public:
  virtual ~DataReadyLine() = default;
  /// Waits up to timeout_ms (0 = just look) for a rising edge. When several edges are queued the
  /// implementation drains them, returns the newest and counts the others as missed.
  virtual DataReadyEvent wait(int timeout_ms) = 0;
};

}  // namespace hips::hal
