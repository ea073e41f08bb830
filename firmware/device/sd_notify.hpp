// The systemd notification protocol (sd_notify(3)) spoken directly over the NOTIFY_SOCKET
// datagram socket: READY=1, WATCHDOG=1, STATUS=..., STOPPING=1. No libsystemd: the protocol is
// one sendto() of "KEY=VALUE\n" lines to an AF_UNIX socket (a path, or '@' for the abstract
// namespace), which is all this unit needs.
#pragma once

#include <cstdint>
#include <string>

namespace hips::device {

class SdNotifier {
 public:
  /// Reads NOTIFY_SOCKET and WATCHDOG_USEC (and WATCHDOG_PID) from the environment. Without
  /// NOTIFY_SOCKET every call is a no-op returning false (not run by systemd).
  SdNotifier();
  /// For tests: an explicit socket path and watchdog interval (0 = none).
  SdNotifier(const std::string& socket_path, int64_t watchdog_usec);
  ~SdNotifier();
  SdNotifier(const SdNotifier&) = delete;
  SdNotifier& operator=(const SdNotifier&) = delete;

  bool enabled() const { return fd_ >= 0; }
  /// The watchdog interval systemd asked for (WatchdogSec), 0 when none.
  int64_t watchdog_usec() const { return watchdog_usec_; }

  bool ready() { return send("READY=1\n", 8); }
  bool stopping() { return send("STOPPING=1\n", 11); }
  bool watchdog() { return send("WATCHDOG=1\n", 11); }
  /// STATUS=<text>: one line shown by `systemctl status`. No allocation (fixed buffer).
  bool status(const char* text);
  /// Sends raw "KEY=VALUE\n..." bytes. False when disabled or the send failed (counted).
  bool send(const char* msg, std::size_t n);

  uint64_t sent() const { return sent_; }
  uint64_t errors() const { return errors_; }

 private:
  void open_socket(const std::string& path);
  int fd_ = -1;
  unsigned char addr_[112] = {};  ///< sockaddr_un bytes
  unsigned addr_len_ = 0;
  int64_t watchdog_usec_ = 0;
  uint64_t sent_ = 0, errors_ = 0;
};

}  // namespace hips::device
