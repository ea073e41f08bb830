// ThreadedTagReader: the reader thread hands reads to the loop through a fixed-size SPSC ring
// (overflow counted, nothing allocated on the loop's side) and health through a triple buffer.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <memory>
#include <thread>

#include "drivers/rfid/spsc_ring.hpp"
#include "drivers/rfid/threaded_tag_reader.hpp"
#include "tests/support/alloc_counter.hpp"

namespace hips::drivers::rfid {
namespace {

/// A reader that makes `per_service` reads (stamped 0, 1, 2, ...) at each of its first
/// `services` service() calls, then idles 1 ms per call.
class CountingReader final : public TagReader {
 public:
  CountingReader(int per_service, int services) : per_service_(per_service), services_(services) {}
  bool poll(TagRead& out) override {
    if (pending_ == 0) return false;
    --pending_;
    out = TagRead{};
    out.t_us = made_++;
    out.epc.assign("E200");
    return true;
  }
  void service(int64_t now_us) override {
    (void)now_us;
    if (services_ > 0) {
      --services_;
      pending_ += per_service_;
      reads_ += static_cast<uint64_t>(per_service_);
    } else {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  }
  ReaderHealth health() const override {
    ReaderHealth h;
    h.reads = reads_;
    h.disconnected = false;
    return h;
  }

 private:
  int per_service_;
  int services_;
  int pending_ = 0;
  int64_t made_ = 0;
  uint64_t reads_ = 0;
};

int64_t now_us() {
  return std::chrono::duration_cast<std::chrono::microseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

TEST(SpscRing, RefusesAndCountsWhenFullAndKeepsTheOrder) {
  SpscRing<int, 4> ring;
  for (int i = 0; i < 6; ++i) EXPECT_EQ(ring.push(i), i < 4);
  EXPECT_EQ(ring.overflows(), 2u);
  int v = -1;
  for (int i = 0; i < 4; ++i) {
    ASSERT_TRUE(ring.pop(v));
    EXPECT_EQ(v, i);
  }
  EXPECT_FALSE(ring.pop(v));
  EXPECT_TRUE(ring.push(9));  // room again after the pops
  ASSERT_TRUE(ring.pop(v));
  EXPECT_EQ(v, 9);
}

TEST(LatestValue, TheConsumerSeesTheNewestPublishedValue) {
  LatestValue<int> box;
  EXPECT_EQ(box.latest(), 0);
  box.publish(1);
  box.publish(2);
  EXPECT_EQ(box.latest(), 2);
  EXPECT_EQ(box.latest(), 2);
  box.publish(3);
  EXPECT_EQ(box.latest(), 3);
}

// GIVEN 1000 reads made while the loop does not poll WHEN the ring (256) fills THEN the 744
// reads that did not fit are counted as dropped and the 256 oldest come out in order.
TEST(ThreadedTagReader, OverflowIsCountedAndReported) {
  ThreadedTagReader reader(std::make_unique<CountingReader>(1000, 1), now_us);
  reader.start();
  const int64_t end = now_us() + 5'000'000;
  while (reader.health().reads < 1000 && now_us() < end)
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  const ReaderHealth h = reader.health();
  EXPECT_EQ(h.reads, 1000u);
  EXPECT_EQ(h.dropped_reads, 1000u - ThreadedTagReader::kQueueSize);
  TagRead r;
  std::size_t n = 0;
  while (reader.poll(r)) {
    EXPECT_EQ(r.t_us, static_cast<int64_t>(n));
    ++n;
  }
  reader.stop();
  EXPECT_EQ(n, ThreadedTagReader::kQueueSize);
}

// GIVEN a reader thread delivering reads continuously WHEN the loop polls and reads health
// THEN the loop's thread allocates nothing.
TEST(ThreadedTagReader, TheConsumerSideAllocatesNothing) {
  ThreadedTagReader reader(std::make_unique<CountingReader>(3, 2000), now_us);
  reader.start();
  std::size_t got = 0;
  uint64_t health_reads = 0;
  const long before = hips::test::heap_allocations_this_thread();
  const int64_t end = now_us() + 300'000;
  while (now_us() < end) {
    TagRead r;
    while (reader.poll(r)) ++got;
    health_reads = reader.health().reads;
  }
  const long allocs = hips::test::heap_allocations_this_thread() - before;
  reader.stop();
  EXPECT_GT(got, 0u);
  EXPECT_GT(health_reads, 0u);
  EXPECT_EQ(allocs, 0);
  std::printf("consumer: %zu reads polled, %ld allocations\n", got, allocs);
}

}  // namespace
}  // namespace hips::drivers::rfid
