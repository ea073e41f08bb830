// Lock-free hand-over between one producer thread (a reader's I/O thread) and one consumer
// thread (the navigation loop): neither side ever waits for the other, takes a lock or
// allocates, so a SCHED_FIFO loop cannot be held up by a normal-priority reader thread.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>

namespace hips::drivers::rfid {

/// Fixed-size single-producer/single-consumer FIFO. push() from the producer thread only,
/// pop() from the consumer thread only. A full ring refuses the item and counts it
/// (overflows()): the producer cannot drop the oldest without racing the consumer.
template <typename T, std::size_t N>
class SpscRing {
  static_assert(N >= 2 && (N & (N - 1)) == 0, "capacity must be a power of two");

 public:
  static constexpr std::size_t capacity() { return N; }

  /// Producer side. False (item lost, counted) when the ring is full.
  bool push(const T& item) {
    const std::size_t head = head_.load(std::memory_order_relaxed);
    const std::size_t tail = tail_.load(std::memory_order_acquire);
    if (head - tail == N) {
      overflows_.store(overflows_.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
      return false;
    }
    slots_[head & (N - 1)] = item;
    head_.store(head + 1, std::memory_order_release);
    return true;
  }

  /// Consumer side. False when empty.
  bool pop(T& out) {
    const std::size_t tail = tail_.load(std::memory_order_relaxed);
    const std::size_t head = head_.load(std::memory_order_acquire);
    if (head == tail) return false;
    out = slots_[tail & (N - 1)];
    tail_.store(tail + 1, std::memory_order_release);
    return true;
  }

  /// Items refused because the ring was full (readable from either thread).
  uint64_t overflows() const { return overflows_.load(std::memory_order_relaxed); }

 private:
  std::array<T, N> slots_{};
  alignas(64) std::atomic<std::size_t> head_{0};  ///< next slot to write (producer-owned)
  alignas(64) std::atomic<std::size_t> tail_{0};  ///< next slot to read (consumer-owned)
  std::atomic<uint64_t> overflows_{0};            ///< written by the producer only
};

/// The newest value published by one producer thread, read by one consumer thread (triple
/// buffer): publish() never waits, latest() returns the most recent complete value.
template <typename T>
class LatestValue {
 public:
  /// Producer side.
  void publish(const T& value) {
    slots_[back_] = value;
    const uint8_t old =
        middle_.exchange(static_cast<uint8_t>(back_ | kFresh), std::memory_order_acq_rel);
    back_ = old & kIndex;
  }

  /// Consumer side: the newest published value (a default T before the first publish()).
  const T& latest() {
    if ((middle_.load(std::memory_order_relaxed) & kFresh) != 0) {
      const uint8_t old = middle_.exchange(front_, std::memory_order_acq_rel);
      front_ = old & kIndex;
    }
    return slots_[front_];
  }

 private:
  static constexpr uint8_t kIndex = 0x03;
  static constexpr uint8_t kFresh = 0x04;
  std::array<T, 3> slots_{};
  uint8_t back_ = 0;                ///< producer-owned slot
  std::atomic<uint8_t> middle_{1};  ///< hand-over slot (+ kFresh when not yet taken)
  uint8_t front_ = 2;               ///< consumer-owned slot
};

}  // namespace hips::drivers::rfid
