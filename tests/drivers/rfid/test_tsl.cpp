// TSL ASCII 2 against the vectors of /work/shared/rfid/bluetooth_ascii.md.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "drivers/rfid/tsl.hpp"
#include "tests/drivers/rfid/sim_readers.hpp"
#include "tests/drivers/rfid/test_util.hpp"

namespace hips::drivers::rfid {
namespace {

using test::ascii;
using test::bytes_of;
using test::decode_all;
using test::tags_of;

// The documented vectors come from `.iv` without -pc/-c: decode them without the EPC check.
tsl::TslSettings unchecked() {
  tsl::TslSettings s;
  s.check_epc = false;
  return s;
}

TEST(TslEncoder, InventoryCommandWithRssi) {
  Command c;
  tsl::cmd_inventory(c);
  EXPECT_EQ(bytes_of(c), ascii(".iv -r on -pc on -c on\r\n"));
  EXPECT_EQ(c.reply_op, 0);
  tsl::cmd_inventory_parameters(std::nan(""), c);
  EXPECT_EQ(bytes_of(c), ascii(".iv -n -r on -pc on -c on\r\n"));
  tsl::cmd_inventory_parameters(25.0, c);
  EXPECT_EQ(bytes_of(c), ascii(".iv -n -r on -pc on -c on -o 25\r\n"));
}

TEST(TslDecoder, StockyCommlinkVector) {
  tsl::TslCodec codec(unchecked());
  const auto evs =
      decode_all(codec, ascii("CS: .iv\r\nEP: 000000000000000000001242\r\nRI: -61\r\nOK:\r\n\r\n"));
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
  tsl::TslCodec codec(unchecked());
  const auto evs =
      decode_all(codec, ascii("CS: .iv -r on\r\nEP: 000000000000000000001242\r\nRI: -61\r\n"
                              "EP: 3034257BF7194E4000001A85\r\nOK:\r\n"));
  const auto tags = tags_of(evs);
  ASSERT_EQ(tags.size(), 2u);
  EXPECT_EQ(tags[0].tag.epc.view(), "000000000000000000001242");
  EXPECT_EQ(tags[1].tag.epc.view(), "3034257BF7194E4000001A85");
  EXPECT_TRUE(std::isnan(tags[1].tag.rssi_dbm));  // no RI: line for it: RSSI unknown
  EXPECT_EQ(evs.back().kind, EventKind::kReply);
}

TEST(TslDecoder, ErrorTerminatorCarriesTheCode) {
  tsl::TslCodec codec(unchecked());
  const auto evs = decode_all(codec, ascii("CS: .iv\r\nER: 005\r\n"));
  ASSERT_EQ(evs.size(), 1u);
  EXPECT_FALSE(evs[0].ok);
  EXPECT_EQ(evs[0].status, 5);
}

TEST(TslDecoder, BadLinesAreCountedNotDecoded) {
  tsl::TslCodec codec(unchecked());
  const auto evs = decode_all(
      codec, ascii("EP: 12G4\r\nEP: 123\r\nRI: -61\r\nhello\r\nEP: ABCD\r\nRI: x\r\nOK:\r\n"));
  const auto tags = tags_of(evs);
  ASSERT_EQ(tags.size(), 1u);
  EXPECT_EQ(tags[0].tag.epc.view(), "ABCD");
  EXPECT_TRUE(std::isnan(tags[0].tag.rssi_dbm));
  EXPECT_EQ(codec.stats().bad_records, 4u);  // non-hex, odd length, RI without EP, RI not a number
  EXPECT_EQ(codec.stats().unknown_frames, 1u);
}

TEST(TslDecoder, OverlongLineIsDroppedAndTheNextLineDecoded) {
  tsl::TslCodec codec(unchecked());
  std::string s = "EP: " + std::string(600, 'A') + "\r\nEP: 1234\r\nRI: -40\r\n";
  const auto tags = tags_of(decode_all(codec, ascii(s), 7));
  ASSERT_EQ(tags.size(), 1u);
  EXPECT_EQ(tags[0].tag.epc.view(), "1234");
  EXPECT_EQ(codec.stats().length_errors, 1u);
}

TEST(TslDecoder, IdleFlushesAnEpWithoutRi) {
  tsl::TslCodec codec(unchecked());
  const auto tags = tags_of(decode_all(codec, ascii("EP: 1234\r\n"), 0, true));
  ASSERT_EQ(tags.size(), 1u);
}

TEST(TslDecoder, CheckedRecordIsDeliveredWithItsRssi) {
  tsl::TslCodec codec;
  const auto tags = tags_of(decode_all(
      codec, ascii("CS: .iv\r\n" + sim::tsl_record("3034257BF7194E4000001A85", -50) + "OK:\r\n")));
  ASSERT_EQ(tags.size(), 1u);
  EXPECT_EQ(tags[0].tag.epc.view(), "3034257BF7194E4000001A85");
  EXPECT_DOUBLE_EQ(tags[0].tag.rssi_dbm, -50.0);
}

// GIVEN records whose EPC, PC or CRC do not agree WHEN decoded with the check THEN none is
// delivered and each is counted.
TEST(TslDecoder, RecordsThatDoNotFitThePcOrCrcAreRejected) {
  const std::string good = sim::tsl_record("3034257BF7194E4000001A85", -50);
  std::string wrong_epc = good;
  wrong_epc[5] = '1';  // 3034.. -> 3134..: same length, the CRC no longer fits
  std::string short_epc = good;
  short_epc.erase(4, 4);  // 10 bytes against a PC of 6 words
  const std::string no_pc = "EP: 3034257BF7194E4000001A85\r\nRI: -50\r\n";
  tsl::TslCodec codec;
  const auto tags = tags_of(decode_all(codec, ascii(wrong_epc + short_epc + no_pc + "OK:\r\n")));
  EXPECT_TRUE(tags.empty());
  EXPECT_EQ(codec.stats().checksum_errors, 1u);
  EXPECT_EQ(codec.stats().length_errors, 1u);
  EXPECT_EQ(codec.stats().bad_records, 1u);
}

}  // namespace
}  // namespace hips::drivers::rfid
