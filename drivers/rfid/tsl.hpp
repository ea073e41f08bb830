// TSL ASCII 2 protocol (TSL 1128/1153/1166/2128 handhelds over Bluetooth SPP / USB serial):
// CR LF terminated lines, `XX: value` headers, `.iv` inventory with EP:/RI: lines, each command
// terminated by OK: or ER:. Reference: /work/shared/rfid/bluetooth_ascii.md.
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "drivers/rfid/frame_parser.hpp"
#include "drivers/rfid/reader_codec.hpp"

namespace hips::drivers::rfid::tsl {

inline constexpr std::size_t kMaxLine = 254;  ///< longer lines are dropped as garbage

/// Appends CR LF to `text` and stores it in `out` (reply_op 0: answered by OK:/ER:).
bool encode_line(const char* text, Command& out);

/// `.iv -r on -pc on -c on` (inventory with RSSI, PC and tag-CRC lines), the command the
/// driver re-issues.
void cmd_inventory(Command& out);
/// `.iv -n -r on -pc on -c on [-o NN]`: set inventory parameters only (no inventory); the probe.
void cmd_inventory_parameters(double power_dbm, Command& out);

struct TslSettings {
  double power_dbm = std::nan("");  ///< output power (10..29 dBm on a 1128), NaN leaves it
  /// Deliver an EPC only if the record's PC word says its length and its CR: (the tag's
  /// StoredCRC over PC + EPC) matches: TSL lines have no checksum of their own.
  bool check_epc = true;
};

class TslCodec final : public ReaderCodec {
 public:
  explicit TslCodec(TslSettings settings = {});

  const char* name() const override { return "tsl"; }
  std::size_t feed(const uint8_t* data, std::size_t n) override;
  bool next(ReaderEvent& out) override;
  void on_idle() override;
  std::size_t buffered() const override { return buf_.size(); }
  void reset() override;
  const CodecStats& stats() const override { return stats_; }

  std::size_t setup_steps() const override { return 1; }
  bool setup_command(std::size_t step, Command& out) override;
  void start_command(Command& out) override { cmd_inventory(out); }
  /// OK:/ER: end the `.iv` (and any other command).
  bool ends_round(const ReaderEvent& ev) const override { return ev.kind == EventKind::kReply; }
  int64_t stall_timeout_us() const override { return 3'000'000; }

 private:
  /// One tag's lines: EP: opens it; PC:, CR:, RI: complete it.
  struct Record {
    ReaderEvent ev;
    bool open = false;
    bool has_pc = false;
    bool has_crc = false;
    bool has_rssi = false;
    bool broken = false;  ///< a field line of it was malformed or repeated
    uint16_t pc = 0;
    uint16_t crc = 0;
  };
  void handle_line(const char* line, std::size_t n);
  void handle_field(char a, const char* v, std::size_t vn);  // a: E, P, C or R
  void handle_reply(bool ok, const char* v, std::size_t vn);
  void emit_pending();
  bool record_fits() const;

  TslSettings settings_;
  ByteBuffer<512> buf_;
  CodecStats stats_;
  bool skipping_ = false;  ///< inside an overlong line: drop until LF
  Record pending_;         ///< EP: seen, waiting for the next record or the terminator
  EventQueue<4> queue_;    ///< next() drains one line at a time: never more than 2 queued
};

}  // namespace hips::drivers::rfid::tsl
