// Vendor-HID (Fongwah) report codec against vectors_second.md appendix B and the layout it cites.
#include <gtest/gtest.h>

#include "drivers/rfid/fongwah_hid.hpp"
#include "tests/drivers/rfid/test_util.hpp"

namespace hips::drivers::rfid {
namespace {

using test::bytes_of;
using test::hex;

std::vector<uint8_t> report(const std::string& h) {
  auto r = hex(h);
  r.resize(hid::kReportSize, 0);
  return r;
}

std::vector<ReaderEvent> feed_reports(hid::FongwahHidCodec& c,
                                      const std::vector<std::vector<uint8_t>>& reps) {
  std::vector<ReaderEvent> out;
  ReaderEvent ev;
  for (const auto& r : reps) {
    EXPECT_EQ(c.feed(r.data(), r.size()), r.size());
    while (c.next(ev)) out.push_back(ev);
  }
  return out;
}

TEST(HidEncoder, InventoryAndNextTagReports) {
  Command c;
  hid::cmd_inventory(c);
  EXPECT_EQ(bytes_of(c), report("03 02 55 80"));
  EXPECT_EQ(c.len, 64);
  hid::cmd_next_tag(c);
  EXPECT_EQ(bytes_of(c), report("03 02 55 91"));
  hid::cmd_beep(0x05, 0x32, c);
  EXPECT_EQ(bytes_of(c), report("03 02 55 05 32"));
}

TEST(HidDecoder, TagReplyRecords) {
  const auto m = report("23 02 55 91 00 00 00 01 0D 01 E2 00 30 16 66 13 01 21 15 50 74 EF");
  std::vector<std::string> epcs;
  std::vector<int> counts;
  const int n = hid::decode_tag_reply(m.data(), m.size(), [&](const Epc& e, int rc) {
    epcs.emplace_back(e.view());
    counts.push_back(rc);
  });
  EXPECT_EQ(n, 1);
  ASSERT_EQ(epcs.size(), 1u);
  EXPECT_EQ(epcs[0], "E200301666130121155074EF");
  EXPECT_EQ(counts[0], 1);
}

TEST(HidDecoder, TagReplyWithRecordOverrunningTheMessageIsMalformed) {
  const auto m = report("0C 02 55 91 00 00 00 01 0D 01 E2 00 30");
  EXPECT_EQ(hid::decode_tag_reply(m.data(), m.size(), [](const Epc&, int) {}), -1);
}

TEST(HidCodec, InventoryRoundFetchesEveryAnnouncedTag) {
  hid::FongwahHidCodec codec;
  Command c;
  codec.start_command(c);
  EXPECT_EQ(bytes_of(c), report("03 02 55 80"));
  // Documented reply: [06 02 'U' 00 02] -> 2 tags.
  auto evs = feed_reports(codec, {report("06 02 55 00 02")});
  EXPECT_TRUE(evs.empty());
  ASSERT_TRUE(codec.pending_command(c));
  EXPECT_EQ(bytes_of(c), report("03 02 55 91"));
  EXPECT_FALSE(codec.pending_command(c));  // one fetch at a time
  evs = feed_reports(codec,
                     {report("23 02 55 91 00 00 00 01 0D 01 30 08 33 B2 DD D9 01 40 00 00 00 01")});
  ASSERT_EQ(evs.size(), 1u);
  EXPECT_EQ(evs[0].kind, EventKind::kTag);
  EXPECT_EQ(evs[0].tag.epc.view(), "300833B2DDD9014000000001");
  ASSERT_TRUE(codec.pending_command(c));
  evs = feed_reports(codec,
                     {report("23 02 55 91 00 00 00 01 0D 02 E2 00 40 74 85 0A 01 03 16 30 70 E1")});
  ASSERT_EQ(evs.size(), 2u);
  EXPECT_EQ(evs[0].tag.epc.view(), "E2004074850A0103163070E1");
  EXPECT_EQ(evs[0].read_count, 2);
  EXPECT_EQ(evs[1].kind, EventKind::kReply);  // round over
  EXPECT_TRUE(codec.ends_round(evs[1]));
  EXPECT_FALSE(codec.pending_command(c));
}

TEST(HidCodec, NoTagsEndsTheRoundAtOnce) {
  hid::FongwahHidCodec codec;
  Command c;
  codec.start_command(c);
  const auto evs = feed_reports(codec, {report("06 02 55 00 00")});
  ASSERT_EQ(evs.size(), 1u);
  EXPECT_TRUE(codec.ends_round(evs[0]));
  EXPECT_TRUE(evs[0].ok);
}

TEST(HidCodec, ContinuedReportsAreReassembled) {
  hid::FongwahHidCodec codec;
  Command c;
  codec.start_command(c);
  feed_reports(codec, {report("06 02 55 00 01")});
  ASSERT_TRUE(codec.pending_command(c));
  // A 0x91 reply split over two reports: [3F + 63 bytes] then [L + rest].
  std::vector<uint8_t> payload = hex("02 55 91 00 00 00 06");
  std::vector<std::string> want;
  for (int i = 0; i < 6; ++i) {
    std::vector<uint8_t> epc(12, 0);
    epc[0] = 0xE2;
    epc[11] = static_cast<uint8_t>(i + 1);
    payload.push_back(13);
    payload.push_back(1);
    payload.insert(payload.end(), epc.begin(), epc.end());
    Epc e;
    ASSERT_TRUE(epc_from_bytes(epc.data(), epc.size(), e));
    want.emplace_back(e.view());
  }
  ASSERT_GT(payload.size(), 63u);
  std::vector<uint8_t> r1(64, 0), r2(64, 0);
  r1[0] = 0x3F;
  std::copy(payload.begin(), payload.begin() + 63, r1.begin() + 1);
  const std::size_t rest = payload.size() - 63;
  r2[0] = static_cast<uint8_t>(rest);
  std::copy(payload.begin() + 63, payload.end(), r2.begin() + 1);
  const auto evs = feed_reports(codec, {r1, r2});
  std::vector<std::string> got;
  for (const auto& e : evs)
    if (e.kind == EventKind::kTag) got.emplace_back(e.tag.epc.view());
  EXPECT_EQ(got, want);
}

TEST(HidCodec, GarbageReportsAreCountedAndIgnored) {
  hid::FongwahHidCodec codec;
  const auto evs = feed_reports(codec, {report("FF FF FF"), report("05 01 41 00"), {0x01}});
  EXPECT_TRUE(evs.empty());
  EXPECT_EQ(codec.stats().unknown_frames + codec.stats().length_errors, 3u);
}

}  // namespace
}  // namespace hips::drivers::rfid
