#include "drivers/rfid/r2000.hpp"

#include <algorithm>

namespace hips::drivers::rfid::r2000 {
namespace {

uint16_t be16(const uint8_t* p) { return static_cast<uint16_t>((p[0] << 8) | p[1]); }

// Commands of the vendor set are 0x60..0x9F; anything else after an A0 is taken as noise.
bool plausible_cmd(uint8_t cmd) { return cmd >= 0x60 && cmd <= 0x9F; }

// "Get" commands answer with data and no status byte.
bool is_get_command(uint8_t cmd) {
  switch (cmd) {
    case 0x63:
    case 0x72:
    case 0x75:
    case 0x77:
    case 0x79:
    case 0x7B:
    case 0x7E: return true;
    default: return false;
  }
}

void fill(uint8_t addr, uint8_t cmd, const uint8_t* data, std::size_t n, Command& out) {
  encode_command(encode, addr, cmd, data, n, out);
}

}  // namespace

uint8_t checksum(const uint8_t* p, std::size_t n) {
  unsigned sum = 0;
  for (std::size_t i = 0; i < n; ++i) sum += p[i];
  return static_cast<uint8_t>((~sum + 1u) & 0xFFu);
}

std::size_t encode(uint8_t addr, uint8_t cmd, const uint8_t* data, std::size_t n, uint8_t* out,
                   std::size_t cap) {
  if (n > 250 || cap < n + 5) return 0;
  out[0] = kHead;
  out[1] = static_cast<uint8_t>(n + 3);
  out[2] = addr;
  out[3] = cmd;
  for (std::size_t i = 0; i < n; ++i) out[4 + i] = data[i];
  out[4 + n] = checksum(out, n + 4);
  return n + 5;
}

void cmd_get_firmware_version(uint8_t addr, Command& out) {
  fill(addr, kCmdGetFirmwareVersion, nullptr, 0, out);
}
void cmd_reset(uint8_t addr, Command& out) {
  fill(addr, kCmdReset, nullptr, 0, out);
  out.reply_op = -1;  // the reader reboots without answering
}
void cmd_set_work_antenna(uint8_t addr, uint8_t antenna0, Command& out) {
  fill(addr, kCmdSetWorkAntenna, &antenna0, 1, out);
}
void cmd_set_output_power(uint8_t addr, uint8_t dbm, Command& out) {
  fill(addr, kCmdSetOutputPower, &dbm, 1, out);
}
void cmd_set_temporary_power(uint8_t addr, uint8_t dbm, Command& out) {
  fill(addr, kCmdSetTemporaryPower, &dbm, 1, out);
}
void cmd_get_output_power(uint8_t addr, Command& out) {
  fill(addr, kCmdGetOutputPower, nullptr, 0, out);
}
void cmd_set_frequency_region(uint8_t addr, uint8_t region, uint8_t start_idx, uint8_t end_idx,
                              Command& out) {
  const uint8_t d[] = {region, start_idx, end_idx};
  fill(addr, kCmdSetFrequencyRegion, d, sizeof d, out);
}
void cmd_get_frequency_region(uint8_t addr, Command& out) {
  fill(addr, kCmdGetFrequencyRegion, nullptr, 0, out);
}
void cmd_get_temperature(uint8_t addr, Command& out) {
  fill(addr, kCmdGetTemperature, nullptr, 0, out);
}
void cmd_real_time_inventory(uint8_t addr, uint8_t repeat, Command& out) {
  fill(addr, kCmdRealTimeInventory, &repeat, 1, out);
}
void cmd_session_inventory(uint8_t addr, uint8_t session, uint8_t target, uint8_t repeat,
                           Command& out) {
  const uint8_t d[] = {session, target, repeat};
  fill(addr, kCmdCustomizedSessionInventory, d, sizeof d, out);
}
void cmd_buffer_inventory(uint8_t addr, uint8_t repeat, Command& out) {
  fill(addr, kCmdInventory, &repeat, 1, out);
}

int32_t frequency_khz(int index) {
  if (index < 0 || index > 59) return -1;
  if (index < 7) return 865000 + 500 * index;
  return 902000 + 500 * (index - 7);
}

int rssi_dbm(uint8_t raw) { return raw > 89 ? raw - 129 : raw - 130; }

bool decode_read_reply(const uint8_t* d, std::size_t n, ReadReply& out) {
  // count(2) len(1) data[len] = PC EPC CRC READDATA, read_len(1), freq_ant(1), read_count(1)
  if (n < 3) return false;
  out.tag_count = be16(d);
  const std::size_t len = d[2];
  if (3 + len + 3 != n) return false;
  const std::size_t read_len = d[3 + len];
  if (len < read_len + 4) return false;  // PC + CRC at least
  const uint8_t* t = d + 3;
  out.pc = be16(t);
  const std::size_t epc_len = len - read_len - 4;
  if (!epc_from_bytes(t + 2, epc_len, out.epc)) return false;
  out.tag_crc = be16(t + 2 + epc_len);
  if (read_len > out.data.size()) return false;
  for (std::size_t i = 0; i < read_len; ++i) out.data[i] = t[4 + epc_len + i];
  out.data_len = read_len;
  const uint8_t fa = d[3 + len + 1];
  out.antenna = (fa & 0x03) + 1;
  out.freq_khz = frequency_khz(fa >> 2);
  out.read_count = d[3 + len + 2];
  return true;
}

R2000Codec::R2000Codec(R2000Settings settings) : settings_(settings) {}

bool R2000Codec::next(ReaderEvent& out) {
  const auto check = [](const uint8_t* p, std::size_t size) {
    if (p[0] != kHead) return FrameVerdict::hunt(p, size, kHead);
    if (size < 4) return FrameVerdict::wait();
    const uint8_t len = p[1];
    if (len < 3) return FrameVerdict::reject(&CodecStats::length_errors);
    if (!plausible_cmd(p[3])) return FrameVerdict::skip();
    const std::size_t total = static_cast<std::size_t>(len) + 2;
    if (size < total) return FrameVerdict::wait();
    unsigned sum = 0;
    for (std::size_t i = 0; i < total; ++i) sum += p[i];
    if ((sum & 0xFFu) != 0) return FrameVerdict::reject(&CodecStats::checksum_errors);
    return FrameVerdict::frame(total);
  };
  return next_event(out, check, decode_frame);
}

bool R2000Codec::decode_frame(const uint8_t* f, std::size_t len, ReaderEvent& out) {
  if (len < 5 || f[1] + 2u != len) return false;
  const uint8_t cmd = f[3];
  const uint8_t* d = f + 4;
  const std::size_t n = len - 5;  // payload between CMD and CHECK
  out.op = cmd;
  out.set_data(d, n);
  out.kind = EventKind::kReply;
  if (cmd == kCmdRealTimeInventory || cmd == kCmdCustomizedSessionInventory ||
      cmd == kCmdFastSwitchInventory) {
    if (n == 1) {  // error frame
      out.ok = false;
      out.status = d[0];
      return true;
    }
    if (n == 7) {  // end of command: ANT_ID, READ_RATE u16, TOTAL_READ u32
      out.ok = true;
      out.status = kStatusSuccess;
      return true;
    }
    // Tag: FREQ_ANT PC EPC RSSI. No tag CRC is reported, so check the PC's length field
    // against the frame: it rejects frames that pass the weak 8-bit sum by chance.
    if (n < 5) return false;
    const uint16_t pc = be16(d + 1);
    const std::size_t epc_len = n - 4;
    if (static_cast<std::size_t>(pc >> 11) * 2 != epc_len) return false;
    out.kind = EventKind::kTag;
    // Antenna bits are 0..3 within the current group; reported 1-based like the 0x74 command's
    // "ant 1..8" and the other protocols.
    out.tag.antenna = (d[0] & 0x03) + 1;
    out.freq_khz = frequency_khz(d[0] >> 2);
    out.tag.rssi_dbm = static_cast<double>(rssi_dbm(d[n - 1]));
    return epc_from_bytes(d + 3, epc_len, out.tag.epc);
  }
  if (is_get_command(cmd) || n != 1) {
    out.ok = n > 0 || cmd == kCmdRead;
    return true;
  }
  out.status = d[0];
  out.ok = d[0] == kStatusSuccess;
  return true;
}

void R2000Codec::reset() {
  FramedCodec::reset();
  have_reported_region_ = false;
}

bool R2000Codec::wanted_region(uint8_t (&p)[3]) const {
  if (settings_.region < kRegionFcc || settings_.region > kRegionChn) return false;
  // Default bands from the vendor frequency table: FCC 902-928 MHz (idx 7..59), ETSI
  // 865-868 MHz (idx 0..6), CHN 920-925 MHz (idx 43..53).
  int s = settings_.region == kRegionFcc ? 7 : settings_.region == kRegionEtsi ? 0 : 43;
  int e = settings_.region == kRegionFcc ? 59 : settings_.region == kRegionEtsi ? 6 : 53;
  if (settings_.region_start >= 0) s = settings_.region_start;
  if (settings_.region_end >= 0) e = settings_.region_end;
  p[0] = static_cast<uint8_t>(settings_.region);
  p[1] = static_cast<uint8_t>(s);
  p[2] = static_cast<uint8_t>(e);
  return true;
}

bool R2000Codec::setup_command(std::size_t step, Command& out) {
  const uint8_t a = settings_.address;
  uint8_t region[3];
  switch (step) {
    case kProbe: cmd_get_firmware_version(a, out); return true;
    case kGetRegion:
      if (!wanted_region(region)) return false;
      cmd_get_frequency_region(a, out);
      return true;
    case kSetRegion:
      if (!wanted_region(region)) return false;
      // 0x78 writes the reader's flash: only when the reader reports another region (or
      // could not say which it has).
      if (have_reported_region_ && std::equal(region, region + 3, reported_region_)) return false;
      cmd_set_frequency_region(a, region[0], region[1], region[2], out);
      return true;
    case kPower: {
      if (!std::isfinite(settings_.power_dbm)) return false;
      const double p = std::round(settings_.power_dbm);
      if (p < 0.0 || p > 33.0) return false;
      cmd_set_temporary_power(a, static_cast<uint8_t>(p), out);
      return true;
    }
    case kAntenna:
      if (settings_.antenna < 1 || settings_.antenna > 8) return false;
      cmd_set_work_antenna(a, static_cast<uint8_t>(settings_.antenna - 1), out);
      return true;
    default: return false;
  }
}

void R2000Codec::on_setup_reply(std::size_t step, const ReaderEvent& reply) {
  if (step != kGetRegion) return;
  have_reported_region_ = reply.ok && reply.data_len == 3;
  if (have_reported_region_)
    std::copy(reply.data.begin(), reply.data.begin() + 3, reported_region_);
}

void R2000Codec::start_command(Command& out) {
  if (settings_.session >= 0 && settings_.session <= 3) {
    cmd_session_inventory(settings_.address, static_cast<uint8_t>(settings_.session), 0,
                          settings_.repeat, out);
  } else {
    cmd_real_time_inventory(settings_.address, settings_.repeat, out);
  }
}

// Each 0x89/0x8B runs `repeat` rounds and ends with a summary (or an error) frame.
bool R2000Codec::ends_round(const ReaderEvent& ev) const {
  return ev.kind == EventKind::kReply &&
         (ev.op == kCmdRealTimeInventory || ev.op == kCmdCustomizedSessionInventory);
}

}  // namespace hips::drivers::rfid::r2000
