// A byte pipe to a peripheral (UART, USB-serial, Bluetooth RFCOMM tty, USB HID reports), so the
// reader drivers and their codecs never see termios or hidapi.
#pragma once

#include <cstddef>
#include <cstdint>

namespace hips::hal {

/// Outcome of one read() or write().
enum class IoStatus : uint8_t {
  kOk,       ///< bytes > 0 were transferred
  kTimeout,  ///< nothing arrived (read) or nothing could be sent (write) within the timeout
  kClosed,   ///< the device is gone (unplugged, hung up) or not open; call reopen()
  kError,    ///< any other failure; the stream stays open and the next call may succeed
};

/// Status plus the number of bytes transferred (0 unless kOk, except a partial write on
/// kTimeout).
struct IoResult {
  IoStatus status = IoStatus::kClosed;
  std::size_t bytes = 0;
  bool ok() const { return status == IoStatus::kOk; }
};

/// A bidirectional byte stream with timeouts. Implementations never throw and never block
/// longer than the timeout asked for. I/O failures are returned, never raised.
///
/// Message-oriented transports (USB HID) deliver exactly one input report per read() and send
/// one output report per write(); their codecs rely on that boundary.
class ByteStream {
 public:
  virtual ~ByteStream() = default;

  /// Reads up to `max` bytes, waiting at most `timeout_ms` (0 = only what is already there).
  [[nodiscard]] virtual IoResult read(uint8_t* buf, std::size_t max, int timeout_ms) = 0;

  /// Writes `len` bytes (all of them, or as many as fit within the implementation's short
  /// write timeout; the count says how many).
  [[nodiscard]] virtual IoResult write(const uint8_t* buf, std::size_t len) = 0;

  /// True while the device is open and has not been seen to vanish.
  virtual bool is_open() const = 0;

  /// Closes (if open) and opens the device again; false (with last_error()) if that fails.
  virtual bool reopen() = 0;

  /// Releases the device. Later read()/write() return kClosed until reopen().
  virtual void close() = 0;

  /// Changes the line rate of an open UART (input queue flushed); false where the transport
  /// has no line rate (RFCOMM, USB HID) or cannot use `baud`.
  virtual bool set_baud(int baud) {
    (void)baud;
    return false;
  }
  /// The line rate in use, 0 where the transport has none.
  virtual int baud() const { return 0; }

  /// Human-readable description of the last failure ("" if none), e.g. "open /dev/ttyUSB0: ENOENT".
  virtual const char* last_error() const = 0;
};

}  // namespace hips::hal
