// The pure (I/O-free) protocol side of a UHF reader: an incremental byte-stream parser that
// turns received bytes into ReaderEvents, plus the commands a driver sends (setup sequence,
// start/stop inventory). SerialTagReader runs any ReaderCodec over a hal::ByteStream.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "base/types.hpp"

namespace hips::drivers::rfid {

/// Parser counters (monotonic since construction; reset() keeps them).
struct CodecStats {
  uint64_t frames_ok = 0;        ///< frames (lines for ASCII, reports for HID) that passed checks
  uint64_t checksum_errors = 0;  ///< candidate frames rejected by their CRC / checksum
  uint64_t length_errors = 0;    ///< impossible length fields, overlong lines, short reports
  uint64_t resyncs = 0;          ///< times the parser lost sync and skipped bytes to a frame start
  uint64_t discarded_bytes = 0;  ///< bytes skipped while hunting for a frame start
  uint64_t bad_records = 0;      ///< well-checksummed frames whose content is malformed
  uint64_t unknown_frames = 0;   ///< valid frames/lines of a kind the codec does not decode
};

enum class EventKind : uint8_t {
  kTag,        ///< one tag read (tag.t_us is 0: the driver stamps it)
  kReply,      ///< a response to a command (op = command/opcode; ok/status say how it went)
  kKeepAlive,  ///< reader alive, inventory running, nothing read (ThingMagic 0x0400 frames)
  kNotice,     ///< unsolicited status/warning (temperature throttle, high return loss, stats)
  kReboot,     ///< the reader says it (re)booted: redo the setup
};

/// One decoded item of the received byte stream.
struct ReaderEvent {
  static constexpr std::size_t kMaxData = 255;
  EventKind kind = EventKind::kReply;
  uint8_t op = 0;  ///< opcode / command byte (TSL: 0)
  uint16_t status =
      0;  ///< protocol status code (ThingMagic status word, R2000 status byte, TSL ER code)
  bool ok = true;  ///< status means success
  TagRead tag;     ///< kind == kTag: EPC, RSSI dBm (NaN if none), antenna (1-based, -1 unknown)
  int32_t freq_khz = -1;  ///< carrier of the read, -1 unknown
  int32_t phase_deg = -1;
  int32_t read_count = -1;
  int64_t reader_ts_ms = -1;  ///< reader's own timestamp of the read, -1 unknown
  int32_t rssi_raw = -1;      ///< undecoded RSSI byte where its scale is not documented, -1 none
  std::array<uint8_t, kMaxData> data{};  ///< frame payload after opcode/status (replies)
  uint16_t data_len = 0;

  void clear() { *this = ReaderEvent{}; }
  void set_data(const uint8_t* p, std::size_t n) {
    data_len = static_cast<uint16_t>(n < kMaxData ? n : kMaxData);
    if (data_len > 0) std::memcpy(data.data(), p, data_len);
  }
};

/// One encoded command and what answers it.
struct Command {
  static constexpr std::size_t kMax = 128;
  std::array<uint8_t, kMax> bytes{};
  uint16_t len = 0;
  int16_t reply_op = -1;  ///< op of the kReply/kReboot that answers it; -1: no reply expected
  const uint8_t* data() const { return bytes.data(); }
};

/// Protocol codec: parser + command set + the reader-specific inventory policy. Pure: no I/O,
/// no clock, no heap after construction.
class ReaderCodec {
 public:
  virtual ~ReaderCodec() = default;

  /// Short protocol name as used by the factory ("thingmagic", "r2000", "tsl", "hid").
  virtual const char* name() const = 0;

  /// Appends received bytes. Returns how many were taken: fewer than n when the internal
  /// buffer is full; then drain next() and feed the rest. Message-oriented codecs (HID)
  /// take one report per call.
  virtual std::size_t feed(const uint8_t* data, std::size_t n) = 0;

  /// Decodes the next event from the buffered bytes; false when more bytes are needed.
  virtual bool next(ReaderEvent& out) = 0;

  /// The stream went quiet: a frame still incomplete now is taken as a false start, so the
  /// parser skips it and rescans (otherwise a garbage header with a large LEN would hold the
  /// bytes behind it until enough new bytes arrive). Takes effect until the next feed().
  virtual void on_idle() = 0;

  /// Bytes buffered but not yet decoded.
  virtual std::size_t buffered() const = 0;

  /// Drops buffered bytes and per-session state (new connection). Counters are kept.
  virtual void reset() = 0;

  virtual const CodecStats& stats() const = 0;

  // --- reader policy used by SerialTagReader ---

  /// Number of setup steps before inventory starts. Step 0 is the probe: the driver
  /// considers the reader present only once step 0 is answered.
  virtual std::size_t setup_steps() const = 0;
  /// Command for setup step i; false to skip the step (not configured / not needed).
  virtual bool setup_command(std::size_t step, Command& out) = 0;
  /// The reply (or reboot notice) that answered setup step i.
  virtual void on_setup_reply(std::size_t step, const ReaderEvent& reply) {
    (void)step;
    (void)reply;
  }
  /// Shortest wait for the answer to setup step i, microseconds (0: the driver's
  /// ReaderTiming::reply_timeout_us alone), e.g. for a reader that boots its firmware.
  virtual int64_t setup_reply_timeout_us(std::size_t step) const {
    (void)step;
    return 0;
  }
  /// Non-null once the reader refused (or is known to lack) what the configuration asks for:
  /// the driver stops reading and reports this text. Cleared by reset().
  virtual const char* setup_refusal() const { return nullptr; }
  /// Line rates to probe when the reader does not answer at the configured one, in the
  /// protocol's order (the driver tries the configured rate first); 0 = no probing.
  virtual std::size_t probe_bauds(const int*& rates) const {
    rates = nullptr;
    return 0;
  }
  /// The probe was answered at `found` baud while the configuration wants `wanted`.
  virtual void on_link_baud(int found, int wanted) {
    (void)found;
    (void)wanted;
  }
  /// A line rate the host must switch to now (the reader acknowledged the change), 0 none.
  virtual int take_baud_change() { return 0; }
  /// Starts (or re-issues) inventory.
  virtual void start_command(Command& out) = 0;
  /// Stops a running inventory; false if the protocol has no stop.
  virtual bool stop_command(Command& out) {
    (void)out;
    return false;
  }
  /// True if the event ends an inventory round, so inventory must be re-issued.
  virtual bool ends_round(const ReaderEvent& ev) const = 0;
  /// A command the codec needs sent now (e.g. HID "next tag" polls); false if none.
  virtual bool pending_command(Command& out) {
    (void)out;
    return false;
  }
  /// Longest silence during inventory before it is re-issued, microseconds.
  virtual int64_t stall_timeout_us() const = 0;
  /// Shortest time between two inventory starts, microseconds (rate limit for polled readers).
  virtual int64_t min_round_interval_us() const { return 0; }
};

/// Fixed-capacity byte buffer with compaction (no heap): the parsers' receive buffer.
template <std::size_t N>
class ByteBuffer {
 public:
  std::size_t push(const uint8_t* p, std::size_t n) {
    if (tail_ + n > N && head_ > 0) {
      const std::size_t sz = tail_ - head_;
      std::memmove(buf_.data(), buf_.data() + head_, sz);
      head_ = 0;
      tail_ = sz;
    }
    const std::size_t room = N - tail_;
    const std::size_t take = n < room ? n : room;
    if (take > 0) std::memcpy(buf_.data() + tail_, p, take);
    tail_ += take;
    return take;
  }
  const uint8_t* data() const { return buf_.data() + head_; }
  std::size_t size() const { return tail_ - head_; }
  void consume(std::size_t n) {
    head_ += n < size() ? n : size();
    if (head_ == tail_) head_ = tail_ = 0;
  }
  void clear() { head_ = tail_ = 0; }
  static constexpr std::size_t capacity() { return N; }

 private:
  std::array<uint8_t, N> buf_{};
  std::size_t head_ = 0;
  std::size_t tail_ = 0;
};

/// Writes n bytes as upper-case hex into epc; false if n is 0 or too long.
bool epc_from_bytes(const uint8_t* p, std::size_t n, Epc& epc);

/// EPC Gen2 CRC-16 (poly 0x1021, init 0xFFFF, inverted result) over PC+EPC: the tag CRC that
/// readers report after the EPC.
uint16_t gen2_crc16(const uint8_t* p, std::size_t n);

}  // namespace hips::drivers::rfid
