// A single-producer/single-consumer byte ring: the loop thread appends whole rows, the I/O
// thread takes them out. Sized once at start-up (no allocation after), lock-free (two atomic
// indices), a row that does not fit is refused whole (the producer counts it).
#pragma once

#include <atomic>
#include <cstddef>
#include <cstring>
#include <memory>

namespace hips::device {

class ByteRing {
 public:
  /// capacity: rounded up to a power of two (>= 64 bytes).
  explicit ByteRing(std::size_t capacity) { allocate(capacity); }
  ByteRing(const ByteRing&) = delete;
  ByteRing& operator=(const ByteRing&) = delete;

  std::size_t capacity() const { return mask_ + 1; }
  /// Set-up only (before either thread uses the ring): a new, empty buffer.
  void allocate(std::size_t capacity) {
    std::size_t c = 64;
    while (c < capacity) c <<= 1;
    buf_.reset(new char[c]);  // not zeroed: only bytes pushed are ever read
    mask_ = c - 1;
    head_.store(0);
    tail_.store(0);
  }

  // ---- producer (one thread)
  /// Appends all n bytes, or nothing when there is no room for all of them.
  bool push(const char* p, std::size_t n) {
    const std::size_t head = head_.load(std::memory_order_relaxed);
    const std::size_t tail = tail_.load(std::memory_order_acquire);
    if (n > capacity() - (head - tail)) return false;
    const std::size_t at = head & mask_;
    const std::size_t first = n < capacity() - at ? n : capacity() - at;
    std::memcpy(&buf_[at], p, first);
    std::memcpy(&buf_[0], p + first, n - first);
    head_.store(head + n, std::memory_order_release);
    return true;
  }

  // ---- consumer (one thread)
  /// The readable bytes that are contiguous in memory (0 when empty).
  std::size_t peek(const char** p) const {
    const std::size_t tail = tail_.load(std::memory_order_relaxed);
    const std::size_t head = head_.load(std::memory_order_acquire);
    const std::size_t at = tail & mask_;
    const std::size_t n = head - tail;
    *p = &buf_[at];
    return n < capacity() - at ? n : capacity() - at;
  }
  void consume(std::size_t n) {
    tail_.store(tail_.load(std::memory_order_relaxed) + n, std::memory_order_release);
  }
  /// Bytes waiting (either side; a snapshot).
  std::size_t size() const {
    return head_.load(std::memory_order_acquire) - tail_.load(std::memory_order_acquire);
  }

 private:
  std::unique_ptr<char[]> buf_;
  std::size_t mask_ = 0;
  alignas(64) std::atomic<std::size_t> head_{0};  ///< written by the producer
  alignas(64) std::atomic<std::size_t> tail_{0};  ///< written by the consumer
};

}  // namespace hips::device
