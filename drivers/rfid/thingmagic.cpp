#include "drivers/rfid/thingmagic.hpp"

#include <algorithm>
#include <cmath>

namespace hips::readers::tm {
namespace {

uint16_t be16(const uint8_t* p) { return static_cast<uint16_t>((p[0] << 8) | p[1]); }

// Opcodes a module sends (replies we may provoke plus the unsolicited ones). Checking the OP
// as Mercury API's receiver does keeps a stray 0xFF in noise from posing as a long frame.
bool known_response_op(uint8_t op) {
  switch (op) {
    case 0x03: case 0x04: case 0x06: case 0x0C: case 0x10: case 0x21: case 0x22: case 0x24:
    case 0x28: case 0x29: case 0x2A: case 0x2F: case 0x61: case 0x62: case 0x63: case 0x67:
    case 0x68: case 0x6A: case 0x91: case 0x92: case 0x93: case 0x95: case 0x97: case 0x98:
    case 0x9A: case 0x9B: case 0x9D:
      return true;
    default:
      return false;
  }
}

void fill(uint8_t op, const uint8_t* data, std::size_t n, Command& out) {
  out.len = static_cast<uint16_t>(encode(op, data, n, out.bytes.data(), out.bytes.size()));
  out.reply_op = op;
}

// Tag record after the 6-byte header (option, search flags, metadata flags, response type),
// fields in metadata-bit order (TMR_SR_parseMetadataOnly).
bool parse_tag_record(uint16_t meta, const uint8_t* d, std::size_t n, ReaderEvent& out) {
  std::size_t o = 0;
  auto need = [&](std::size_t k) { return o + k <= n; };
  // Bits above GPIO (brand id, tag type, ...) have layouts we do not know: refuse the record
  // rather than misplace the EPC.
  if ((meta & ~0x01FFu) != 0) return false;
  if ((meta & 0x0001) != 0) {
    if (!need(1)) return false;
    out.read_count = d[o];
    o += 1;
  }
  if ((meta & 0x0002) != 0) {
    if (!need(1)) return false;
    out.tag.rssi_dbm = static_cast<double>(static_cast<int8_t>(d[o]));
    o += 1;
  }
  if ((meta & 0x0004) != 0) {
    if (!need(1)) return false;
    // High nibble = TX port, low = RX port; monostatic modules report both equal. The RX port
    // is the one that heard the tag, so it is the antenna we report.
    const int rx = d[o] & 0x0F;
    out.tag.antenna = rx == 0 ? -1 : rx;
    o += 1;
  }
  if ((meta & 0x0008) != 0) {
    if (!need(3)) return false;
    out.freq_khz = static_cast<int32_t>((d[o] << 16) | (d[o + 1] << 8) | d[o + 2]);
    o += 3;
  }
  if ((meta & 0x0010) != 0) {
    if (!need(4)) return false;
    out.reader_ts_ms = static_cast<int64_t>((static_cast<uint32_t>(d[o]) << 24) |
                                            (static_cast<uint32_t>(d[o + 1]) << 16) |
                                            (static_cast<uint32_t>(d[o + 2]) << 8) | d[o + 3]);
    o += 4;
  }
  if ((meta & 0x0020) != 0) {
    if (!need(2)) return false;
    out.phase_deg = be16(d + o);
    o += 2;
  }
  if ((meta & 0x0040) != 0) {
    if (!need(1)) return false;
    o += 1;  // protocol id
  }
  if ((meta & 0x0080) != 0) {
    if (!need(2)) return false;
    const std::size_t bytes = (static_cast<std::size_t>(be16(d + o)) + 7) / 8;
    o += 2;
    if (!need(bytes)) return false;
    o += bytes;
  }
  if ((meta & 0x0100) != 0) {
    if (!need(1)) return false;
    o += 1;  // GPIO state
  }
  if (!need(2)) return false;
  const std::size_t epc_field = be16(d + o) / 8u;  // bits: PC [+XPC] + EPC + tag CRC
  o += 2;
  if (o + epc_field != n) return false;
  std::size_t rem = epc_field;
  if (rem < 2) return false;
  const uint16_t pc = be16(d + o);
  o += 2;
  rem -= 2;
  if ((pc & 0x0200) != 0) {  // XI: an XPC_W1 follows (and an XPC_W2 if its bit 15 is set)
    if (rem < 2) return false;
    const uint16_t w1 = be16(d + o);
    o += 2;
    rem -= 2;
    if ((w1 & 0x8000) != 0) {
      if (rem < 2) return false;
      o += 2;
      rem -= 2;
    }
  }
  if (rem < 2) return false;  // tag CRC missing: the PC claimed words that are not there
  const std::size_t epc_len = rem - 2;
  return epc_from_bytes(d + o, epc_len, out.tag.epc);
}

}  // namespace

uint16_t crc(const uint8_t* p, std::size_t n) {
  uint16_t c = 0xFFFF;
  for (std::size_t i = 0; i < n; ++i) {
    for (int b = 7; b >= 0; --b) {
      const bool top = (c & 0x8000) != 0;
      c = static_cast<uint16_t>((c << 1) | ((p[i] >> b) & 1));
      if (top) c = static_cast<uint16_t>(c ^ 0x1021);
    }
  }
  return c;
}

std::size_t encode(uint8_t op, const uint8_t* data, std::size_t n, uint8_t* out,
                   std::size_t cap) {
  if (n > kMaxLen || cap < n + 5) return 0;
  out[0] = kSoh;
  out[1] = static_cast<uint8_t>(n);
  out[2] = op;
  for (std::size_t i = 0; i < n; ++i) out[3 + i] = data[i];
  const uint16_t c = crc(out + 1, n + 2);
  out[3 + n] = static_cast<uint8_t>(c >> 8);
  out[4 + n] = static_cast<uint8_t>(c & 0xFF);
  return n + 5;
}

std::size_t encode_response(uint8_t op, uint16_t status, const uint8_t* data, std::size_t n,
                            uint8_t* out, std::size_t cap) {
  if (n > kMaxLen || cap < n + 7) return 0;
  out[0] = kSoh;
  out[1] = static_cast<uint8_t>(n);
  out[2] = op;
  out[3] = static_cast<uint8_t>(status >> 8);
  out[4] = static_cast<uint8_t>(status & 0xFF);
  for (std::size_t i = 0; i < n; ++i) out[5 + i] = data[i];
  const uint16_t c = crc(out + 1, n + 4);
  out[5 + n] = static_cast<uint8_t>(c >> 8);
  out[6 + n] = static_cast<uint8_t>(c & 0xFF);
  return n + 7;
}

void cmd_version(Command& out) { fill(kOpVersion, nullptr, 0, out); }
void cmd_boot_firmware(Command& out) { fill(kOpBootFirmware, nullptr, 0, out); }
void cmd_get_current_program(Command& out) { fill(kOpGetCurrentProgram, nullptr, 0, out); }
void cmd_set_tag_protocol_gen2(Command& out) {
  const uint8_t d[] = {0x00, 0x05};
  fill(kOpSetTagProtocol, d, sizeof d, out);
}
void cmd_set_region(uint8_t region, Command& out) { fill(kOpSetRegion, &region, 1, out); }
void cmd_set_read_tx_power(int16_t centi_dbm, Command& out) {
  const auto u = static_cast<uint16_t>(centi_dbm);
  const uint8_t d[] = {static_cast<uint8_t>(u >> 8), static_cast<uint8_t>(u & 0xFF)};
  fill(kOpSetReadTxPower, d, sizeof d, out);
}
void cmd_get_read_tx_power(uint8_t option, Command& out) {
  fill(kOpGetReadTxPower, &option, 1, out);
}
void cmd_set_antenna_port(uint8_t tx, uint8_t rx, Command& out) {
  const uint8_t d[] = {tx, rx};
  fill(kOpSetAntennaPort, d, sizeof d, out);
}
void cmd_disable_read_filter(Command& out) {
  const uint8_t d[] = {0x01, 0x0C, 0x00};
  fill(kOpSetReaderOptionalParams, d, sizeof d, out);
}
void cmd_start_continuous(uint16_t metadata_flags, uint16_t on_time_ms, Command& out) {
  const uint8_t d[] = {
      0x00, 0x00,  // timeout 0: run until stopped
      0x01,        // TM option: start continuous reading
      kOpReadTagIdMultiple,
      0x00, 0x00,  // search flags of the 0x2F wrapper
      0x05,        // protocol Gen2
      0x07,        // length of the embedded command after its opcode
      kOpReadTagIdMultiple,
      0x10,        // singulation option: metadata flags follow
      0x00, 0x1B,  // LARGE_TAG_POPULATION | TAG_STREAMING | CONFIGURED_LIST
      static_cast<uint8_t>(on_time_ms >> 8), static_cast<uint8_t>(on_time_ms & 0xFF),
      static_cast<uint8_t>(metadata_flags >> 8), static_cast<uint8_t>(metadata_flags & 0xFF),
  };
  fill(kOpMultiProtocolTagOp, d, sizeof d, out);
}
void cmd_stop_continuous(Command& out) {
  const uint8_t d[] = {0x00, 0x00, 0x02};
  fill(kOpMultiProtocolTagOp, d, sizeof d, out);
}
void cmd_read_single(uint16_t timeout_ms, Command& out) {
  const uint8_t d[] = {static_cast<uint8_t>(timeout_ms >> 8),
                       static_cast<uint8_t>(timeout_ms & 0xFF)};
  fill(kOpReadTagIdSingle, d, sizeof d, out);
}

bool decode_version(const uint8_t* data, std::size_t n, VersionInfo& out) {
  if (n < 20) return false;
  for (int i = 0; i < 4; ++i) {
    out.bootloader[i] = data[i];
    out.hardware[i] = data[4 + i];
    out.fw_date[i] = data[8 + i];
    out.fw_version[i] = data[12 + i];
  }
  out.protocols = (static_cast<uint32_t>(data[16]) << 24) | (static_cast<uint32_t>(data[17]) << 16) |
                  (static_cast<uint32_t>(data[18]) << 8) | data[19];
  return true;
}

bool decode_read_tx_power(const uint8_t* data, std::size_t n, TxPower& out) {
  if (n < 3) return false;
  out.option = data[0];
  out.current_cdbm = static_cast<int16_t>(be16(data + 1));
  out.has_limits = n >= 7;
  if (out.has_limits) {
    out.max_cdbm = static_cast<int16_t>(be16(data + 3));
    out.min_cdbm = static_cast<int16_t>(be16(data + 5));
  }
  return true;
}

ThingMagicCodec::ThingMagicCodec(ThingMagicSettings settings) : settings_(settings) {}

void ThingMagicCodec::reset() {
  FramedCodec::reset();
  in_bootloader_ = false;
}

bool ThingMagicCodec::next(ReaderEvent& out) {
  const auto check = [](const uint8_t* p, std::size_t size) {
    if (p[0] != kSoh) return FrameVerdict::hunt(p, size, kSoh);
    if (size < 3) return FrameVerdict::wait(size);
    const uint8_t len = p[1];
    if (len > kMaxLen) return FrameVerdict::reject(&CodecStats::length_errors);
    if (!known_response_op(p[2])) return FrameVerdict::skip();
    const std::size_t total = static_cast<std::size_t>(len) + 7;
    if (size < total) return FrameVerdict::wait();
    const uint16_t want = crc(p + 1, static_cast<std::size_t>(len) + 4);
    if (want != be16(p + len + 5)) return FrameVerdict::reject(&CodecStats::checksum_errors);
    return FrameVerdict::frame(total);
  };
  return next_event(out, check, decode_frame);
}

bool ThingMagicCodec::decode_frame(const uint8_t* f, std::size_t len, ReaderEvent& out) {
  if (len < 7 || f[1] + 7u != len) return false;
  const uint8_t op = f[2];
  const uint16_t status = be16(f + 3);
  const uint8_t* d = f + 5;
  const std::size_t n = f[1];
  out.op = op;
  out.status = status;
  out.ok = status == kStatusOk;
  out.set_data(d, n);
  switch (op) {
    case kOpReadTagIdMultiple:
      if (status == kStatusNoTagsFound && n == 0) {
        out.kind = EventKind::kKeepAlive;
        return true;
      }
      if (status != kStatusOk) {  // 0x0504 temperature, 0x0505 return loss, errors
        out.kind = EventKind::kNotice;
        return true;
      }
      if (n >= 6 && (d[0] & 0x10) != 0) {
        const uint16_t meta = be16(d + 3);
        const uint8_t type = d[5];
        if (type == 0x01) {
          out.kind = EventKind::kTag;
          return parse_tag_record(meta, d + 6, n - 6, out);
        }
        out.kind = EventKind::kNotice;  // 0x02 stats record, 0x00 end of stream
        return true;
      }
      out.kind = EventKind::kReply;  // e.g. stop-after-N summary
      return true;
    case kOpReadTagIdSingle:
      if (status == kStatusOk && n >= 4) {  // EPC + tag CRC (PC not returned)
        out.kind = EventKind::kTag;
        return epc_from_bytes(d, n - 2, out.tag.epc);
      }
      out.kind = EventKind::kReply;
      return true;
    case kOpBootFirmware:
      out.kind = EventKind::kReboot;
      return true;
    case kOpAutonomousNotice:
      out.kind = EventKind::kNotice;
      return true;
    default:
      out.kind = EventKind::kReply;
      return true;
  }
}

bool ThingMagicCodec::setup_command(std::size_t step, Command& out) {
  switch (step) {
    case 0: {
      // A module left in continuous reading (our process restarted, the module did not)
      // answers little but STOP, so the probe is STOP + VERSION in one write; the STOP's
      // answer (or error) is ignored, the VERSION reply marks the module present.
      Command stop;
      cmd_stop_continuous(stop);
      cmd_version(out);
      Command both;
      std::copy(stop.bytes.begin(), stop.bytes.begin() + stop.len, both.bytes.begin());
      std::copy(out.bytes.begin(), out.bytes.begin() + out.len, both.bytes.begin() + stop.len);
      both.len = static_cast<uint16_t>(stop.len + out.len);
      both.reply_op = kOpVersion;
      out = both;
      return true;
    }
    case 1:
      cmd_get_current_program(out);
      return true;
    case 2:
      // Official connect sequence: leave the bootloader only if we are in it (tag commands
      // return 0x0101 until BOOT_FIRMWARE).
      if (!in_bootloader_) return false;
      cmd_boot_firmware(out);
      return true;
    case 3:
      cmd_set_tag_protocol_gen2(out);
      return true;
    case 4:
      if (settings_.region < 0 || settings_.region > 0xFF) return false;
      cmd_set_region(static_cast<uint8_t>(settings_.region), out);
      return true;
    case 5: {
      if (!std::isfinite(settings_.power_dbm)) return false;
      const double c = std::round(settings_.power_dbm * 100.0);
      if (c < -32768.0 || c > 32767.0) return false;
      cmd_set_read_tx_power(static_cast<int16_t>(c), out);
      return true;
    }
    case 6:
      if (settings_.antenna < 1 || settings_.antenna > 15) return false;
      cmd_set_antenna_port(static_cast<uint8_t>(settings_.antenna),
                           static_cast<uint8_t>(settings_.antenna), out);
      return true;
    case 7:
      cmd_disable_read_filter(out);
      return true;
    default:
      return false;
  }
}

void ThingMagicCodec::on_setup_reply(std::size_t step, const ReaderEvent& reply) {
  if (step == 1 && reply.ok && reply.data_len >= 1) in_bootloader_ = (reply.data[0] & 0x03) == 1;
  if (step == 2) in_bootloader_ = false;
}

void ThingMagicCodec::start_command(Command& out) {
  cmd_start_continuous(settings_.metadata, settings_.on_time_ms, out);
}

bool ThingMagicCodec::stop_command(Command& out) {
  cmd_stop_continuous(out);
  return true;
}

// Continuous reading has no rounds: the module streams until stopped. A stopped stream is
// caught by the stall timeout (keep-alives arrive about once a second while it runs).
bool ThingMagicCodec::ends_round(const ReaderEvent& ev) const {
  (void)ev;
  return false;
}

}  // namespace hips::readers::tm
