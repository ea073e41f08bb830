#include "drivers/imu/timebase.hpp"

#include <cerrno>
#include <ctime>

namespace hips::drivers::imu {

int64_t SystemTimebase::now_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1000000000LL + static_cast<int64_t>(ts.tv_nsec);
}

void SystemTimebase::sleep_ns(int64_t ns) {
  if (ns <= 0) return;
  timespec req{static_cast<time_t>(ns / 1000000000LL), static_cast<long>(ns % 1000000000LL)};
  timespec rem{};
  while (nanosleep(&req, &rem) != 0 && errno == EINTR) req = rem;
}

}  // namespace hips::drivers::imu
