// USB vendor-HID UHF reader (Fongwah UHF-U1-CU-71 family, VID 0x0E6A PID 0x0317): 64-byte
// reports, `[len, 0x02, 'U', cmd ...]`. Inventory = `[03 02 'U' 80]` -> `[06 02 'U' st count]`,
// then `[03 02 'U' 91]` per tag -> `[len 02 'U' 91 .. count(2) {elen readcount EPC}]`.
// Layout from vectors_second.md appendix B and the reverse-engineered description it cites
// (no checksum; not verified on hardware here). Runs over a message-oriented ByteStream
// (hal::HidapiStream): one feed() = one input report.
#pragma once

#include <cstddef>
#include <cstdint>

#include "drivers/rfid/frame_parser.hpp"
#include "drivers/rfid/reader_codec.hpp"

namespace hips::drivers::rfid::hid {

inline constexpr std::size_t kReportSize = 64;
inline constexpr uint8_t kMarker = 0x02;
inline constexpr uint8_t kFamilyU = 0x55;       ///< 'U': inventory / buzzer family
inline constexpr uint8_t kCmdInventory = 0x80;  ///< start an inventory, reply = tag count
inline constexpr uint8_t kCmdNextTag = 0x91;    ///< fetch tag data
inline constexpr uint8_t kContinuation = 0x3F;  ///< first byte of a report when more follow

/// Report `[0x03, 0x02, 'U', cmd]` zero-padded to 64 bytes.
void cmd_u(uint8_t cmd, Command& out);
void cmd_inventory(Command& out);
void cmd_next_tag(Command& out);
/// Buzzer/LED `[0x03, 0x02, 'U', action, time_10ms]` (action bits: 1 beep, 2 red, 4 green, 8
/// yellow).
void cmd_beep(uint8_t action, uint8_t time_10ms, Command& out);

/// Decodes the tag records of a 0x91 reply message (first byte = index of its last byte).
/// Calls sink(epc, read_count) per record; returns the number decoded, -1 if malformed.
template <typename Sink>
int decode_tag_reply(const uint8_t* m, std::size_t n, Sink&& sink);

class FongwahHidCodec final : public ReaderCodec {
 public:
  const char* name() const override { return "hid"; }
  /// One input report per call (<= 64 bytes, longer ones are truncated and counted).
  std::size_t feed(const uint8_t* data, std::size_t n) override;
  bool next(ReaderEvent& out) override;
  void on_idle() override {}
  std::size_t buffered() const override { return r_size_; }
  void reset() override;
  const CodecStats& stats() const override { return stats_; }

  /// No configuration commands are needed: the first inventory doubles as the probe.
  std::size_t setup_steps() const override { return 1; }
  bool setup_command(std::size_t step, Command& out) override;
  void start_command(Command& out) override;
  bool ends_round(const ReaderEvent& ev) const override {
    return ev.kind == EventKind::kReply && ev.op == kCmdInventory;
  }
  bool pending_command(Command& out) override;
  int64_t stall_timeout_us() const override { return 1'000'000; }
  /// Polled protocol: do not hammer the USB bus when no tag is in range.
  int64_t min_round_interval_us() const override { return 50'000; }

 private:
  static constexpr std::size_t kMaxMessage = 256;
  static constexpr std::size_t kQueue = 4;
  bool decode_message(const uint8_t* m, std::size_t n);

  CodecStats stats_;
  std::array<std::array<uint8_t, kReportSize>, kQueue> reports_{};
  std::array<uint8_t, kQueue> report_len_{};
  std::size_t r_head_ = 0;
  std::size_t r_size_ = 0;
  std::array<uint8_t, kMaxMessage> msg_{};  ///< reassembly of 0x3F-continued reports
  std::size_t msg_len_ = 0;
  EventQueue<8> events_;
  int awaiting_ = -1;       ///< command byte of the last request sent
  int tags_remaining_ = 0;  ///< tags announced by the inventory reply not fetched yet
  bool want_next_ = false;
  bool round_open_ = false;
};

template <typename Sink>
int decode_tag_reply(const uint8_t* m, std::size_t n, Sink&& sink) {
  // m[0] is the index of the message's last byte; 1..3 = 02 'U' 91; 4..5 not decoded;
  // 6..7 tag count (big-endian); records from 8: len (= EPC bytes + 1), read count, EPC.
  if (n < 8 || m[1] != kMarker || m[2] != kFamilyU || m[3] != kCmdNextTag) return -1;
  const std::size_t end =
      static_cast<std::size_t>(m[0]) + 1 < n ? static_cast<std::size_t>(m[0]) + 1 : n;
  const int count = (m[6] << 8) | m[7];
  std::size_t o = 8;
  int done = 0;
  for (int i = 0; i < count && o < end; ++i) {
    const std::size_t len = m[o];
    if (len < 2 || o + 1 + len > end) return done > 0 ? done : -1;
    Epc epc;
    if (!epc_from_bytes(m + o + 2, len - 1, epc)) return done > 0 ? done : -1;
    sink(epc, static_cast<int>(m[o + 1]));
    ++done;
    o += 1 + len;
  }
  return done > 0 ? done : -1;
}

}  // namespace hips::drivers::rfid::hid
