#include "drivers/rfid/chafon.hpp"

namespace hips::drivers::rfid::chafon {
namespace {

// Reply commands we decode or provoke; without a start byte this is the main guard against
// noise posing as a length byte.
bool known_cmd(uint8_t cmd) {
  switch (cmd) {
    case 0x01:
    case 0x02:
    case 0x03:
    case 0x21:
    case 0x22:
    case 0x24:
    case 0x25:
    case 0x2F:
    case 0x35:
    case 0x36:
    case 0x76:
    case 0xEE: return true;
    default: return false;
  }
}

void fill(uint8_t addr, uint8_t cmd, const uint8_t* data, std::size_t n, Command& out) {
  encode_command(encode, addr, cmd, data, n, out);
}

// Walks the tag records of an inventory reply; sink(epc_ptr, epc_len, rssi or -1).
// Returns the number of records or -1 unless the layout consumes `n` bytes exactly.
template <typename Sink>
int walk(bool v288, const uint8_t* d, std::size_t n, int& antenna, Sink&& sink) {
  std::size_t o = 0;
  antenna = -1;
  if (v288) {
    if (n < 2) return -1;
    const uint8_t mask = d[0];
    // Antenna bitmap 1/2/4/8 = antenna 1..4.
    antenna = mask == 1 ? 1 : mask == 2 ? 2 : mask == 4 ? 3 : mask == 8 ? 4 : -1;
    o = 1;
  }
  if (o >= n) return -1;
  const int num = d[o++];
  for (int i = 0; i < num; ++i) {
    if (o >= n) return -1;
    const std::size_t len = d[o++];
    const std::size_t rec = len + (v288 ? 1u : 0u);
    if (len == 0 || o + rec > n) return -1;
    sink(d + o, len, v288 ? static_cast<int>(d[o + len]) : -1);
    o += rec;
  }
  return o == n ? num : -1;
}

}  // namespace

uint16_t crc(const uint8_t* p, std::size_t n) {
  uint16_t c = 0xFFFF;
  for (std::size_t i = 0; i < n; ++i) {
    c = static_cast<uint16_t>(c ^ p[i]);
    for (int b = 0; b < 8; ++b)
      c = (c & 1) != 0 ? static_cast<uint16_t>((c >> 1) ^ 0x8408) : static_cast<uint16_t>(c >> 1);
  }
  return c;
}

std::size_t encode(uint8_t addr, uint8_t cmd, const uint8_t* data, std::size_t n, uint8_t* out,
                   std::size_t cap) {
  if (n > 250 || cap < n + 5) return 0;
  out[0] = static_cast<uint8_t>(n + 4);
  out[1] = addr;
  out[2] = cmd;
  for (std::size_t i = 0; i < n; ++i) out[3 + i] = data[i];
  const uint16_t c = crc(out, n + 3);
  out[3 + n] = static_cast<uint8_t>(c & 0xFF);
  out[4 + n] = static_cast<uint8_t>(c >> 8);
  return n + 5;
}

void cmd_get_reader_info(uint8_t addr, Command& out) {
  fill(addr, kCmdGetReaderInfo, nullptr, 0, out);
}
void cmd_inventory_18(uint8_t addr, Command& out) { fill(addr, kCmdInventory, nullptr, 0, out); }
void cmd_inventory_288(uint8_t addr, const uint8_t (&params)[5], Command& out) {
  fill(addr, kCmdInventory, params, 5, out);
}

ChafonCodec::ChafonCodec(ChafonSettings settings) : settings_(settings) {}

void ChafonCodec::reset() {
  FramedCodec::reset();
  queue_.clear();
}

bool ChafonCodec::next(ReaderEvent& out) {
  // No start byte: a frame start is a plausible LEN followed by a known CMD.
  const auto check = [](const uint8_t* p, std::size_t size) {
    const std::size_t len = p[0];
    if (len < 5) return FrameVerdict::skip();  // ADR CMD STATUS CRC CRC at least
    if (size < 3) return FrameVerdict::wait();
    if (!known_cmd(p[2])) return FrameVerdict::skip();
    const std::size_t total = len + 1;
    if (size < total) return FrameVerdict::wait();
    const uint16_t c = crc(p, total - 2);
    if ((c & 0xFF) != p[total - 2] || (c >> 8) != p[total - 1]) {
      return FrameVerdict::reject(&CodecStats::checksum_errors);
    }
    return FrameVerdict::frame(total);
  };
  // One frame can carry many events: decode it into the queue, then drain the queue.
  const auto on_frame = [this](const uint8_t* f, std::size_t len) {
    if (!decode_frame(f, len)) ++rx_.stats().bad_records;
    return true;
  };
  for (;;) {
    if (queue_.pop(out)) return true;
    if (!rx_.next(check, on_frame)) return false;
  }
}

bool ChafonCodec::decode_frame(const uint8_t* f, std::size_t len) {
  const uint8_t cmd = f[2];
  const uint8_t status = f[3];
  const uint8_t* d = f + 4;
  const std::size_t n = len - 6;  // data between STATUS and CRC
  if (cmd != kCmdInventory) {
    ReaderEvent ev;
    ev.kind = EventKind::kReply;
    ev.op = cmd;
    ev.status = status;
    ev.ok = status == 0x00;
    ev.set_data(d, n);
    return queue_.push(ev);
  }
  const bool tags_ok = status == kStatusComplete || status == kStatusTimeout ||
                       status == kStatusMoreFrames || status == kStatusMemoryExceeded;
  if (tags_ok && n > 0) {
    int antenna = -1;
    int got = -1;
    auto count_only = [](const uint8_t*, std::size_t, int) {};
    bool v288 = settings_.variant != Variant::k18;
    if (settings_.variant == Variant::kAuto) {
      v288 = walk(true, d, n, antenna, count_only) >= 0;
      if (!v288 && walk(false, d, n, antenna, count_only) < 0) return false;
    }
    got = walk(v288, d, n, antenna, [&](const uint8_t* e, std::size_t el, int rssi) {
      ReaderEvent ev;
      ev.kind = EventKind::kTag;
      ev.op = cmd;
      ev.status = status;
      ev.tag.antenna = antenna;
      ev.rssi_raw = rssi;  // scale not documented for this family: dBm stays unknown (NaN)
      if (!epc_from_bytes(e, el, ev.tag.epc) || !queue_.push(ev)) ++rx_.stats().bad_records;
    });
    if (got < 0) return false;
  }
  if (status != kStatusMoreFrames) {
    ReaderEvent end;
    end.kind = EventKind::kReply;
    end.op = cmd;
    end.status = status;
    end.ok = tags_ok;
    queue_.push(end);
  }
  return true;
}

bool ChafonCodec::setup_command(std::size_t step, Command& out) {
  if (step != 0) return false;
  cmd_get_reader_info(settings_.address, out);
  return true;
}

void ChafonCodec::start_command(Command& out) {
  if (settings_.variant == Variant::k288) {
    const uint8_t params[5] = {0x01, 0x00, 0x00, 0x80, 0x0A};
    cmd_inventory_288(settings_.address, params, out);
  } else {
    cmd_inventory_18(settings_.address, out);
  }
}

}  // namespace hips::drivers::rfid::chafon
