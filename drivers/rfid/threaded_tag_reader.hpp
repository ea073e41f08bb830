// Runs a TagReader's service() on its own thread so the estimation loop only ever pops reads.
// The two threads share no lock: reads travel through a fixed-size single-producer/
// single-consumer ring and the health snapshot through a triple buffer (spsc_ring.hpp), so the
// loop never waits for the lower-priority reader thread and allocates nothing in poll().
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <thread>

#include "drivers/rfid/spsc_ring.hpp"
#include "drivers/rfid/tag_reader.hpp"

namespace hips::drivers::rfid {

class ThreadedTagReader final : public TagReader {
 public:
  static constexpr std::size_t kQueueSize = 256;

  /// inner: a reader whose service() blocks briefly (ReaderTiming::io_timeout_ms >= 1), so the
  /// thread sleeps in poll() rather than spinning. clock_us: monotonic microseconds.
  ThreadedTagReader(std::unique_ptr<TagReader> inner, std::function<int64_t()> clock_us);
  ~ThreadedTagReader() override;
  ThreadedTagReader(const ThreadedTagReader&) = delete;
  ThreadedTagReader& operator=(const ThreadedTagReader&) = delete;

  /// Starts the I/O thread (idempotent). Constructors do no I/O.
  void start();
  /// Stops and joins the I/O thread (idempotent; also done by the destructor).
  void stop();

  /// Consumer side (one thread: the loop): pops the oldest read. Never blocks or allocates.
  bool poll(TagRead& out) override;
  /// Nothing to do: the thread services the reader.
  void service(int64_t now_us) override { (void)now_us; }
  /// Consumer side: the snapshot the I/O thread published after its last service();
  /// dropped_reads includes reads refused by the full ring (the newest are the ones lost).
  ReaderHealth health() const override;

 private:
  void run();
  void publish_health();

  std::unique_ptr<TagReader> inner_;
  std::function<int64_t()> clock_us_;
  std::thread thread_;
  std::atomic<bool> running_{false};
  SpscRing<TagRead, kQueueSize> reads_;
  mutable LatestValue<ReaderHealth> health_;
};

}  // namespace hips::drivers::rfid
