// Impinj-R2000 "A0" protocol against the byte vectors of /work/shared/rfid/vectors_second.md.
#include <gtest/gtest.h>

#include "drivers/rfid/r2000.hpp"
#include "tests/drivers/rfid/test_util.hpp"

namespace hips::drivers::rfid {
namespace {

using test::bytes_of;
using test::decode_all;
using test::hex;

ReaderEvent decode_one(const std::string& frame) {
  r2000::R2000Codec codec;
  const auto evs = decode_all(codec, hex(frame));
  EXPECT_EQ(evs.size(), 1u) << frame;
  EXPECT_EQ(codec.stats().checksum_errors, 0u) << frame;
  return evs.empty() ? ReaderEvent{} : evs[0];
}

struct TagCase {
  const char* frame;
  uint8_t op;
  const char* epc;
  int rssi;
  int freq_khz;
  int antenna;
};

TEST(R2000Checksum, DocumentedExamples) {
  const auto a = hex("A0 03 01 72");
  EXPECT_EQ(r2000::checksum(a.data(), a.size()), 0xEA);
  const auto b = hex("01 02 03 04");
  EXPECT_EQ(r2000::checksum(b.data(), b.size()), 0xF6);
  const auto reply = hex("A0 05 01 72 01 09");
  EXPECT_EQ(r2000::checksum(reply.data(), reply.size()), 0xDE);
}

TEST(R2000Encoder, ReproducesDocumentedCommands) {
  Command c;
  r2000::cmd_get_firmware_version(1, c);
  EXPECT_EQ(bytes_of(c), hex("A0 03 01 72 EA"));
  r2000::cmd_set_work_antenna(1, 0, c);
  EXPECT_EQ(bytes_of(c), hex("A0 04 01 74 00 E7"));
  r2000::cmd_real_time_inventory(1, 0x01, c);
  EXPECT_EQ(bytes_of(c), hex("A0 04 01 89 01 D1"));
  r2000::cmd_real_time_inventory(1, 0xFF, c);
  EXPECT_EQ(bytes_of(c), hex("A0 04 01 89 FF D3"));
  r2000::cmd_session_inventory(1, 1, 0, 1, c);
  EXPECT_EQ(bytes_of(c), hex("A0 06 01 8B 01 00 01 CC"));
  r2000::cmd_buffer_inventory(1, 1, c);
  EXPECT_EQ(bytes_of(c), hex("A0 04 01 80 01 DA"));
  r2000::cmd_set_output_power(1, 19, c);
  EXPECT_EQ(bytes_of(c), hex("A0 04 01 76 13 D2"));
  r2000::cmd_set_output_power(1, 18, c);
  EXPECT_EQ(bytes_of(c), hex("A0 04 01 76 12 D3"));
  r2000::cmd_set_output_power(1, 10, c);
  EXPECT_EQ(bytes_of(c), hex("A0 04 01 76 0A DB"));
  r2000::cmd_set_output_power(1, 26, c);
  EXPECT_EQ(bytes_of(c), hex("A0 04 01 76 1A CB"));
  r2000::cmd_reset(1, c);
  EXPECT_EQ(bytes_of(c), hex("A0 03 01 70 EC"));
  r2000::cmd_set_frequency_region(1, r2000::kRegionFcc, 7, 59, c);
  EXPECT_EQ(bytes_of(c), hex("A0 06 01 78 01 07 3B 9E"));
  r2000::cmd_set_frequency_region(1, r2000::kRegionEtsi, 0, 6, c);
  EXPECT_EQ(bytes_of(c), hex("A0 06 01 78 02 00 06 D9"));
  r2000::cmd_get_temperature(1, c);
  EXPECT_EQ(bytes_of(c), hex("A0 03 01 7B E1"));
  r2000::cmd_get_output_power(1, c);
  EXPECT_EQ(bytes_of(c), hex("A0 03 01 77 E5"));
  r2000::cmd_get_output_power(0, c);
  EXPECT_EQ(bytes_of(c), hex("A0 03 00 77 E6"));
}

TEST(R2000Decoder, FirmwareVersionAndSetAntennaReplies) {
  ReaderEvent ev = decode_one("A0 05 01 72 01 09 DE");
  EXPECT_EQ(ev.kind, EventKind::kReply);
  EXPECT_EQ(ev.op, 0x72);
  ASSERT_EQ(ev.data_len, 2);
  EXPECT_EQ(ev.data[0], 1);
  EXPECT_EQ(ev.data[1], 9);  // firmware v1.9
  ev = decode_one("A0 04 01 74 10 D7");
  EXPECT_EQ(ev.op, 0x74);
  EXPECT_EQ(ev.status, r2000::kStatusSuccess);
  EXPECT_TRUE(ev.ok);
  ev = decode_one("A0 04 01 77 17 CD");  // get power: data, not a status
  EXPECT_TRUE(ev.ok);
  ASSERT_EQ(ev.data_len, 1);
  EXPECT_EQ(ev.data[0], 23);
}

TEST(R2000Decoder, RealTimeInventoryTagReports) {
  const TagCase cases[] = {
      {"A0 13 01 89 04 30 00 E2 00 30 16 66 13 01 21 15 50 74 EF 45 BF", 0x89,
       "E200301666130121155074EF", -61, 865500, 1},
      {"A0 13 01 89 8C 30 00 30 08 33 B2 DD D9 01 40 00 00 00 01 37 BB", 0x89,
       "300833B2DDD9014000000001", -75, 916000, 1},
      {"A0 13 01 89 74 30 00 E2 00 40 74 85 0A 01 03 16 30 70 E1 36 29", 0x89,
       "E2004074850A0103163070E1", -76, 913000, 1},
      {"A0 13 01 89 D4 30 00 30 08 33 B2 DD D9 01 40 00 00 00 01 36 74", 0x89,
       "300833B2DDD9014000000001", -76, 925000, 1},
      {"A0 13 01 89 D4 30 00 E2 00 40 74 85 0A 01 03 16 30 70 E1 35 CA", 0x89,
       "E2004074850A0103163070E1", -77, 925000, 1},
      {"A0 13 01 89 D4 30 00 E2 00 40 74 85 0A 01 03 16 90 67 DD 2F 7D", 0x89,
       "E2004074850A0103169067DD", -83, 925000, 1},
      {"A0 13 01 8B 10 30 00 30 09 66 37 81 DB 02 97 48 76 FC 6A 67 2B", 0x8B,
       "3009663781DB02974876FC6A", -26, 867000, 1},
  };
  for (const TagCase& c : cases) {
    const ReaderEvent ev = decode_one(c.frame);
    ASSERT_EQ(ev.kind, EventKind::kTag) << c.frame;
    EXPECT_EQ(ev.op, c.op);
    EXPECT_EQ(ev.tag.epc.view(), c.epc) << c.frame;
    EXPECT_DOUBLE_EQ(ev.tag.rssi_dbm, c.rssi) << c.frame;
    EXPECT_EQ(ev.freq_khz, c.freq_khz) << c.frame;
    EXPECT_EQ(ev.tag.antenna, c.antenna) << c.frame;
  }
}

TEST(R2000Decoder, EndOfCommandSummaries) {
  ReaderEvent ev = decode_one("A0 0A 01 89 00 00 11 00 00 00 05 B6");
  EXPECT_EQ(ev.kind, EventKind::kReply);
  EXPECT_TRUE(ev.ok);
  ASSERT_EQ(ev.data_len, 7);
  EXPECT_EQ((ev.data[1] << 8) | ev.data[2], 17);  // tags/s
  EXPECT_EQ(ev.data[6], 5);                       // total reads
  ev = decode_one("A0 0A 01 8B 00 00 19 00 00 00 01 B0");
  EXPECT_EQ(ev.op, 0x8B);
  EXPECT_EQ((ev.data[1] << 8) | ev.data[2], 25);
  r2000::R2000Codec codec;
  EXPECT_TRUE(codec.ends_round(ev));
}

TEST(R2000Decoder, ErrorFrameEndsTheRoundAsFailure) {
  uint8_t f[8];
  const uint8_t code = r2000::kStatusAntennaMissing;
  const std::size_t n = r2000::encode(1, 0x89, &code, 1, f, sizeof f);
  const auto evs =
      decode_all(*std::make_unique<r2000::R2000Codec>(), std::vector<uint8_t>(f, f + n));
  ASSERT_EQ(evs.size(), 1u);
  EXPECT_FALSE(evs[0].ok);
  EXPECT_EQ(evs[0].status, 0x22);
}

TEST(R2000Decoder, ReadReplyOfRustInvelion) {
  const ReaderEvent ev = decode_one(
      "A0 21 01 81 00 01 18 30 00 30 39 60 62 C3 95 0D 40 00 11 B8 97 CD 0B E2 80 68 90 20 00 50 "
      "01 "
      "08 0B 01 8D");
  EXPECT_EQ(ev.op, r2000::kCmdRead);
  r2000::ReadReply r;
  ASSERT_TRUE(r2000::decode_read_reply(ev.data.data(), ev.data_len, r));
  EXPECT_EQ(r.tag_count, 1);
  EXPECT_EQ(r.pc, 0x3000);
  EXPECT_EQ(r.epc.view(), "30396062C3950D400011B897");
  EXPECT_EQ(r.tag_crc, 0xCD0B);
  ASSERT_EQ(r.data_len, 8u);
  EXPECT_EQ(std::vector<uint8_t>(r.data.begin(), r.data.begin() + 8), hex("E280689020005001"));
  EXPECT_EQ(r.antenna, 4);  // 0x0B: antenna bits 3 -> 4 (1-based), frequency index 2
  EXPECT_EQ(r.freq_khz, 866000);
  EXPECT_EQ(r.read_count, 1);
  const auto pc_epc = hex("3000 30396062C3950D400011B897");
  EXPECT_EQ(gen2_crc16(pc_epc.data(), pc_epc.size()), 0xCD0B);
}

TEST(R2000Decoder, DocumentedBadChecksumsAreRejected) {
  for (const char* bad : {"A0 0A 01 89 00 00 1D 00 00 00 01 BC", "A0 03 00 77 E5"}) {
    r2000::R2000Codec codec;
    EXPECT_TRUE(decode_all(codec, hex(bad)).empty()) << bad;
    EXPECT_EQ(codec.stats().checksum_errors, 1u) << bad;
  }
  // The hand-edited summary checks with AE.
  const ReaderEvent ev = decode_one("A0 0A 01 89 00 00 1D 00 00 00 01 AE");
  EXPECT_EQ(ev.kind, EventKind::kReply);
}

TEST(R2000Decoder, CapturedSessionAsOneStream) {
  const std::string s =
      "A0 05 01 72 01 09 DE A0 04 01 74 10 D7 "
      "A0 13 01 89 04 30 00 E2 00 30 16 66 13 01 21 15 50 74 EF 45 BF "
      "A0 13 01 89 8C 30 00 30 08 33 B2 DD D9 01 40 00 00 00 01 37 BB "
      "A0 0A 01 89 00 00 11 00 00 00 05 B6";
  r2000::R2000Codec codec;
  const auto evs = decode_all(codec, hex(s), 1);
  ASSERT_EQ(evs.size(), 5u);
  EXPECT_EQ(evs[2].kind, EventKind::kTag);
  EXPECT_EQ(evs[3].kind, EventKind::kTag);
  EXPECT_TRUE(codec.ends_round(evs[4]));
  EXPECT_EQ(codec.stats().resyncs, 0u);
}

TEST(R2000Decoder, RssiAndFrequencyTables) {
  EXPECT_EQ(r2000::rssi_dbm(0x45), -61);
  EXPECT_EQ(r2000::rssi_dbm(0x2F), -83);
  EXPECT_EQ(r2000::rssi_dbm(0x67), -26);
  EXPECT_EQ(r2000::rssi_dbm(89), -41);
  EXPECT_EQ(r2000::rssi_dbm(90), -39);
  EXPECT_EQ(r2000::frequency_khz(0), 865000);
  EXPECT_EQ(r2000::frequency_khz(6), 868000);
  EXPECT_EQ(r2000::frequency_khz(7), 902000);
  EXPECT_EQ(r2000::frequency_khz(59), 928000);
  EXPECT_EQ(r2000::frequency_khz(60), -1);
}

TEST(R2000Policy, SetupSequence) {
  r2000::R2000Settings s;
  s.region = r2000::kRegionEtsi;
  s.power_dbm = 26;
  r2000::R2000Codec codec(s);
  std::vector<std::vector<uint8_t>> sent;
  for (std::size_t i = 0; i < codec.setup_steps(); ++i) {
    Command c;
    if (codec.setup_command(i, c)) sent.push_back(bytes_of(c));
  }
  Command start;
  codec.start_command(start);
  sent.push_back(bytes_of(start));
  // Without a reply to the region read (0x79) the region is written.
  const std::vector<std::vector<uint8_t>> want = {
      hex("A0 03 01 72 EA"), hex("A0 03 01 79 E3"),    hex("A0 06 01 78 02 00 06 D9"),
      hex("A0 04 01 66 1A"), hex("A0 04 01 74 00 E7"), hex("A0 04 01 89 FF D3")};
  ASSERT_EQ(sent.size(), want.size());
  EXPECT_EQ(sent[0], want[0]);
  EXPECT_EQ(sent[1], want[1]);
  EXPECT_EQ(sent[2], want[2]);
  // 0x66 temporary power: check byte computed, not documented as a vector.
  ASSERT_EQ(sent[3].size(), 6u);
  EXPECT_EQ(std::vector<uint8_t>(sent[3].begin(), sent[3].begin() + 5), want[3]);
  EXPECT_EQ((sent[3][0] + sent[3][1] + sent[3][2] + sent[3][3] + sent[3][4] + sent[3][5]) & 0xFF,
            0);
  EXPECT_EQ(sent[4], want[4]);
  EXPECT_EQ(sent[5], want[5]);
}

}  // namespace
}  // namespace hips::drivers::rfid
