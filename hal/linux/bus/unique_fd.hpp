// Owning file descriptor (closed on destruction, movable, not copyable).
#pragma once

#include <unistd.h>

#include <utility>

namespace hips::hal::linux_bus {

class UniqueFd {
 public:
  UniqueFd() = default;
  explicit UniqueFd(int fd) : fd_(fd) {}
  ~UniqueFd() { reset(); }
  UniqueFd(const UniqueFd&) = delete;
  UniqueFd& operator=(const UniqueFd&) = delete;
  UniqueFd(UniqueFd&& o) noexcept : fd_(std::exchange(o.fd_, -1)) {}
  UniqueFd& operator=(UniqueFd&& o) noexcept {
    if (this != &o) {
      reset();
      fd_ = std::exchange(o.fd_, -1);
    }
    return *this;
  }
  int get() const { return fd_; }
  bool valid() const { return fd_ >= 0; }
  /// Closes the descriptor now (if any).
  void reset(int fd = -1) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = fd;
  }
  /// Gives up ownership without closing.
  int release() { return std::exchange(fd_, -1); }

 private:
  int fd_ = -1;
};

/// Signature of ioctl(2) as the buses call it; tests pass a fake that inspects the messages.
using IoctlFn = int (*)(int fd, unsigned long request, void* arg);

/// Counters of one bus (plain integers, read by the health report).
struct BusStats {
  uint64_t transfers = 0;  ///< ioctl calls that succeeded
  uint64_t errors = 0;     ///< ioctl calls that failed or were short
  uint64_t rejected = 0;   ///< requests refused before any I/O (length, address bits, not open)
  int last_errno = 0;      ///< errno of the last failure (0 if none)
};

}  // namespace hips::hal::linux_bus
