// Time for the drivers' timeouts: a monotonic clock plus a sleep. Tests and playback use a manual
// timebase (drivers/imu/sim) whose sleep just advances the clock.
#pragma once

#include <cstdint>

#include "hal/input_event.hpp"

namespace hips::drivers::imu {

class Timebase : public hal::MonotonicClock {
 public:
  /// Blocks for about ns nanoseconds (>= 0).
  virtual void sleep_ns(int64_t ns) = 0;
};

/// CLOCK_MONOTONIC and nanosleep: the device's timebase (same clock as libgpiod edge stamps).
class SystemTimebase final : public Timebase {
 public:
  int64_t now_ns() override;
  void sleep_ns(int64_t ns) override;
};

}  // namespace hips::drivers::imu
