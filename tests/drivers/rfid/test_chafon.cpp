// Chafon UHFReader18/288 against vectors_second.md appendix A (real captures and the
// wabson/chafon-rfid unit-test frames).
#include <gtest/gtest.h>

#include <cmath>

#include "drivers/rfid/chafon.hpp"
#include "tests/drivers/rfid/test_util.hpp"

namespace hips::drivers::rfid {
namespace {

using test::bytes_of;
using test::decode_all;
using test::hex;
using test::tags_of;

TEST(ChafonCrc, CheckValueAndDocumentedFrame) {
  const auto check = test::ascii("123456789");
  EXPECT_EQ(chafon::crc(check.data(), check.size()), 0x6F91);
  const auto info = hex("04 FF 21");
  EXPECT_EQ(chafon::crc(info.data(), info.size()), 0x9519);
}

TEST(ChafonEncoder, DocumentedCommands) {
  Command c;
  chafon::cmd_get_reader_info(0xFF, c);
  EXPECT_EQ(bytes_of(c), hex("04 FF 21 19 95"));
  chafon::cmd_inventory_18(0xFF, c);
  EXPECT_EQ(bytes_of(c), hex("04 FF 01 1B B4"));
  const uint8_t params[5] = {0x01, 0x00, 0x00, 0x80, 0x0A};
  chafon::cmd_inventory_288(0x00, params, c);
  EXPECT_EQ(bytes_of(c), hex("09 00 01 01 00 00 80 0A 76 FC"));
}

struct Case {
  const char* frame;
  const char* epc;
  int antenna;
  int rssi_raw;
  bool more;  // status 0x03: more frames follow, no end-of-round reply
};

TEST(ChafonDecoder, RealAndUnitTestInventoryFrames) {
  const Case cases[] = {
      {"15 00 01 03 01 01 0C E2 80 68 94 00 00 50 0A 9D 22 98 C6 48 25 7E",
       "E28068940000500A9D2298C6", 1, 0x48, true},
      {"0D 00 01 03 01 01 04 11 10 01 BA 46 5D 27", "111001BA", 1, 0x46, true},
      {"13000103010c0000000000000000000003133f39", "000000000000000000000313", -1, -1, true},
      {"1500010304010c49440000000000000a0003346425c0", "49440000000000000A000334", 3, 0x64, true},
  };
  for (const Case& c : cases) {
    chafon::ChafonCodec codec;
    const auto evs = decode_all(codec, hex(c.frame));
    EXPECT_EQ(codec.stats().checksum_errors, 0u) << c.frame;
    const auto tags = tags_of(evs);
    ASSERT_EQ(tags.size(), 1u) << c.frame;
    EXPECT_EQ(tags[0].tag.epc.view(), c.epc) << c.frame;
    EXPECT_EQ(tags[0].tag.antenna, c.antenna) << c.frame;
    EXPECT_EQ(tags[0].rssi_raw, c.rssi_raw) << c.frame;
    EXPECT_TRUE(std::isnan(tags[0].tag.rssi_dbm));  // RSSI scale undocumented
    EXPECT_EQ(evs.size(), c.more ? 1u : 2u) << c.frame;
  }
}

TEST(ChafonDecoder, NoTagsFrameEndsTheRound) {
  chafon::ChafonCodec codec;
  const auto evs = decode_all(codec, hex("0700010101001e4b"));
  ASSERT_EQ(evs.size(), 1u);
  EXPECT_EQ(evs[0].kind, EventKind::kReply);
  EXPECT_EQ(evs[0].status, chafon::kStatusComplete);
  EXPECT_TRUE(codec.ends_round(evs[0]));
}

TEST(ChafonDecoder, BadCrcGarbageAndSplitsResync) {
  const auto a = hex("15 00 01 03 01 01 0C E2 80 68 94 00 00 50 0A 9D 22 98 C6 48 25 7E");
  const auto b = hex("0D 00 01 03 01 01 04 11 10 01 BA 46 5D 27");
  auto bad = a;
  bad[9] ^= 0x10;
  std::vector<uint8_t> s = hex("00 37 FF 15 01 02");
  s.insert(s.end(), bad.begin(), bad.end());
  s.insert(s.end(), b.begin(), b.end());
  s.insert(s.end(), a.begin(), a.end());
  for (std::size_t chunk : {std::size_t{1}, std::size_t{4}, std::size_t{0}}) {
    chafon::ChafonCodec codec;
    const auto tags = tags_of(decode_all(codec, s, chunk, true));
    ASSERT_EQ(tags.size(), 2u) << chunk;
    EXPECT_EQ(tags[0].tag.epc.view(), "111001BA");
    EXPECT_EQ(tags[1].tag.epc.view(), "E28068940000500A9D2298C6");
    EXPECT_GE(codec.stats().checksum_errors, 1u);
  }
}

TEST(ChafonDecoder, SeveralTagsInOneFrame) {
  // 288 layout, ant 2, two tags, built with the codec's CRC.
  const auto data = hex("03 02 02 04 11 22 33 44 50 02 AB CD 60");
  uint8_t f[64];
  const std::size_t n = chafon::encode(0x00, 0x01, data.data(), data.size(), f, sizeof f);
  chafon::ChafonCodec codec;
  const auto evs = decode_all(codec, std::vector<uint8_t>(f, f + n));
  // encode() has no status byte; the first data byte 0x03 is the status here.
  const auto tags = tags_of(evs);
  ASSERT_EQ(tags.size(), 2u);
  EXPECT_EQ(tags[0].tag.epc.view(), "11223344");
  EXPECT_EQ(tags[0].tag.antenna, 2);
  EXPECT_EQ(tags[1].tag.epc.view(), "ABCD");
  EXPECT_EQ(tags[1].rssi_raw, 0x60);
}

}  // namespace
}  // namespace hips::drivers::rfid
