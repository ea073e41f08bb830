#include "drivers/rfid/thingmagic.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace hips::drivers::rfid::tm {
namespace {

struct RegionName {
  const char* name;
  int code;
};

constexpr RegionName kRegions[] = {
    {"na", kRegionNa},     {"eu", kRegionEu},   {"kr", kRegionKr},   {"in", kRegionIn},
    {"jp", kRegionJp},     {"prc", kRegionPrc}, {"eu3", kRegionEu3}, {"kr2", kRegionKr2},
    {"au", kRegionAu},     {"nz", kRegionNz},   {"na2", kRegionNa2}, {"na3", kRegionNa3},
    {"open", kRegionOpen},
};

// Regions per family (the modules' user guides; the Nano has the reduced-FCC NA2/NA3 instead
// of NA and ETSI EU3 instead of the old EU/EU2 codes).
constexpr int kNanoRegions[] = {kRegionNa2, kRegionNa3, kRegionEu3, kRegionIn, kRegionKr2,
                                kRegionPrc, kRegionJp,  kRegionAu,  kRegionNz, kRegionOpen};
constexpr int kMicroRegions[] = {kRegionNa,  kRegionEu3, kRegionIn, kRegionJp,  kRegionKr2,
                                 kRegionPrc, kRegionAu,  kRegionNz, kRegionOpen};
constexpr int kM6eRegions[] = {kRegionNa,  kRegionEu,  kRegionKr,  kRegionIn, kRegionJp,
                               kRegionPrc, kRegionEu3, kRegionKr2, kRegionAu, kRegionNz,
                               kRegionNa2, kRegionNa3, kRegionOpen};

struct RegionSet {
  const int* codes;
  std::size_t n;
};

RegionSet regions_of(ModuleFamily f) {
  switch (f) {
    case ModuleFamily::kNano: return {kNanoRegions, std::size(kNanoRegions)};
    case ModuleFamily::kMicro: return {kMicroRegions, std::size(kMicroRegions)};
    case ModuleFamily::kM6e: return {kM6eRegions, std::size(kM6eRegions)};
    case ModuleFamily::kUnknown: break;
  }
  return {nullptr, 0};
}

constexpr int64_t kBootWaitUs = 1'500'000;  ///< BOOT_FIRMWARE: the application takes up to ~1 s
constexpr int64_t kStepWaitUs = 1'000'000;  ///< every step after the probe (a module still booting)

uint16_t be16(const uint8_t* p) { return static_cast<uint16_t>((p[0] << 8) | p[1]); }

// Opcodes a module sends (replies we may provoke plus the unsolicited ones). Checking the OP
// as Mercury API's receiver does keeps a stray 0xFF in noise from posing as a long frame.
bool known_response_op(uint8_t op) {
  switch (op) {
    case 0x03:
    case 0x04:
    case 0x06:
    case 0x0C:
    case 0x10:
    case 0x21:
    case 0x22:
    case 0x24:
    case 0x28:
    case 0x29:
    case 0x2A:
    case 0x2F:
    case 0x61:
    case 0x62:
    case 0x63:
    case 0x67:
    case 0x68:
    case 0x6A:
    case 0x91:
    case 0x92:
    case 0x93:
    case 0x95:
    case 0x97:
    case 0x98:
    case 0x9A:
    case 0x9B:
    case 0x9D: return true;
    default: return false;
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

bool region_code(std::string_view name, int& code) {
  for (const RegionName& r : kRegions) {
    if (name == r.name) {
      code = r.code;
      return true;
    }
  }
  return false;
}

const char* region_name(int code) {
  for (const RegionName& r : kRegions)
    if (r.code == code) return r.name;
  return "?";
}

ModuleFamily family_of(uint8_t hardware0) {
  switch (hardware0) {
    case 0x18: return ModuleFamily::kM6e;
    case 0x20: return ModuleFamily::kMicro;
    case 0x30: return ModuleFamily::kNano;
    default: return ModuleFamily::kUnknown;
  }
}

const char* family_name(ModuleFamily f) {
  switch (f) {
    case ModuleFamily::kM6e: return "M6e";
    case ModuleFamily::kMicro: return "M6e Micro";
    case ModuleFamily::kNano: return "M6e Nano";
    case ModuleFamily::kUnknown: break;
  }
  return "ThingMagic";
}

bool family_has_region(ModuleFamily f, int code) {
  const RegionSet set = regions_of(f);
  if (set.codes == nullptr) return true;
  return std::find(set.codes, set.codes + set.n, code) != set.codes + set.n;
}

int family_equivalent_region(ModuleFamily f, int code) {
  struct Alt {
    int code;
    int alt[2];
  };
  static constexpr Alt kAlts[] = {
      {kRegionEu, {kRegionEu3, -1}},         {kRegionEu3, {kRegionEu, -1}},
      {kRegionNa, {kRegionNa2, kRegionNa3}}, {kRegionNa2, {kRegionNa, kRegionNa3}},
      {kRegionNa3, {kRegionNa2, kRegionNa}}, {kRegionKr, {kRegionKr2, -1}},
      {kRegionKr2, {kRegionKr, -1}},
  };
  for (const Alt& a : kAlts) {
    if (a.code != code) continue;
    for (int c : a.alt)
      if (c >= 0 && family_has_region(f, c)) return c;
  }
  return -1;
}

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

std::size_t encode(uint8_t op, const uint8_t* data, std::size_t n, uint8_t* out, std::size_t cap) {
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
void cmd_set_baud_rate(uint32_t baud, Command& out) {
  const uint8_t d[] = {static_cast<uint8_t>(baud >> 24), static_cast<uint8_t>(baud >> 16),
                       static_cast<uint8_t>(baud >> 8), static_cast<uint8_t>(baud)};
  fill(kOpSetBaudRate, d, sizeof d, out);
}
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
      0x00,
      0x00,  // timeout 0: run until stopped
      0x01,  // TM option: start continuous reading
      kOpReadTagIdMultiple,
      0x00,
      0x00,  // search flags of the 0x2F wrapper
      0x05,  // protocol Gen2
      0x07,  // length of the embedded command after its opcode
      kOpReadTagIdMultiple,
      0x10,  // singulation option: metadata flags follow
      0x00,
      0x1B,  // LARGE_TAG_POPULATION | TAG_STREAMING | CONFIGURED_LIST
      static_cast<uint8_t>(on_time_ms >> 8),
      static_cast<uint8_t>(on_time_ms & 0xFF),
      static_cast<uint8_t>(metadata_flags >> 8),
      static_cast<uint8_t>(metadata_flags & 0xFF),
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
  out.protocols = (static_cast<uint32_t>(data[16]) << 24) |
                  (static_cast<uint32_t>(data[17]) << 16) | (static_cast<uint32_t>(data[18]) << 8) |
                  data[19];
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
  family_ = ModuleFamily::kUnknown;
  hardware0_ = 0;
  link_baud_ = wanted_baud_ = baud_change_ = 0;
  refusal_[0] = '\0';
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
    case kOpBootFirmware: out.kind = EventKind::kReboot; return true;
    case kOpAutonomousNotice: out.kind = EventKind::kNotice; return true;
    default: out.kind = EventKind::kReply; return true;
  }
}

bool ThingMagicCodec::setup_command(std::size_t step, Command& out) {
  switch (step) {
    case kProbe: {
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
    case kProgram: cmd_get_current_program(out); return true;
    case kBoot:
      // Official connect sequence: leave the bootloader only if we are in it (tag commands
      // return 0x0101 until BOOT_FIRMWARE).
      if (!in_bootloader_) return false;
      cmd_boot_firmware(out);
      return true;
    case kBaud:
      // Found at another rate than configured: bring the module to the configured one.
      if (link_baud_ <= 0 || wanted_baud_ <= 0 || link_baud_ == wanted_baud_) return false;
      cmd_set_baud_rate(static_cast<uint32_t>(wanted_baud_), out);
      return true;
    case kProtocol: cmd_set_tag_protocol_gen2(out); return true;
    case kRegion: return region_command(out);
    case kPower: {
      if (!std::isfinite(settings_.power_dbm)) return false;
      const double c = std::round(settings_.power_dbm * 100.0);
      if (c < -32768.0 || c > 32767.0) return false;
      cmd_set_read_tx_power(static_cast<int16_t>(c), out);
      return true;
    }
    case kAntenna:
      if (settings_.antenna < 1 || settings_.antenna > 15) return false;
      cmd_set_antenna_port(static_cast<uint8_t>(settings_.antenna),
                           static_cast<uint8_t>(settings_.antenna), out);
      return true;
    case kReadFilter: cmd_disable_read_filter(out); return true;
    default: return false;
  }
}

// SET_REGION only for a region the module's family has; otherwise refuse with the region it
// has instead (transmitting in a region the module lacks is what the module refuses anyway).
bool ThingMagicCodec::region_command(Command& out) {
  const int code = settings_.region;
  if (code < 0 || code > 0xFF) return false;
  if (!family_has_region(family_, code)) {
    const int alt = family_equivalent_region(family_, code);
    int n = std::snprintf(refusal_, sizeof refusal_,
                          "rfid.region: '%s' (0x%02X) is not a region of the %s (hardware 0x%02X)",
                          region_name(code), code, family_name(family_), hardware0_);
    if (n > 0 && static_cast<std::size_t>(n) < sizeof refusal_) {
      if (alt >= 0) {
        std::snprintf(refusal_ + n, sizeof refusal_ - static_cast<std::size_t>(n),
                      "; its region there is '%s' (0x%02X)", region_name(alt), alt);
      } else {
        std::snprintf(refusal_ + n, sizeof refusal_ - static_cast<std::size_t>(n),
                      "; see drivers/rfid/README.md for its regions");
      }
    }
    return false;
  }
  cmd_set_region(static_cast<uint8_t>(code), out);
  return true;
}

void ThingMagicCodec::note_version(const ReaderEvent& reply) {
  VersionInfo v{};
  if (!reply.ok || !decode_version(reply.data.data(), reply.data_len, v)) return;
  hardware0_ = v.hardware[0];
  family_ = family_of(hardware0_);
}

void ThingMagicCodec::on_setup_reply(std::size_t step, const ReaderEvent& reply) {
  switch (step) {
    case kProbe: note_version(reply); break;
    case kProgram:
      if (reply.ok && reply.data_len >= 1) in_bootloader_ = (reply.data[0] & 0x03) == 1;
      break;
    case kBoot:
      in_bootloader_ = false;
      note_version(reply);  // BOOT_FIRMWARE answers with the application's version block
      break;
    case kBaud:
      if (reply.ok) baud_change_ = wanted_baud_;
      break;
    case kRegion:
      if (!reply.ok) {
        std::snprintf(refusal_, sizeof refusal_,
                      "rfid.region: the %s refused SET_REGION '%s' (0x%02X): status 0x%04X%s",
                      family_name(family_), region_name(settings_.region), settings_.region,
                      reply.status,
                      reply.status == kStatusInvalidRegion ? " (invalid region)" : "");
      }
      break;
    default: break;
  }
}

int64_t ThingMagicCodec::setup_reply_timeout_us(std::size_t step) const {
  if (step == kProbe) return 0;
  return step == kBoot ? kBootWaitUs : kStepWaitUs;
}

std::size_t ThingMagicCodec::probe_bauds(const int*& rates) const {
  rates = kProbeBauds;
  return std::size(kProbeBauds);
}

void ThingMagicCodec::on_link_baud(int found, int wanted) {
  link_baud_ = found;
  wanted_baud_ = wanted;
}

int ThingMagicCodec::take_baud_change() {
  const int b = baud_change_;
  baud_change_ = 0;
  return b;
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

}  // namespace hips::drivers::rfid::tm
