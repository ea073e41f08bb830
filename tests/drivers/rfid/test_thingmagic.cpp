// ThingMagic Mercury serial protocol against the byte vectors of
// /work/shared/rfid/vectors_thingmagic.md (real M5e session, SparkFun/Mercury captures).
#include <gtest/gtest.h>

#include <cmath>

#include "drivers/rfid/thingmagic.hpp"
#include "tests/drivers/rfid/test_util.hpp"

namespace hips::drivers::rfid {
namespace {

using test::bytes_of;
using test::decode_all;
using test::hex;

std::vector<uint8_t> encode_generic(uint8_t op, const std::vector<uint8_t>& data) {
  std::vector<uint8_t> out(data.size() + 5);
  const std::size_t n = tm::encode(op, data.data(), data.size(), out.data(), out.size());
  out.resize(n);
  return out;
}

// A host->module frame's CRC covers LEN..DATA (everything but SOH and the CRC).
bool host_frame_crc_ok(const std::vector<uint8_t>& f) {
  if (f.size() < 5 || f[0] != 0xFF || f[1] + 5u != f.size()) return false;
  const uint16_t c = tm::crc(f.data() + 1, f.size() - 3);
  return (c >> 8) == f[f.size() - 2] && (c & 0xFF) == f[f.size() - 1];
}

ReaderEvent decode_one(const std::string& frame) {
  tm::ThingMagicCodec codec;
  const auto evs = decode_all(codec, hex(frame));
  EXPECT_EQ(evs.size(), 1u) << frame;
  EXPECT_EQ(codec.stats().checksum_errors, 0u) << frame;
  return evs.empty() ? ReaderEvent{} : evs[0];
}

TEST(ThingMagicCrc, WorkedExampleGetVersion) {
  const uint8_t covered[] = {0x00, 0x03};
  EXPECT_EQ(tm::crc(covered, 2), 0x1D0C);  // CCITT-FALSE would give 0x2D6C
}

TEST(ThingMagicCrc, EquivalentToDirectCrcWithInit1D0FXorLastTwoBytes) {
  // Documented identity: tm_crc(M) == CRC16_direct(M[:-2], init 0x1D0F) ^ last two bytes of M.
  auto direct = [](const uint8_t* p, std::size_t n) {
    uint16_t c = 0x1D0F;
    for (std::size_t i = 0; i < n; ++i) {
      c = static_cast<uint16_t>(c ^ (p[i] << 8));
      for (int b = 0; b < 8; ++b)
        c = (c & 0x8000) ? static_cast<uint16_t>((c << 1) ^ 0x1021) : static_cast<uint16_t>(c << 1);
    }
    return c;
  };
  uint32_t seed = 12345;
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<uint8_t> m(2 + static_cast<std::size_t>(trial % 40));
    for (auto& b : m) {
      seed = seed * 1103515245u + 12345u;
      b = static_cast<uint8_t>(seed >> 16);
    }
    const uint16_t tail = static_cast<uint16_t>((m[m.size() - 2] << 8) | m.back());
    EXPECT_EQ(tm::crc(m.data(), m.size()), direct(m.data(), m.size() - 2) ^ tail);
  }
}

TEST(ThingMagicEncoder, ReproducesTheSentBytesOfTheM5eSession) {
  Command c;
  tm::cmd_boot_firmware(c);
  EXPECT_EQ(bytes_of(c), hex("ff00041d0b"));
  tm::cmd_version(c);
  EXPECT_EQ(bytes_of(c), hex("ff00031d0c"));
  tm::cmd_set_region(tm::kRegionEu, c);
  EXPECT_EQ(bytes_of(c), hex("ff0197024bbf"));
  EXPECT_EQ(encode_generic(tm::kOpGetTagProtocol, {}), hex("ff00631d6c"));
  tm::cmd_set_tag_protocol_gen2(c);
  EXPECT_EQ(bytes_of(c), hex("ff02930005517d"));
  tm::cmd_get_read_tx_power(1, c);
  EXPECT_EQ(bytes_of(c), hex("ff016201bebc"));
  EXPECT_EQ(encode_generic(tm::kOpGetAntennaPort, {0x01}), hex("ff016101bdbc"));
  tm::cmd_read_single(1000, c);
  EXPECT_EQ(bytes_of(c), hex("ff022103e8d509"));
  EXPECT_EQ(encode_generic(tm::kOpGetPowerMode, {}), hex("ff00681d67"));
  EXPECT_EQ(encode_generic(tm::kOpSetPowerMode, {0x03}), hex("ff01980344be"));
  tm::cmd_set_read_tx_power(1000, c);
  EXPECT_EQ(bytes_of(c), hex("ff029203e842b1"));
}

TEST(ThingMagicEncoder, ReproducesTheContinuousReadAndOtherCommands) {
  Command c;
  tm::cmd_disable_read_filter(c);
  EXPECT_EQ(bytes_of(c), hex("FF 03 9A 01 0C 00 A3 5D"));
  tm::cmd_start_continuous(tm::kDefaultMetadata, 1000, c);
  EXPECT_EQ(bytes_of(c), hex("FF 10 2F 00 00 01 22 00 00 05 07 22 10 00 1B 03 E8 01 FF DD 2B"));
  EXPECT_EQ(c.reply_op, 0x2F);
  tm::cmd_stop_continuous(c);
  EXPECT_EQ(bytes_of(c), hex("FF 03 2F 00 00 02 5E 86"));
  tm::cmd_get_current_program(c);
  EXPECT_EQ(bytes_of(c), hex("FF 00 0C 1D 03"));
  tm::cmd_set_region(tm::kRegionNa2, c);
  EXPECT_EQ(bytes_of(c), hex("FF 01 97 0D 4B B0"));
  tm::cmd_set_region(tm::kRegionEu3, c);
  EXPECT_EQ(bytes_of(c), hex("FF 01 97 08 4B B5"));
  tm::cmd_set_region(tm::kRegionNa, c);
  EXPECT_EQ(bytes_of(c), hex("FF 01 97 01 4B BC"));
  tm::cmd_set_region(tm::kRegionPrc, c);
  EXPECT_EQ(bytes_of(c), hex("FF 01 97 06 4B BB"));
  tm::cmd_set_read_tx_power(2700, c);
  EXPECT_EQ(bytes_of(c), hex("FF 02 92 0A 8C 4B D5"));
  tm::cmd_set_read_tx_power(1200, c);
  EXPECT_EQ(bytes_of(c), hex("FF 02 92 04 B0 45 E9"));
  tm::cmd_set_antenna_port(1, 1, c);
  EXPECT_EQ(bytes_of(c), hex("FF 02 91 01 01 70 3B"));
  EXPECT_EQ(encode_generic(tm::kOpSetAntennaPort, {0x02, 0x01, 0x01}),
            hex("FF 03 91 02 01 01 42 C5"));
  EXPECT_EQ(encode_generic(tm::kOpClearTagIdBuffer, {}), hex("FF 00 2A 1D 25"));
  EXPECT_EQ(encode_generic(tm::kOpReadTagIdMultiple, {0x00, 0x00, 0x13, 0x01, 0xF4}),
            hex("FF 05 22 00 00 13 01 F4 2B 19"));
  EXPECT_EQ(encode_generic(tm::kOpGetTagIdBuffer, {0x01, 0xFF, 0x00}),
            hex("FF 03 29 01 FF 00 1B 03"));
  EXPECT_EQ(encode_generic(tm::kOpSetBaudRate, {0x00, 0x01, 0xC2, 0x00}),
            hex("FF 04 06 00 01 C2 00 A4 60"));
  EXPECT_EQ(encode_generic(tm::kOpWriteTagData, hex("03 E8 00 00 00 00 00 03 00 EE")),
            hex("FF 0A 24 03 E8 00 00 00 00 00 03 00 EE 58 9D"));
}

TEST(ThingMagicEncoder, DocumentedRegionCommandWithWrongCrcIsDetected) {
  EXPECT_TRUE(host_frame_crc_ok(hex("FF 01 97 02 4B BF")));
  EXPECT_FALSE(host_frame_crc_ok(hex("FF 01 97 02 4B BE")));  // README "datasheet errato"
}

TEST(ThingMagicDecoder, VersionReplyOfTheM5e) {
  const ReaderEvent ev = decode_one("ff1403000007102300010000032014100701070209000000105bd1");
  EXPECT_EQ(ev.kind, EventKind::kReply);
  EXPECT_EQ(ev.op, tm::kOpVersion);
  EXPECT_TRUE(ev.ok);
  tm::VersionInfo v{};
  ASSERT_TRUE(tm::decode_version(ev.data.data(), ev.data_len, v));
  EXPECT_EQ(std::vector<uint8_t>(v.bootloader, v.bootloader + 4), hex("07102300"));
  EXPECT_EQ(std::vector<uint8_t>(v.hardware, v.hardware + 4), hex("01000003"));  // M5e-Compact
  EXPECT_EQ(std::vector<uint8_t>(v.fw_date, v.fw_date + 4), hex("20141007"));
  EXPECT_EQ(std::vector<uint8_t>(v.fw_version, v.fw_version + 4), hex("01070209"));
  EXPECT_EQ(v.protocols, 0x10u);  // Gen2
}

TEST(ThingMagicDecoder, BootFirmwareReplyCarriesTheVersionBlock) {
  const ReaderEvent ev = decode_one("ff1404000007102300010000032014100701070209000000105251");
  EXPECT_EQ(ev.kind, EventKind::kReboot);
  EXPECT_EQ(ev.op, tm::kOpBootFirmware);
  tm::VersionInfo v{};
  ASSERT_TRUE(tm::decode_version(ev.data.data(), ev.data_len, v));
  EXPECT_EQ(v.hardware[3], 0x03);
}

TEST(ThingMagicDecoder, VersionReplyOfANewerModule) {
  const ReaderEvent ev = decode_one(
      "ff 14 03 00 00 23 01 06 00 38 00 02 01 20 24 09 13 02 01 06 08 00 00 00 10 cb 65");
  tm::VersionInfo v{};
  ASSERT_TRUE(tm::decode_version(ev.data.data(), ev.data_len, v));
  EXPECT_EQ(v.hardware[0], 0x38);
  EXPECT_EQ(std::vector<uint8_t>(v.fw_version, v.fw_version + 4), hex("02010608"));
  EXPECT_EQ(std::vector<uint8_t>(v.fw_date, v.fw_date + 4), hex("20240913"));
}

TEST(ThingMagicDecoder, StatusRepliesOfTheM5eSession) {
  struct Case {
    const char* frame;
    uint8_t op;
    uint16_t status;
  };
  const Case cases[] = {
      {"ff00970000779e", 0x97, 0x0000},       {"ff00930000371a", 0x93, 0x0000},
      {"ff03610000010100215b", 0x61, 0x0000}, {"ff00210400b483", 0x21, 0x0400},
      {"ff0168000000a4bf", 0x68, 0x0000},     {"ff009800008671", 0x98, 0x0000},
      {"ff00920000273b", 0x92, 0x0000},
  };
  for (const Case& c : cases) {
    const ReaderEvent ev = decode_one(c.frame);
    EXPECT_EQ(ev.kind, EventKind::kReply) << c.frame;
    EXPECT_EQ(ev.op, c.op) << c.frame;
    EXPECT_EQ(ev.status, c.status) << c.frame;
    EXPECT_EQ(ev.ok, c.status == 0) << c.frame;
  }
}

TEST(ThingMagicDecoder, TagProtocolReplies) {
  ReaderEvent ev = decode_one("ff0263000000002143");
  ASSERT_EQ(ev.data_len, 2);
  EXPECT_EQ((ev.data[0] << 8) | ev.data[1], 0x0000);
  ev = decode_one("ff0263000000052146");
  ASSERT_EQ(ev.data_len, 2);
  EXPECT_EQ((ev.data[0] << 8) | ev.data[1], 0x0005);
}

TEST(ThingMagicDecoder, ReadTxPowerReplies) {
  tm::TxPower p;
  ReaderEvent ev = decode_one("ff076200000108fc08fc03e87ac9");
  ASSERT_TRUE(tm::decode_read_tx_power(ev.data.data(), ev.data_len, p));
  EXPECT_EQ(p.option, 1);
  EXPECT_EQ(p.current_cdbm, 2300);
  EXPECT_TRUE(p.has_limits);
  EXPECT_EQ(p.max_cdbm, 2300);
  EXPECT_EQ(p.min_cdbm, 1000);
  ev = decode_one("ff076200000103e808fc03e8fb75");
  ASSERT_TRUE(tm::decode_read_tx_power(ev.data.data(), ev.data_len, p));
  EXPECT_EQ(p.current_cdbm, 1000);
}

TEST(ThingMagicDecoder, ReadSingleReplyGivesTheEpcAndTagCrcChecks) {
  const ReaderEvent ev = decode_one("ff0e210000e200322fe20df9311328b7e3d100aad0");
  EXPECT_EQ(ev.kind, EventKind::kTag);
  EXPECT_EQ(ev.tag.epc.view(), "E200322FE20DF9311328B7E3");
  EXPECT_TRUE(std::isnan(ev.tag.rssi_dbm));
  // Tag CRC D100 = Gen2 CRC over PC 3000 + EPC (the PC is not returned).
  const auto pc_epc = hex("3000 E200322FE20DF9311328B7E3");
  EXPECT_EQ(gen2_crc16(pc_epc.data(), pc_epc.size()), 0xD100);
}

TEST(ThingMagicDecoder, StreamedTagRecordOfTheM6eNano) {
  const ReaderEvent ev = decode_one(
      "FF 28 22 00 00 10 00 1B 01 FF 01 01 C4 11 0E 16 40 00 00 01 27 00 00 05 00 00 0F 00 80 30 "
      "00 "
      "00 00 00 00 00 00 00 00 00 00 15 45 E9 4A 56 1D");
  ASSERT_EQ(ev.kind, EventKind::kTag);
  EXPECT_EQ(ev.tag.epc.view(), "000000000000000000001545");
  EXPECT_DOUBLE_EQ(ev.tag.rssi_dbm, -60.0);
  EXPECT_EQ(ev.tag.antenna, 1);
  EXPECT_EQ(ev.freq_khz, 923200);
  EXPECT_EQ(ev.reader_ts_ms, 295);
  EXPECT_EQ(ev.phase_deg, 0);
  EXPECT_EQ(ev.read_count, 1);
  const auto pc_epc = hex("3000 000000000000000000001545");
  EXPECT_EQ(gen2_crc16(pc_epc.data(), pc_epc.size()), 0xE94A);
}

TEST(ThingMagicDecoder, InvalidTagRecordWithXpcBitAndNoEpcIsRejectedWithoutUnderflow) {
  tm::ThingMagicCodec codec;
  const auto evs =
      decode_all(codec, hex("FF 1C 22 00 00 10 00 1B 01 FF 01 01 D9 22 0D C6 5E 00 00 00 14 "
                            "00 B1 05 00 00 00 00 20 02 18 17 AB 13 36"));
  EXPECT_TRUE(evs.empty());
  EXPECT_EQ(codec.stats().frames_ok, 1u);    // the frame CRC is right ...
  EXPECT_EQ(codec.stats().bad_records, 1u);  // ... its content is not
  const auto pc = hex("0218");
  EXPECT_EQ(gen2_crc16(pc.data(), pc.size()), 0x17AB);
}

TEST(ThingMagicDecoder, ContinuousReadAcknowledgementsAndNotices) {
  ReaderEvent ev = decode_one("FF 04 2F 00 00 01 22 00 00 6D C3");
  EXPECT_EQ(ev.kind, EventKind::kReply);
  EXPECT_EQ(ev.op, 0x2F);
  EXPECT_TRUE(ev.ok);
  ASSERT_EQ(ev.data_len, 4);
  EXPECT_EQ(ev.data[0], 0x01);
  ev = decode_one("FF 02 9D 00 00 02 01 DB 11");
  EXPECT_EQ(ev.kind, EventKind::kNotice);
  EXPECT_EQ(ev.op, 0x9D);
  ev = decode_one("FF 07 22 00 00 01 00 40 00 00 00 05 26 93");  // stop-after-N summary
  EXPECT_EQ(ev.kind, EventKind::kReply);
  ASSERT_EQ(ev.data_len, 7);
  EXPECT_EQ(ev.data[6], 5);  // total 5 tags
}

TEST(ThingMagicDecoder, KeepAliveAndWarningFramesBuiltWithTheCrc) {
  uint8_t f[16];
  std::size_t n = tm::encode_response(0x22, tm::kStatusNoTagsFound, nullptr, 0, f, sizeof f);
  ASSERT_EQ(n, 7u);
  tm::ThingMagicCodec codec;
  auto evs = decode_all(codec, std::vector<uint8_t>(f, f + n));
  ASSERT_EQ(evs.size(), 1u);
  EXPECT_EQ(evs[0].kind, EventKind::kKeepAlive);
  n = tm::encode_response(0x22, tm::kStatusTemperatureThrottle, nullptr, 0, f, sizeof f);
  evs = decode_all(codec, std::vector<uint8_t>(f, f + n));
  ASSERT_EQ(evs.size(), 1u);
  EXPECT_EQ(evs[0].kind, EventKind::kNotice);
  EXPECT_EQ(evs[0].status, 0x0504);
}

TEST(ThingMagicDecoder, ResponseEncoderReproducesTheCapturedFrames) {
  const auto want = hex("FF 04 2F 00 00 01 22 00 00 6D C3");
  uint8_t f[32];
  const uint8_t d[] = {0x01, 0x22, 0x00, 0x00};
  const std::size_t n = tm::encode_response(0x2F, 0, d, sizeof d, f, sizeof f);
  EXPECT_EQ(std::vector<uint8_t>(f, f + n), want);
}

TEST(ThingMagicDecoder, FrameWithWrongCrcIsRejectedAndCounted) {
  tm::ThingMagicCodec codec;
  auto bad = hex("ff00970000779e");
  bad.back() ^= 0x01;
  const auto evs = decode_all(codec, bad);
  EXPECT_TRUE(evs.empty());
  EXPECT_EQ(codec.stats().checksum_errors, 1u);
}

TEST(ThingMagicDecoder, LengthAboveF8IsALengthError) {
  tm::ThingMagicCodec codec;
  auto evs = decode_all(codec, hex("FF F9 22 00 00 ff00970000779e"));
  ASSERT_EQ(evs.size(), 1u);
  EXPECT_EQ(evs[0].op, 0x97);
  EXPECT_EQ(codec.stats().length_errors, 1u);
}

TEST(ThingMagicDecoder, WholeM5eSessionAsOneStream) {
  const char* replies[] = {
      "ff1404000007102300010000032014100701070209000000105251",
      "ff1403000007102300010000032014100701070209000000105bd1",
      "ff00970000779e",
      "ff0263000000002143",
      "ff00930000371a",
      "ff0263000000052146",
      "ff076200000108fc08fc03e87ac9",
      "ff03610000010100215b",
      "ff0e210000e200322fe20df9311328b7e3d100aad0",
      "ff00210400b483",
      "ff0168000000a4bf",
      "ff009800008671",
      "ff00920000273b",
      "ff076200000103e808fc03e8fb75",
  };
  std::vector<uint8_t> all;
  for (const char* r : replies) {
    const auto b = hex(r);
    all.insert(all.end(), b.begin(), b.end());
  }
  tm::ThingMagicCodec codec;
  const auto evs = decode_all(codec, all, 3);
  ASSERT_EQ(evs.size(), std::size(replies));
  EXPECT_EQ(codec.stats().frames_ok, std::size(replies));
  EXPECT_EQ(codec.stats().checksum_errors, 0u);
  EXPECT_EQ(codec.stats().resyncs, 0u);
  const uint8_t ops[] = {0x04, 0x03, 0x97, 0x63, 0x93, 0x63, 0x62,
                         0x61, 0x21, 0x21, 0x68, 0x98, 0x92, 0x62};
  for (std::size_t i = 0; i < evs.size(); ++i) EXPECT_EQ(evs[i].op, ops[i]) << i;
}

TEST(ThingMagicPolicy, SetupSequenceFollowsTheNanoStartSequence) {
  tm::ThingMagicSettings s;
  s.region = tm::kRegionNa2;
  s.power_dbm = 27.0;
  s.antenna = 1;
  tm::ThingMagicCodec codec(s);
  std::vector<std::vector<uint8_t>> sent;
  for (std::size_t i = 0; i < codec.setup_steps(); ++i) {
    Command c;
    if (codec.setup_command(i, c)) sent.push_back(bytes_of(c));
  }
  Command start;
  codec.start_command(start);
  sent.push_back(bytes_of(start));
  const std::vector<std::vector<uint8_t>> want = {
      hex("FF 03 2F 00 00 02 5E 86 FF 00 03 1D 0C"),  // stop (in case it still streams) + version
      hex("FF 00 0C 1D 03"),
      hex("FF 02 93 00 05 51 7D"),
      hex("FF 01 97 0D 4B B0"),
      hex("FF 02 92 0A 8C 4B D5"),
      hex("FF 02 91 01 01 70 3B"),
      hex("FF 03 9A 01 0C 00 A3 5D"),
      hex("FF 10 2F 00 00 01 22 00 00 05 07 22 10 00 1B 03 E8 01 FF DD 2B"),
  };
  EXPECT_EQ(sent, want);
}

TEST(ThingMagicPolicy, BootFirmwareOnlyWhenTheBootloaderRuns) {
  tm::ThingMagicCodec codec;
  Command c;
  EXPECT_FALSE(codec.setup_command(2, c));
  ReaderEvent program;
  program.kind = EventKind::kReply;
  program.op = tm::kOpGetCurrentProgram;
  const uint8_t boot = 0x01;
  program.set_data(&boot, 1);
  codec.on_setup_reply(1, program);
  ASSERT_TRUE(codec.setup_command(2, c));
  EXPECT_EQ(bytes_of(c), hex("FF 00 04 1D 0B"));
}

}  // namespace
}  // namespace hips::drivers::rfid
