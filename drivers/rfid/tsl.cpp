#include "drivers/rfid/tsl.hpp"

#include <cstdio>
#include <cstring>

namespace hips::drivers::rfid::tsl {
namespace {

bool is_hex(char c) {
  return (c >= '0' && c <= '9') || (c >= 'A' && c <= 'F') || (c >= 'a' && c <= 'f');
}

// Parses an optionally signed decimal integer covering all of [p, p+n).
bool parse_int(const char* p, std::size_t n, long& out) {
  if (n == 0 || n > 9) return false;
  std::size_t i = 0;
  bool neg = false;
  if (p[0] == '-' || p[0] == '+') {
    neg = p[0] == '-';
    i = 1;
  }
  if (i == n) return false;
  long v = 0;
  for (; i < n; ++i) {
    if (p[i] < '0' || p[i] > '9') return false;
    v = v * 10 + (p[i] - '0');
  }
  out = neg ? -v : v;
  return true;
}

// Exactly four hex digits (PC word, CRC).
bool parse_hex16(const char* p, std::size_t n, uint16_t& out) {
  if (n != 4) return false;
  unsigned v = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!is_hex(p[i])) return false;
    const char c = p[i];
    v = v * 16 + static_cast<unsigned>(c <= '9' ? c - '0' : (c | 0x20) - 'a' + 10);
  }
  out = static_cast<uint16_t>(v);
  return true;
}

uint8_t hex_value(char c) {
  return static_cast<uint8_t>(c <= '9' ? c - '0' : (c | 0x20) - 'a' + 10);
}

}  // namespace

bool encode_line(const char* text, Command& out) {
  const std::size_t n = std::strlen(text);
  if (n + 2 > out.bytes.size()) return false;
  std::memcpy(out.bytes.data(), text, n);
  out.bytes[n] = '\r';
  out.bytes[n + 1] = '\n';
  out.len = static_cast<uint16_t>(n + 2);
  out.reply_op = 0;
  return true;
}

void cmd_inventory(Command& out) { encode_line(".iv -r on -pc on -c on", out); }

void cmd_inventory_parameters(double power_dbm, Command& out) {
  char text[48];
  if (std::isfinite(power_dbm) && power_dbm >= 0.0 && power_dbm <= 40.0) {
    std::snprintf(text, sizeof text, ".iv -n -r on -pc on -c on -o %d",
                  static_cast<int>(std::lround(power_dbm)));
  } else {
    std::snprintf(text, sizeof text, ".iv -n -r on -pc on -c on");
  }
  encode_line(text, out);
}

TslCodec::TslCodec(TslSettings settings) : settings_(settings) {}

void TslCodec::reset() {
  buf_.clear();
  skipping_ = false;
  pending_ = Record{};
  queue_.clear();
}

bool TslCodec::setup_command(std::size_t step, Command& out) {
  if (step != 0) return false;
  // Parameters set with -n persist for later .iv commands; the per-round command repeats
  // -r on anyway so a reader that was reset in between still reports RSSI.
  cmd_inventory_parameters(settings_.power_dbm, out);
  return true;
}

std::size_t TslCodec::feed(const uint8_t* data, std::size_t n) { return buf_.push(data, n); }

// The PC word's length field (bits 15..11: EPC words) must match the EPC, and the reported
// StoredCRC must be the Gen2 CRC of PC + EPC; a flipped bit in any of the three lines fails.
bool TslCodec::record_fits() const {
  if (!settings_.check_epc) return true;
  const Epc& e = pending_.ev.tag.epc;
  if (!pending_.has_pc || !pending_.has_crc) return false;
  if (static_cast<std::size_t>(pending_.pc >> 11) * 4 != e.len) return false;
  std::array<uint8_t, 2 + Epc::kMaxHex / 2> b{};
  b[0] = static_cast<uint8_t>(pending_.pc >> 8);
  b[1] = static_cast<uint8_t>(pending_.pc);
  for (std::size_t i = 0; i < e.len / 2u; ++i)
    b[2 + i] = static_cast<uint8_t>((hex_value(e.hex[2 * i]) << 4) | hex_value(e.hex[2 * i + 1]));
  return gen2_crc16(b.data(), 2 + e.len / 2u) == pending_.crc;
}

void TslCodec::emit_pending() {
  if (!pending_.open) return;
  pending_.open = false;
  if (pending_.broken || !record_fits()) {
    if (!pending_.has_pc || !pending_.has_crc || pending_.broken) {
      ++stats_.bad_records;
    } else if (static_cast<std::size_t>(pending_.pc >> 11) * 4 != pending_.ev.tag.epc.len) {
      ++stats_.length_errors;
    } else {
      ++stats_.checksum_errors;
    }
    return;
  }
  queue_.push(pending_.ev);
}

void TslCodec::on_idle() {
  // The reader stopped talking mid-record: a pending record without RI: is still a read.
  emit_pending();
}

namespace {

// "XX:" at s[i]: two upper-case letters and a colon, the start of every TSL line.
bool header_at(const char* s, std::size_t n, std::size_t i) {
  return n >= i + 3 && s[i] >= 'A' && s[i] <= 'Z' && s[i + 1] >= 'A' && s[i + 1] <= 'Z' &&
         s[i + 2] == ':';
}

// Line noise: control or non-ASCII bytes never start a real line, and one stray character in
// front of a header (a corrupted line break) is skipped too. Returns the bytes to skip.
std::size_t noise_before_header(const char* s, std::size_t n) {
  std::size_t skip = 0;
  while (skip < n && (static_cast<unsigned char>(s[skip]) < 0x20 ||
                      static_cast<unsigned char>(s[skip]) >= 0x7F))
    ++skip;
  if (!header_at(s, n, skip) && header_at(s, n, skip + 1)) ++skip;
  return skip;
}

enum class LineKind { kRecordField, kReply, kCommandEcho, kOther };

// The headers this codec acts on; CS: (command echo), ME:, BP:, SW:, ... otherwise.
LineKind kind_of(char a, char b) {
  struct Header {
    char a, b;
    LineKind kind;
  };
  static constexpr Header kHeaders[] = {
      {'E', 'P', LineKind::kRecordField}, {'P', 'C', LineKind::kRecordField},
      {'C', 'R', LineKind::kRecordField}, {'R', 'I', LineKind::kRecordField},
      {'O', 'K', LineKind::kReply},       {'E', 'R', LineKind::kReply},
      {'C', 'S', LineKind::kCommandEcho}};
  for (const Header& h : kHeaders) {
    if (h.a == a && h.b == b) return h.kind;
  }
  return LineKind::kOther;
}

}  // namespace

void TslCodec::handle_line(const char* s, std::size_t n) {
  while (n > 0 && (s[n - 1] == '\r' || s[n - 1] == ' ')) --n;
  if (const std::size_t skip = noise_before_header(s, n); skip > 0) {
    ++stats_.resyncs;
    stats_.discarded_bytes += skip;
    s += skip;
    n -= skip;
  }
  if (n == 0) return;  // blank separator line
  if (!header_at(s, n, 0)) {
    ++stats_.unknown_frames;
    return;
  }
  const char* v = s + 3;
  std::size_t vn = n - 3;
  while (vn > 0 && *v == ' ') {
    ++v;
    --vn;
  }
  switch (kind_of(s[0], s[1])) {
    case LineKind::kRecordField: handle_field(s[0], v, vn); return;
    case LineKind::kReply: handle_reply(s[0] == 'O', v, vn); return;
    case LineKind::kCommandEcho:
      ++stats_.frames_ok;
      emit_pending();
      return;
    case LineKind::kOther: ++stats_.frames_ok; return;  // well-formed, not needed here
  }
}

// OK: or ER: <code> ends a command's reply (and any open record).
void TslCodec::handle_reply(bool ok, const char* v, std::size_t vn) {
  emit_pending();
  ReaderEvent ev;
  ev.kind = EventKind::kReply;
  ev.op = 0;
  ev.ok = ok;
  if (!ev.ok) {
    long code = 0;
    ev.status = parse_int(v, vn, code) && code >= 0 && code <= 0xFFFF ? static_cast<uint16_t>(code)
                                                                      : 0xFFFF;
  }
  ev.set_data(reinterpret_cast<const uint8_t*>(v), vn);
  ++stats_.frames_ok;
  queue_.push(ev);
}

// EP: opens a tag record; PC:, CR: and RI: belong to the open one (a field outside a
// record, or twice in one, is counted and spoils that record).
void TslCodec::handle_field(char a, const char* v, std::size_t vn) {
  if (a == 'E') {
    emit_pending();
    bool hex = vn > 0 && vn % 2 == 0;
    for (std::size_t i = 0; hex && i < vn; ++i) hex = is_hex(v[i]);
    Record r;
    if (!hex || !r.ev.tag.epc.assign(std::string_view(v, vn))) {
      ++stats_.bad_records;
      return;
    }
    ++stats_.frames_ok;
    r.ev.kind = EventKind::kTag;
    r.open = true;
    pending_ = r;
    return;
  }
  if (!pending_.open) {
    ++stats_.bad_records;
    return;
  }
  bool ok = false;
  if (a == 'P') {
    ok = !pending_.has_pc && parse_hex16(v, vn, pending_.pc);
    pending_.has_pc = ok;
  } else if (a == 'C') {
    ok = !pending_.has_crc && parse_hex16(v, vn, pending_.crc);
    pending_.has_crc = ok;
  } else {
    long rssi = 0;
    ok = parse_int(v, vn, rssi) && rssi >= -150 && rssi <= 20;
    if (ok) pending_.ev.tag.rssi_dbm = static_cast<double>(rssi);
    pending_.has_rssi = ok;
  }
  if (!ok) {
    // A bad RSSI only costs the RSSI; a bad PC or CRC line leaves the EPC unchecked.
    ++stats_.bad_records;
    if (a != 'R') pending_.broken = true;
    return;
  }
  ++stats_.frames_ok;
  // Complete: deliver now rather than at the next record (the read's time stamp).
  if (pending_.has_rssi && (!settings_.check_epc || (pending_.has_pc && pending_.has_crc)))
    emit_pending();
}

bool TslCodec::next(ReaderEvent& out) {
  for (;;) {
    if (queue_.pop(out)) return true;
    const std::size_t size = buf_.size();
    if (size == 0) return false;
    const uint8_t* p = buf_.data();
    // CR and LF both end a line (empty lines are skipped), so a bit flip in either half of
    // the CR LF pair still separates the records.
    std::size_t lf = 0;
    while (lf < size && p[lf] != '\n' && p[lf] != '\r') ++lf;
    if (lf == size) {  // no complete line yet
      if (size > kMaxLine) {
        if (!skipping_) {
          ++stats_.length_errors;
          ++stats_.resyncs;
        }
        skipping_ = true;
        stats_.discarded_bytes += size;
        buf_.consume(size);
      }
      return false;
    }
    if (skipping_ || lf > kMaxLine) {
      if (!skipping_) {
        ++stats_.length_errors;
        ++stats_.resyncs;
      }
      skipping_ = false;
      stats_.discarded_bytes += lf + 1;
      buf_.consume(lf + 1);
      continue;
    }
    char line[kMaxLine + 1];
    std::memcpy(line, p, lf);
    line[lf] = '\0';
    buf_.consume(lf + 1);
    handle_line(line, lf);
  }
}

}  // namespace hips::drivers::rfid::tsl
