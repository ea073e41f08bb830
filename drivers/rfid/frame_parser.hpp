// Shared receive side of the byte-stream reader protocols (ThingMagic, R2000, Chafon): a
// fixed-size buffer, the parser counters and the hunt/wait/resync loop. Each protocol keeps
// its own framing rules (sync byte, length field, checksum) in a `check` function that only
// says what to do with the bytes at the front of the buffer. No heap, no I/O.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "drivers/rfid/reader_codec.hpp"

namespace hips::drivers::rfid {

/// Fixed-capacity FIFO of decoded events (codecs whose one frame/line yields several events).
template <std::size_t N>
class EventQueue {
 public:
  /// False (event dropped) when full.
  bool push(const ReaderEvent& ev) {
    if (size_ == N) return false;
    items_[(head_ + size_) % N] = ev;
    ++size_;
    return true;
  }
  bool pop(ReaderEvent& out) {
    if (size_ == 0) return false;
    out = items_[head_];
    head_ = (head_ + 1) % N;
    --size_;
    return true;
  }
  std::size_t size() const { return size_; }
  void clear() { head_ = size_ = 0; }

 private:
  std::array<ReaderEvent, N> items_{};
  std::size_t head_ = 0;
  std::size_t size_ = 0;
};

/// What a protocol's check function decided about the bytes at the front of the buffer.
struct FrameVerdict {
  enum class Kind : uint8_t {
    kWait,   ///< frame incomplete: wait for bytes (on idle: drop `n` and rescan)
    kSkip,   ///< not a frame start: drop `n` bytes (and bump `counter` if set), rescan
    kFrame,  ///< a complete, checked frame of `n` bytes
  };
  Kind kind = Kind::kWait;
  std::size_t n = 1;
  uint64_t CodecStats::*counter = nullptr;

  static FrameVerdict wait(std::size_t idle_drop = 1) { return {Kind::kWait, idle_drop, nullptr}; }
  static FrameVerdict skip(std::size_t n = 1) { return {Kind::kSkip, n, nullptr}; }
  /// Drops one byte and counts the reason (&CodecStats::length_errors / checksum_errors).
  static FrameVerdict reject(uint64_t CodecStats::*why) { return {Kind::kSkip, 1, why}; }
  static FrameVerdict frame(std::size_t len) { return {Kind::kFrame, len, nullptr}; }
  /// Front byte is not `sync`: skip up to the next `sync` (or everything buffered).
  static FrameVerdict hunt(const uint8_t* p, std::size_t size, uint8_t sync) {
    std::size_t k = 1;
    while (k < size && p[k] != sync) ++k;
    return skip(k);
  }
};

/// Receive buffer + counters + resync state of one byte-stream codec.
template <std::size_t N>
class FrameStream {
 public:
  std::size_t feed(const uint8_t* data, std::size_t n) {
    if (n > 0) flush_ = false;
    return buf_.push(data, n);
  }
  void on_idle() { flush_ = true; }
  std::size_t size() const { return buf_.size(); }
  void reset() {
    buf_.clear();
    flush_ = false;
    hunting_ = false;
  }
  const CodecStats& stats() const { return stats_; }
  CodecStats& stats() { return stats_; }

  /// Runs the parser until `on_frame` returns true (then true) or more bytes are needed
  /// (false). check(p, size) -> FrameVerdict looks at the buffered bytes (size >= 1);
  /// on_frame(frame, len) -> bool gets each frame that passed (counted as frames_ok) before
  /// it is consumed. One resync is counted per run of dropped bytes.
  template <typename Check, typename OnFrame>
  bool next(Check&& check, OnFrame&& on_frame) {
    for (;;) {
      const std::size_t size = buf_.size();
      if (size == 0) return false;
      const uint8_t* p = buf_.data();
      const FrameVerdict v = check(p, size);
      switch (v.kind) {
        case FrameVerdict::Kind::kWait:
          if (!flush_) return false;
          drop(v.n);
          break;
        case FrameVerdict::Kind::kSkip:
          if (v.counter != nullptr) ++(stats_.*v.counter);
          drop(v.n);
          break;
        case FrameVerdict::Kind::kFrame: {
          ++stats_.frames_ok;
          hunting_ = false;
          const bool stop = on_frame(p, v.n);
          buf_.consume(v.n);
          if (stop) return true;
          break;
        }
      }
    }
  }

 private:
  void drop(std::size_t n) {
    if (!hunting_) ++stats_.resyncs;
    hunting_ = true;
    stats_.discarded_bytes += n;
    buf_.consume(n);
  }

  ByteBuffer<N> buf_;
  CodecStats stats_;
  bool flush_ = false;    ///< stream idle: an incomplete frame is a false start
  bool hunting_ = false;  ///< inside a run of dropped bytes
};

/// ReaderCodec whose receive side is a FrameStream (feed/idle/buffered/reset/stats shared).
template <std::size_t N>
class FramedCodec : public ReaderCodec {
 public:
  std::size_t feed(const uint8_t* data, std::size_t n) override { return rx_.feed(data, n); }
  void on_idle() override { rx_.on_idle(); }
  std::size_t buffered() const override { return rx_.size(); }
  void reset() override { rx_.reset(); }
  const CodecStats& stats() const override { return rx_.stats(); }

 protected:
  /// One event per frame: decode(frame, len, out) -> false counts a bad record and parsing
  /// goes on with the next frame.
  template <typename Check, typename Decode>
  bool next_event(ReaderEvent& out, Check&& check, Decode&& decode) {
    return rx_.next(check, [&](const uint8_t* f, std::size_t len) {
      out.clear();
      if (decode(f, len, out)) return true;
      ++rx_.stats().bad_records;
      return false;
    });
  }

  FrameStream<N> rx_;
};

/// Fills `out` from a protocol's encode(addr, cmd, data, n, buf, cap); the reply carries `cmd`.
template <typename Encode>
void encode_command(Encode&& encode, uint8_t addr, uint8_t cmd, const uint8_t* data, std::size_t n,
                    Command& out) {
  out.len = static_cast<uint16_t>(encode(addr, cmd, data, n, out.bytes.data(), out.bytes.size()));
  out.reply_op = cmd;
}

}  // namespace hips::drivers::rfid
