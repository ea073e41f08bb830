#include "hal/linux/bus/gpiod_data_ready.hpp"

#include <gpiod.h>

#include <array>
#include <cerrno>
#include <ctime>

namespace hips::hal::linux_bus {

GpiodDataReady::~GpiodDataReady() { close(); }

void GpiodDataReady::close() {
  // gpiod_chip_close() also releases the requested line.
  if (chip_ != nullptr) gpiod_chip_close(chip_);
  chip_ = nullptr;
  line_ = nullptr;
}

Status GpiodDataReady::open(const char* chip_name, unsigned offset, const char* consumer) {
  close();
  // gpiod_chip_open_lookup accepts a name, a number or a path.
  chip_ = gpiod_chip_open_lookup(chip_name);
  if (chip_ == nullptr) {
    stats_.last_errno = errno;
    return Status::kNotFound;
  }
  gpiod_line* line = gpiod_chip_get_line(chip_, offset);
  if (line == nullptr) {
    stats_.last_errno = errno;
    close();
    return Status::kNotFound;
  }
  // Push-pull IMU output: no bias flags (they need kernel >= 5.5 and driver support anyway).
  if (gpiod_line_request_rising_edge_events(line, consumer) < 0) {
    stats_.last_errno = errno;
    close();
    return Status::kIoError;
  }
  line_ = line;
  return Status::kOk;
}

DataReadyEvent GpiodDataReady::wait(int timeout_ms) {
  if (line_ == nullptr) return {Status::kNotReady, 0};
  if (timeout_ms < 0) timeout_ms = 0;
  timespec to{};
  to.tv_sec = static_cast<time_t>(timeout_ms / 1000);
  to.tv_nsec = static_cast<long>(timeout_ms % 1000) * 1000000L;
  const int r = gpiod_line_event_wait(line_, &to);
  if (r == 0) {
    ++stats_.timeouts;
    return {Status::kTimeout, 0};
  }
  if (r < 0) {
    ++stats_.errors;
    stats_.last_errno = errno;
    return {Status::kIoError, 0};
  }
  // At least one event is queued, so this read does not block. Drain what is there: if the loop
  // fell behind, the newest edge belongs to the data now in the output registers.
  std::array<gpiod_line_event, 16> evs{};
  const int n =
      gpiod_line_event_read_multiple(line_, evs.data(), static_cast<unsigned>(evs.size()));
  if (n <= 0) {
    ++stats_.errors;
    stats_.last_errno = errno;
    return {Status::kIoError, 0};
  }
  const gpiod_line_event& last = evs[static_cast<std::size_t>(n - 1)];
  // Since Linux 5.7 (Debian 12 runs 6.1) v1 event timestamps are CLOCK_MONOTONIC.
  const int64_t t_ns =
      static_cast<int64_t>(last.ts.tv_sec) * 1000000000LL + static_cast<int64_t>(last.ts.tv_nsec);
  ++stats_.edges;
  stats_.extra_edges += static_cast<uint64_t>(n - 1);
  return {Status::kOk, t_ns};
}

}  // namespace hips::hal::linux_bus
