#include "drivers/rfid/tsl.hpp"

#include <cstdio>
#include <cstring>

namespace hips::readers::tsl {
namespace {

bool is_hex(char c) { return (c >= '0' && c <= '9') || (c >= 'A' && c <= 'F') || (c >= 'a' && c <= 'f'); }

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

void cmd_inventory(Command& out) { encode_line(".iv -r on", out); }

void cmd_inventory_parameters(double power_dbm, Command& out) {
  char text[48];
  if (std::isfinite(power_dbm) && power_dbm >= 0.0 && power_dbm <= 40.0) {
    std::snprintf(text, sizeof text, ".iv -n -r on -o %d", static_cast<int>(std::lround(power_dbm)));
  } else {
    std::snprintf(text, sizeof text, ".iv -n -r on");
  }
  encode_line(text, out);
}

TslCodec::TslCodec(TslSettings settings) : settings_(settings) {}

void TslCodec::reset() {
  buf_.clear();
  skipping_ = false;
  have_pending_ = false;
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

void TslCodec::emit_pending() {
  if (!have_pending_) return;
  have_pending_ = false;
  queue_.push(pending_);
}

void TslCodec::on_idle() {
  // The reader stopped talking mid-record: a pending EP: without RI: is still a read.
  emit_pending();
}

void TslCodec::handle_line(const char* s, std::size_t n) {
  while (n > 0 && (s[n - 1] == '\r' || s[n - 1] == ' ')) --n;
  // Line noise: control or non-ASCII bytes never start a real line, and one stray character
  // in front of a header (a corrupted line break) is skipped too.
  std::size_t skip = 0;
  while (skip < n && (static_cast<unsigned char>(s[skip]) < 0x20 || static_cast<unsigned char>(s[skip]) >= 0x7F)) ++skip;
  auto header_at = [&](std::size_t i) {
    return n >= i + 3 && s[i] >= 'A' && s[i] <= 'Z' && s[i + 1] >= 'A' && s[i + 1] <= 'Z' && s[i + 2] == ':';
  };
  if (!header_at(skip) && header_at(skip + 1)) ++skip;
  if (skip > 0) {
    ++stats_.resyncs;
    stats_.discarded_bytes += skip;
    s += skip;
    n -= skip;
  }
  if (n == 0) return;  // blank separator line
  if (!header_at(0)) {
    ++stats_.unknown_frames;
    return;
  }
  const char* v = s + 3;
  std::size_t vn = n - 3;
  while (vn > 0 && *v == ' ') {
    ++v;
    --vn;
  }
  const char a = s[0], b = s[1];
  if (a == 'E' && b == 'P') {
    emit_pending();
    bool hex = vn > 0 && vn % 2 == 0;
    for (std::size_t i = 0; hex && i < vn; ++i) hex = is_hex(v[i]);
    ReaderEvent ev;
    if (!hex || !ev.tag.epc.assign(std::string_view(v, vn))) {
      ++stats_.bad_records;
      return;
    }
    ++stats_.frames_ok;
    ev.kind = EventKind::kTag;
    pending_ = ev;
    have_pending_ = true;
    return;
  }
  if (a == 'R' && b == 'I') {
    long rssi = 0;
    if (!have_pending_ || !parse_int(v, vn, rssi) || rssi < -150 || rssi > 20) {
      ++stats_.bad_records;
      return;
    }
    ++stats_.frames_ok;
    pending_.tag.rssi_dbm = static_cast<double>(rssi);
    emit_pending();
    return;
  }
  if ((a == 'O' && b == 'K') || (a == 'E' && b == 'R')) {
    emit_pending();
    ReaderEvent ev;
    ev.kind = EventKind::kReply;
    ev.op = 0;
    ev.ok = a == 'O';
    if (!ev.ok) {
      long code = 0;
      ev.status = parse_int(v, vn, code) && code >= 0 && code <= 0xFFFF ? static_cast<uint16_t>(code) : 0xFFFF;
    }
    ev.set_data(reinterpret_cast<const uint8_t*>(v), vn);
    ++stats_.frames_ok;
    queue_.push(ev);
    return;
  }
  // CS: (command echo), ME:, BP:, SW:, PC:, CR:, ... are well-formed but not needed here.
  ++stats_.frames_ok;
  if (a == 'C' && b == 'S') emit_pending();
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

}  // namespace hips::readers::tsl
