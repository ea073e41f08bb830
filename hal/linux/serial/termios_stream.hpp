// Raw 8N1 serial port over termios (UART, USB-serial, /dev/rfcommN), with poll() timeouts and
// detection of a vanished device. This and hidapi_stream.cpp are the only files that include
// the OS serial/HID headers.
#pragma once

#include <cstdint>
#include <string>

#include "hal/byte_stream.hpp"

namespace hips::hal {

/// Settings of one serial port.
struct SerialSettings {
  std::string
      path;  ///< e.g. /dev/serial/by-id/usb-... (a symlink is fine; it is re-resolved on reopen)
  int baud = 115200;           ///< one of the standard rates 1200 .. 4000000
  bool exclusive = true;       ///< TIOCEXCL: refuse other openers while we hold the port
  int write_timeout_ms = 100;  ///< longest a write() waits for room in the output queue
};

/// Counters of one serial port (monotonic since construction).
struct SerialCounters {
  uint64_t opens = 0;          ///< successful opens
  uint64_t open_failures = 0;  ///< failed opens
  uint64_t hangups = 0;        ///< times the device vanished (EIO/ENXIO/POLLHUP/POLLERR/EOF)
  uint64_t read_errors = 0;    ///< other read/poll errors
  uint64_t write_errors = 0;   ///< other write errors and write timeouts
  uint64_t bytes_in = 0;
  uint64_t bytes_out = 0;
};

/// A termios serial port as a ByteStream. The constructor does no I/O: call reopen() (the
/// reader drivers do) to open it. Non-blocking fd; read() waits with poll().
class TermiosStream final : public ByteStream {
 public:
  explicit TermiosStream(SerialSettings settings);
  ~TermiosStream() override;
  TermiosStream(const TermiosStream&) = delete;
  TermiosStream& operator=(const TermiosStream&) = delete;

  [[nodiscard]] IoResult read(uint8_t* buf, std::size_t max, int timeout_ms) override;
  [[nodiscard]] IoResult write(const uint8_t* buf, std::size_t len) override;
  bool is_open() const override { return fd_ >= 0; }
  bool reopen() override;
  void close() override;
  const char* last_error() const override { return error_.c_str(); }
  /// Changes the rate of the open port (reopen() goes back to settings().baud).
  bool set_baud(int baud) override;
  int baud() const override { return fd_ >= 0 ? baud_ : 0; }

  const SerialSettings& settings() const { return settings_; }
  const SerialCounters& counters() const { return counters_; }
  /// True if `baud` maps to a termios speed constant.
  static bool baud_supported(int baud);

 private:
  void fail(const char* what, int err);
  IoResult hang_up(const char* what, int err);

  SerialSettings settings_;
  SerialCounters counters_;
  int fd_ = -1;
  int baud_ = 0;  ///< rate of the open port
  std::string error_;
};

}  // namespace hips::hal
