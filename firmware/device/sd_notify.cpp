#include "firmware/device/sd_notify.hpp"

#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cstddef>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace hips::device {

SdNotifier::SdNotifier() {
  const char* path = std::getenv("NOTIFY_SOCKET");
  const char* wd = std::getenv("WATCHDOG_USEC");
  const char* wd_pid = std::getenv("WATCHDOG_PID");
  if (wd && *wd) {
    char* end = nullptr;
    const long long v = std::strtoll(wd, &end, 10);
    // WATCHDOG_PID names the process the watchdog is meant for; ignore it when it is not us.
    const bool ours = !wd_pid || !*wd_pid || std::strtol(wd_pid, nullptr, 10) == ::getpid();
    if (end && *end == '\0' && v > 0 && ours) watchdog_usec_ = v;
  }
  if (path && *path) open_socket(path);
}

SdNotifier::SdNotifier(const std::string& socket_path, int64_t watchdog_usec)
    : watchdog_usec_(watchdog_usec) {
  if (!socket_path.empty()) open_socket(socket_path);
}

SdNotifier::~SdNotifier() {
  if (fd_ >= 0) ::close(fd_);
}

void SdNotifier::open_socket(const std::string& path) {
  sockaddr_un sa{};
  sa.sun_family = AF_UNIX;
  if (path.size() >= sizeof sa.sun_path || (path[0] != '/' && path[0] != '@')) return;
  std::memcpy(sa.sun_path, path.data(), path.size());
  if (path[0] == '@') sa.sun_path[0] = '\0';  // abstract namespace
  addr_len_ = static_cast<unsigned>(offsetof(sockaddr_un, sun_path) + path.size());
  static_assert(sizeof(sockaddr_un) <= sizeof addr_, "sockaddr_un buffer");
  std::memcpy(addr_, &sa, sizeof sa);
  fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
}

bool SdNotifier::status(const char* text) {
  char buf[256];
  const int n = std::snprintf(buf, sizeof buf, "STATUS=%s\n", text);
  if (n <= 0) return false;
  const std::size_t len =
      static_cast<std::size_t>(n) < sizeof buf ? static_cast<std::size_t>(n) : sizeof buf - 1;
  return send(buf, len);
}

bool SdNotifier::send(const char* msg, std::size_t n) {
  if (fd_ < 0) return false;
  sockaddr_un sa{};
  std::memcpy(&sa, addr_, sizeof sa);
  const ssize_t r = ::sendto(fd_, msg, n, MSG_NOSIGNAL, reinterpret_cast<const sockaddr*>(&sa),
                             static_cast<socklen_t>(addr_len_));
  if (r != static_cast<ssize_t>(n)) {
    ++errors_;
    return false;
  }
  ++sent_;
  return true;
}

}  // namespace hips::device
