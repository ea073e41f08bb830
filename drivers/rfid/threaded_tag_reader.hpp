// Runs a TagReader's service() on its own thread so the estimation loop only ever pops reads
// (poll() takes a mutex for a few copies, never waits for I/O).
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <thread>

#include "drivers/rfid/tag_reader.hpp"

namespace hips::readers {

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

  bool poll(TagRead& out) override;
  /// Nothing to do: the thread services the reader.
  void service(int64_t now_us) override { (void)now_us; }
  /// Snapshot taken by the I/O thread after its last service(); dropped_reads includes reads
  /// lost in this wrapper's queue.
  ReaderHealth health() const override;

 private:
  void run();

  std::unique_ptr<TagReader> inner_;
  std::function<int64_t()> clock_us_;
  std::thread thread_;
  std::atomic<bool> running_{false};
  mutable std::mutex mu_;
  std::array<TagRead, kQueueSize> queue_{};
  std::size_t q_head_ = 0;
  std::size_t q_size_ = 0;
  uint64_t dropped_ = 0;
  ReaderHealth health_;
};

}  // namespace hips::readers
