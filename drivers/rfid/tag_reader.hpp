// What the application sees of a UHF RFID reader, whatever protocol and transport it uses.
#pragma once

#include <cstdint>

#include "base/types.hpp"

namespace hips::drivers::rfid {

/// Health counters of one reader (monotonic since construction) and its link state.
struct ReaderHealth {
  uint64_t frames_ok = 0;           ///< frames/lines/reports that passed the protocol checks
  uint64_t crc_errors = 0;          ///< frames rejected by CRC/checksum
  uint64_t length_errors = 0;       ///< impossible length fields, overlong lines
  uint64_t resyncs = 0;             ///< times the parser lost sync and hunted for a frame start
  uint64_t bad_records = 0;         ///< checksummed frames with malformed content
  uint64_t reads = 0;               ///< tag reads queued for poll()
  uint64_t dropped_reads = 0;       ///< reads lost because poll() was not called often enough
  uint64_t connects = 0;            ///< times the reader answered the probe after (re)opening
  uint64_t reconnects = 0;          ///< connects after a loss (connects - 1 once it worked)
  uint64_t disconnects = 0;         ///< times the link was lost (device vanished / reader silent)
  uint64_t open_failures = 0;       ///< reopen attempts that failed
  uint64_t probe_timeouts = 0;      ///< probe commands the reader did not answer
  uint64_t setup_errors = 0;        ///< setup commands refused or unanswered
  uint64_t inventory_starts = 0;    ///< inventory commands sent
  uint64_t inventory_restarts = 0;  ///< inventory re-issued because the reader went quiet
  uint64_t notices = 0;             ///< reader warnings (temperature, return loss, ...)
  uint64_t io_errors = 0;           ///< read/write failures that did not close the link
  uint16_t last_status = 0;         ///< protocol status code of the last failed reply / notice
  bool disconnected = true;         ///< no working link right now (also before the first connect)
  bool refused = false;  ///< the reader refused its configuration: reading stopped for good
  char error[192] = {};  ///< why it was refused (NUL-terminated, "" if not refused)
};

/// A reader that delivers tag reads. Single-threaded: call service() and poll() from the
/// same thread (the RFID thread, or the loop with a zero I/O timeout).
class TagReader {
 public:
  virtual ~TagReader() = default;
  /// Pops one queued read (oldest first); false if none. Never blocks.
  virtual bool poll(TagRead& out) = 0;
  /// Does the I/O: connects/reconnects, sends commands, reads with a short timeout, decodes.
  /// now_us: monotonic time of the caller, microseconds.
  virtual void service(int64_t now_us) = 0;
  virtual ReaderHealth health() const = 0;
};

}  // namespace hips::drivers::rfid
