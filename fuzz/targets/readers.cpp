// Fuzz targets over the RFID reader protocols (drivers/rfid): arbitrary bytes, split at
// arbitrary points. Input layout: byte 0 seeds the split points; the rest is the byte stream
// the reader sent (for HID: a sequence of reports, each preceded by its length byte).
//
// Each input is decoded three ways: all at once, in pseudo-random chunks, and in chunks with
// on_idle() and reset() calls in between. The first two must produce the same events (a
// stream parser may not depend on how the UART chopped the bytes); all three must keep the
// invariants below.
#include <cmath>
#include <memory>
#include <vector>

#include "drivers/rfid/chafon.hpp"
#include "drivers/rfid/fongwah_hid.hpp"
#include "drivers/rfid/r2000.hpp"
#include "drivers/rfid/thingmagic.hpp"
#include "drivers/rfid/tsl.hpp"
#include "fuzz/fuzz_support.hpp"
#include "fuzz/fuzz_targets.hpp"

namespace hips::fuzz {
namespace {

using drivers::rfid::CodecStats;
using drivers::rfid::Command;
using drivers::rfid::EventKind;
using drivers::rfid::ReaderCodec;
using drivers::rfid::ReaderEvent;

// What is compared between two decodings of one stream.
struct Summary {
  EventKind kind;
  uint8_t op;
  uint16_t status;
  bool ok;
  Epc epc;
  int antenna;
  int32_t freq_khz;
  uint16_t data_len;
  bool same(const Summary& o) const {
    return kind == o.kind && op == o.op && status == o.status && ok == o.ok && epc == o.epc &&
           antenna == o.antenna && freq_khz == o.freq_khz && data_len == o.data_len;
  }
};

void check_event(const char* t, const ReaderEvent& e) {
  check(e.data_len <= ReaderEvent::kMaxData, t, "data_len <= kMaxData");
  if (e.kind == EventKind::kTag) {
    check(valid_epc_hex(e.tag.epc.view()), t, "a decoded EPC is 1..124 upper-case hex digits");
    // The bound is what the protocols can encode (R2000: raw 0xFF -> +126 dBm, which no tag
    // can produce; noted in docs/faults.md, fuzz/regressions/r2000/), not what is physical.
    check(std::isnan(e.tag.rssi_dbm) || (e.tag.rssi_dbm >= -200.0 && e.tag.rssi_dbm <= 130.0), t,
          "RSSI is NaN or a value the protocol can encode");
    check(e.tag.antenna == -1 || (e.tag.antenna >= 0 && e.tag.antenna <= 256), t,
          "antenna is -1 or a port number");
    check(e.tag.t_us == 0, t, "the codec does not stamp reads (the driver does)");
  }
}

void check_stats(const char* t, const CodecStats& s, const CodecStats& before, uint64_t fed) {
  check(s.frames_ok >= before.frames_ok && s.checksum_errors >= before.checksum_errors &&
            s.length_errors >= before.length_errors && s.resyncs >= before.resyncs &&
            s.discarded_bytes >= before.discarded_bytes && s.bad_records >= before.bad_records &&
            s.unknown_frames >= before.unknown_frames,
        t, "counters never decrease");
  check(s.discarded_bytes <= fed, t, "no more bytes discarded than fed");
  check(s.frames_ok + s.checksum_errors <= fed + 1, t, "frames counted <= bytes fed");
}

// Drains the codec, checking and recording every event.
void drain(const char* t, ReaderCodec& c, std::vector<Summary>* out, std::size_t& tags) {
  ReaderEvent ev;
  int guard = 0;
  while (c.next(ev)) {
    check(++guard < 100000, t, "next() terminates");
    check_event(t, ev);
    if (ev.kind == EventKind::kTag) ++tags;
    if (out)
      out->push_back(
          {ev.kind, ev.op, ev.status, ev.ok, ev.tag.epc, ev.tag.antenna, ev.freq_khz, ev.data_len});
  }
}

// Feeds [p, p+n) completely (feed() may take fewer bytes when the buffer is full).
void feed_all(const char* t, ReaderCodec& c, const uint8_t* p, std::size_t n,
              std::vector<Summary>* out, std::size_t& tags) {
  int stuck = 0;
  while (n > 0) {
    const std::size_t k = c.feed(p, n);
    check(k <= n, t, "feed() takes at most what it is given");
    p += k;
    n -= k;
    drain(t, c, out, tags);
    if (k == 0) {
      // A full buffer with no decodable frame: the parser must make room by itself.
      check(++stuck < 3, t, "feed() makes progress after the buffer is drained");
    } else {
      stuck = 0;
    }
  }
}

using Factory = std::unique_ptr<ReaderCodec> (*)();

int run_stream(const char* t, Factory make, const uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const uint32_t seed = data[0];
  const uint8_t* s = data + 1;
  const std::size_t n = size - 1;

  // 1. All at once.
  std::vector<Summary> whole;
  std::size_t tags_whole = 0;
  {
    auto c = make();
    Command cmd;
    c->start_command(cmd);
    feed_all(t, *c, s, n, &whole, tags_whole);
    check_stats(t, c->stats(), CodecStats{}, n);
    check(c->buffered() <= n, t, "buffered() <= bytes fed");
    check(tags_whole <= n, t, "tag events <= bytes fed");
  }
  // 2. Pseudo-random chunks of 1..64 bytes: the same events.
  {
    auto c = make();
    Command cmd;
    c->start_command(cmd);
    std::vector<Summary> split;
    std::size_t tags = 0;
    Splitter r(seed);
    std::size_t off = 0;
    CodecStats before;
    while (off < n) {
      std::size_t len = 1 + r.next() % 64;
      if (len > n - off) len = n - off;
      feed_all(t, *c, s + off, len, &split, tags);
      off += len;
      check_stats(t, c->stats(), before, off);
      before = c->stats();
    }
    check(split.size() == whole.size(), t, "split decoding gives as many events as whole decoding");
    for (std::size_t i = 0; i < split.size(); ++i)
      check(split[i].same(whole[i]), t, "split decoding gives the same events as whole decoding");
  }
  // 3. Chunks with idle gaps and the odd reset (reconnect): invariants only.
  {
    auto c = make();
    Command cmd;
    for (std::size_t i = 0; i < c->setup_steps(); ++i) c->setup_command(i, cmd);
    c->start_command(cmd);
    std::size_t tags = 0;
    Splitter r(seed ^ 0xA5u);
    std::size_t off = 0;
    CodecStats before;
    while (off < n) {
      const uint32_t x = r.next();
      std::size_t len = 1 + x % 48;
      if (len > n - off) len = n - off;
      feed_all(t, *c, s + off, len, nullptr, tags);
      off += len;
      if ((x >> 8) % 4 == 0) {
        c->on_idle();
        drain(t, *c, nullptr, tags);
        check(c->buffered() == 0 || std::string_view(t) == "hid" || std::string_view(t) == "tsl", t,
              "after on_idle() and a drain no partial frame is held");
      }
      if ((x >> 12) % 32 == 0) {
        c->reset();
        check(c->buffered() == 0, t, "reset() drops the buffered bytes");
      }
      check_stats(t, c->stats(), before, off);
      before = c->stats();
    }
  }
  return 0;
}

std::unique_ptr<ReaderCodec> make_tm() {
  return std::make_unique<drivers::rfid::tm::ThingMagicCodec>();
}
std::unique_ptr<ReaderCodec> make_r2000() {
  return std::make_unique<drivers::rfid::r2000::R2000Codec>();
}
std::unique_ptr<ReaderCodec> make_tsl() { return std::make_unique<drivers::rfid::tsl::TslCodec>(); }
std::unique_ptr<ReaderCodec> make_chafon() {
  return std::make_unique<drivers::rfid::chafon::ChafonCodec>();
}

}  // namespace

int fuzz_thingmagic(const uint8_t* data, std::size_t size) {
  return run_stream("thingmagic", make_tm, data, size);
}
int fuzz_r2000(const uint8_t* data, std::size_t size) {
  return run_stream("r2000", make_r2000, data, size);
}
int fuzz_tsl(const uint8_t* data, std::size_t size) {
  return run_stream("tsl", make_tsl, data, size);
}
int fuzz_chafon(const uint8_t* data, std::size_t size) {
  return run_stream("chafon", make_chafon, data, size);
}

// HID: message-oriented; the codec answers reports to the requests it sent (inventory, then
// "next tag" polls), so the harness plays the driver: start_command, then pending_command after
// every report. Input: byte 0 flags (bit 0: call on_idle between reports), then {len, report}.
int fuzz_hid(const uint8_t* data, std::size_t size) {
  static const char* const kT = "hid";
  if (size < 1) return 0;
  const bool idle = (data[0] & 1) != 0;
  drivers::rfid::hid::FongwahHidCodec c;
  Command cmd;
  c.setup_command(0, cmd);
  c.start_command(cmd);
  std::size_t off = 1;
  std::size_t tags = 0;
  uint64_t fed = 0;
  CodecStats before;
  while (off < size) {
    std::size_t len = data[off++];
    if (len > size - off) len = size - off;
    const std::size_t k = c.feed(data + off, len);
    check(k <= len, kT, "feed() takes at most one report");
    fed += len;
    off += len;
    drain(kT, c, nullptr, tags);
    if (c.pending_command(cmd)) {
      check(cmd.len <= Command::kMax, kT, "a command fits its buffer");
    }
    if (idle) c.on_idle();
    check_stats(kT, c.stats(), before, fed);
    before = c.stats();
    check(tags <= fed, kT, "tag events <= bytes fed");
  }
  return 0;
}

}  // namespace hips::fuzz
