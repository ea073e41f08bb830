// SerialTagReader driving the polled HID protocol over an in-memory simulated Fongwah reader
// (message-oriented stream: one report per read), including an unplug/replug.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <string>
#include <thread>
#include <vector>

#include "drivers/rfid/fongwah_hid.hpp"
#include "drivers/rfid/serial_tag_reader.hpp"
#include "drivers/rfid/threaded_tag_reader.hpp"
#include "hal/byte_stream.hpp"

namespace hips::drivers::rfid {
namespace {

/// Behaves like the reader: answers [03 02 'U' 80] with the number of tags in the field and each
/// [03 02 'U' 91] with the next tag's record.
class SimulatedHidReader final : public hal::ByteStream {
 public:
  explicit SimulatedHidReader(std::vector<std::vector<uint8_t>> field) : field_(std::move(field)) {}

  hal::IoResult read(uint8_t* buf, std::size_t max, int timeout_ms) override {
    if (!open_) return {hal::IoStatus::kClosed, 0};
    if (out_.empty()) {
      if (timeout_ms > 0) std::this_thread::sleep_for(std::chrono::milliseconds(timeout_ms));
      return {hal::IoStatus::kTimeout, 0};
    }
    const std::vector<uint8_t> r = out_.front();
    out_.pop_front();
    const std::size_t n = std::min(max, r.size());
    std::copy(r.begin(), r.begin() + static_cast<long>(n), buf);
    return {hal::IoStatus::kOk, n};
  }
  hal::IoResult write(const uint8_t* buf, std::size_t len) override {
    if (!open_) return {hal::IoStatus::kClosed, 0};
    if (len != 64 || buf[1] != 0x02 || buf[2] != 'U') return {hal::IoStatus::kError, 0};
    std::vector<uint8_t> r(64, 0);
    r[1] = 0x02;
    r[2] = 'U';
    if (buf[3] == hid::kCmdInventory) {
      ++inventories;
      r[0] = 0x06;
      r[4] = static_cast<uint8_t>(field_.size());
      next_ = 0;
    } else if (buf[3] == hid::kCmdNextTag && next_ < field_.size()) {
      const auto& epc = field_[next_++];
      r[0] = static_cast<uint8_t>(9 + epc.size());
      r[3] = hid::kCmdNextTag;
      r[7] = 1;  // count
      r[8] = static_cast<uint8_t>(epc.size() + 1);
      r[9] = 3;  // read count
      std::copy(epc.begin(), epc.end(), r.begin() + 10);
    } else {
      return {hal::IoStatus::kOk, len};  // unanswered
    }
    out_.push_back(r);
    return {hal::IoStatus::kOk, len};
  }
  bool is_open() const override { return open_; }
  bool reopen() override {
    ++opens;
    open_ = plugged;
    out_.clear();
    return open_;
  }
  void close() override { open_ = false; }
  const char* last_error() const override { return open_ ? "" : "unplugged"; }

  void unplug() {
    plugged = false;
    open_ = false;
  }
  bool plugged = true;
  int inventories = 0;
  int opens = 0;

 private:
  std::vector<std::vector<uint8_t>> field_;
  std::deque<std::vector<uint8_t>> out_;
  std::size_t next_ = 0;
  bool open_ = false;
};

TEST(SerialTagReaderHid, PollsEveryTagOfEveryRoundAndRateLimitsRounds) {
  const std::vector<std::vector<uint8_t>> field = {
      {0xE2, 0x00, 0x00, 0x01},
      {0x30, 0x08, 0x33, 0xB2, 0xDD, 0xD9, 0x01, 0x40, 0x00, 0x00, 0x00, 0x01}};
  auto stream = std::make_unique<SimulatedHidReader>(field);
  SimulatedHidReader* sim = stream.get();
  int64_t t = 0;
  ReaderTiming timing;
  timing.io_timeout_ms = 0;
  timing.backoff_min_us = 20'000;
  SerialTagReader reader(
      std::make_unique<hid::FongwahHidCodec>(), std::move(stream), [&t] { return t; }, timing);
  std::vector<std::string> got;
  for (t = 0; t < 1'000'000; t += 1000) {
    reader.service(t);
    TagRead r;
    while (reader.poll(r)) {
      got.emplace_back(r.epc.view());
      EXPECT_EQ(r.t_us, t);
      EXPECT_TRUE(std::isnan(r.rssi_dbm));  // this reader reports no RSSI
    }
  }
  // One round every 50 ms (min_round_interval) over 1 s: about 20 rounds of 2 tags each.
  EXPECT_GE(sim->inventories, 18);
  EXPECT_LE(sim->inventories, 22);
  ASSERT_GE(got.size(), 34u);
  for (std::size_t i = 0; i + 1 < got.size(); i += 2) {
    EXPECT_EQ(got[i], "E2000001");
    EXPECT_EQ(got[i + 1], "300833B2DDD9014000000001");
  }
  EXPECT_FALSE(reader.health().disconnected);

  // Unplugged: reads stop, the reader counts a disconnect and retries with back-off.
  sim->unplug();
  const std::size_t before = got.size();
  for (; t < 1'300'000; t += 1000) {
    reader.service(t);
    TagRead r;
    while (reader.poll(r)) got.emplace_back(r.epc.view());
  }
  EXPECT_TRUE(reader.health().disconnected);
  EXPECT_EQ(reader.health().disconnects, 1u);
  EXPECT_LE(got.size(), before + 2);
  const int opens_unplugged = sim->opens;
  EXPECT_LE(opens_unplugged, 1 + 6);  // 20, 40, 80, 160 ms ... within 300 ms: a few attempts

  // Replugged: it reconnects and the reads resume.
  sim->plugged = true;
  for (; t < 2'500'000; t += 1000) {
    reader.service(t);
    TagRead r;
    while (reader.poll(r)) got.emplace_back(r.epc.view());
  }
  EXPECT_FALSE(reader.health().disconnected);
  EXPECT_EQ(reader.health().reconnects, 1u);
  EXPECT_GT(got.size(), before + 20);
}

TEST(SerialTagReaderHid, QueueOverflowKeepsTheNewestReads) {
  std::vector<std::vector<uint8_t>> field;
  for (int i = 0; i < 10; ++i) field.push_back({0xAA, static_cast<uint8_t>(i)});
  auto stream = std::make_unique<SimulatedHidReader>(field);
  int64_t t = 0;
  ReaderTiming timing;
  timing.io_timeout_ms = 0;
  SerialTagReader reader(
      std::make_unique<hid::FongwahHidCodec>(), std::move(stream), [&t] { return t; }, timing);
  for (t = 0; t < 2'000'000; t += 1000) reader.service(t);  // nobody polls
  const ReaderHealth h = reader.health();
  EXPECT_GT(h.reads, SerialTagReader::kQueueSize);
  EXPECT_EQ(h.dropped_reads, h.reads - SerialTagReader::kQueueSize);
  TagRead r, last;
  std::size_t n = 0;
  while (reader.poll(r)) {
    last = r;
    ++n;
  }
  EXPECT_EQ(n, SerialTagReader::kQueueSize);
  EXPECT_GT(last.t_us, 1'900'000);  // the newest survived
}

TEST(ThreadedTagReader, DeliversReadsFromItsOwnThread) {
  const std::vector<std::vector<uint8_t>> field = {{0xE2, 0x00, 0x00, 0x07}};
  auto now = [] {
    return std::chrono::duration_cast<std::chrono::microseconds>(
               std::chrono::steady_clock::now().time_since_epoch())
        .count();
  };
  ReaderTiming timing;
  timing.io_timeout_ms = 2;
  auto inner =
      std::make_unique<SerialTagReader>(std::make_unique<hid::FongwahHidCodec>(),
                                        std::make_unique<SimulatedHidReader>(field), now, timing);
  ThreadedTagReader reader(std::move(inner), now);
  reader.start();
  std::vector<TagRead> got;
  const int64_t t0 = now();
  while (got.size() < 5 && now() - t0 < 2'000'000) {
    TagRead r;
    while (reader.poll(r)) got.push_back(r);
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  reader.stop();
  ASSERT_GE(got.size(), 5u);
  for (const auto& r : got) EXPECT_EQ(r.epc.view(), "E2000007");
  EXPECT_GE(reader.health().reads, 5u);
  EXPECT_FALSE(reader.health().disconnected);
  // Rounds are rate-limited to 50 ms; the probe round and the first inventory run back to
  // back, so 5 reads span at least 3 intervals.
  EXPECT_GE(got[4].t_us - got[0].t_us, 140'000);
}

}  // namespace
}  // namespace hips::drivers::rfid
