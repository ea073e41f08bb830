// TSL ASCII 2 against the vectors of /work/shared/rfid/bluetooth_ascii.md.
#include <gtest/gtest.h>

#include <cmath>

#include "drivers/rfid/tsl.hpp"
#include "tests/readers/test_util.hpp"

namespace hips::readers {
namespace {

using test::ascii;
using test::bytes_of;
using test::decode_all;
using test::tags_of;

TEST(TslEncoder, InventoryCommandWithRssi) {
  Command c;
  tsl::cmd_inventory(c);
  EXPECT_EQ(bytes_of(c), ascii(".iv -r on\r\n"));
  EXPECT_EQ(c.reply_op, 0);
  tsl::cmd_inventory_parameters(std::nan(""), c);
  EXPECT_EQ(bytes_of(c), ascii(".iv -n -r on\r\n"));
  tsl::cmd_inventory_parameters(25.0, c);
  EXPECT_EQ(bytes_of(c), ascii(".iv -n -r on -o 25\r\n"));
}

TEST(TslDecoder, StockyCommlinkVector) {
  tsl::TslCodec codec;
  const auto evs = decode_all(codec, ascii("CS: .iv\r\nEP: 000000000000000000001242\r\nRI: -61\r\nOK:\r\n\r\n"));
  ASSERT_EQ(evs.size(), 2u);
  EXPECT_EQ(evs[0].kind, EventKind::kTag);
  EXPECT_EQ(evs[0].tag.epc.view(), "000000000000000000001242");
  EXPECT_DOUBLE_EQ(evs[0].tag.rssi_dbm, -61.0);
  EXPECT_EQ(evs[0].tag.antenna, -1);
  EXPECT_EQ(evs[1].kind, EventKind::kReply);
  EXPECT_TRUE(evs[1].ok);
  EXPECT_TRUE(codec.ends_round(evs[1]));
}

TEST(TslDecoder, DocumentedTwoTagResponse) {
  tsl::TslCodec codec;
  const auto evs = decode_all(codec, ascii("CS: .iv -r on\r\nEP: 000000000000000000001242\r\nRI: -61\r\n"
                                           "EP: 3034257BF7194E4000001A85\r\nOK:\r\n"));
  const auto tags = tags_of(evs);
  ASSERT_EQ(tags.size(), 2u);
  EXPECT_EQ(tags[0].tag.epc.view(), "000000000000000000001242");
  EXPECT_EQ(tags[1].tag.epc.view(), "3034257BF7194E4000001A85");
  EXPECT_TRUE(std::isnan(tags[1].tag.rssi_dbm));  // no RI: line for it: RSSI unknown
  EXPECT_EQ(evs.back().kind, EventKind::kReply);
}

TEST(TslDecoder, ErrorTerminatorCarriesTheCode) {
  tsl::TslCodec codec;
  const auto evs = decode_all(codec, ascii("CS: .iv\r\nER: 005\r\n"));
  ASSERT_EQ(evs.size(), 1u);
  EXPECT_FALSE(evs[0].ok);
  EXPECT_EQ(evs[0].status, 5);
}

TEST(TslDecoder, BadLinesAreCountedNotDecoded) {
  tsl::TslCodec codec;
  const auto evs = decode_all(codec, ascii("EP: 12G4\r\nEP: 123\r\nRI: -61\r\nhello\r\nEP: ABCD\r\nRI: x\r\nOK:\r\n"));
  const auto tags = tags_of(evs);
  ASSERT_EQ(tags.size(), 1u);
  EXPECT_EQ(tags[0].tag.epc.view(), "ABCD");
  EXPECT_TRUE(std::isnan(tags[0].tag.rssi_dbm));
  EXPECT_EQ(codec.stats().bad_records, 4u);  // non-hex, odd length, RI without EP, RI not a number
  EXPECT_EQ(codec.stats().unknown_frames, 1u);
}

TEST(TslDecoder, OverlongLineIsDroppedAndTheNextLineDecoded) {
  tsl::TslCodec codec;
  std::string s = "EP: " + std::string(600, 'A') + "\r\nEP: 1234\r\nRI: -40\r\n";
  const auto tags = tags_of(decode_all(codec, ascii(s), 7));
  ASSERT_EQ(tags.size(), 1u);
  EXPECT_EQ(tags[0].tag.epc.view(), "1234");
  EXPECT_EQ(codec.stats().length_errors, 1u);
}

TEST(TslDecoder, IdleFlushesAnEpWithoutRi) {
  tsl::TslCodec codec;
  const auto tags = tags_of(decode_all(codec, ascii("EP: 1234\r\n"), 0, true));
  ASSERT_EQ(tags.size(), 1u);
}

}  // namespace
}  // namespace hips::readers
