// The LSM6DSOX's timestamp counter (32 bits, nominally 25 us per tick, from the chip's own
// oscillator, which runs up to a few per mille off) mapped to CLOCK_MONOTONIC.
//
// Observations are pairs (counter read over the bus, midpoint of the CLOCK_MONOTONIC stamps
// taken just before and after that read). A least-squares line over a window of observations
// spaced at least kMinSpacingNs apart gives the drift (ns per tick) and the offset; an
// observation that misses the line by more than kJumpNs is a jump (counter reset, chip reset,
// process clock step) and restarts the offset from it, keeping the oscillator's fitted rate.
// Fixed storage, no allocation.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

namespace hips::drivers::imu {

class ChipClock {
 public:
  static constexpr std::size_t kWindow = 32;
  static constexpr int64_t kMinSpacingNs = 250'000'000;  ///< window spans ~8 s
  static constexpr int64_t kMinSpanNs = 2'000'000'000;   ///< fit the drift only over >= 2 s
  static constexpr int64_t kJumpNs = 2'000'000;          ///< larger residuals are jumps
  static constexpr int64_t kMaxBracketNs = 1'000'000;    ///< slower reads are not used

  explicit ChipClock(int64_t nominal_tick_ns) : nominal_tick_ns_(nominal_tick_ns) {}

  /// One reading of the counter, bracketed by CLOCK_MONOTONIC before/after the bus read.
  /// Returns false when the bracket is too wide to use (the thread was preempted).
  bool observe(uint32_t ticks, int64_t before_ns, int64_t after_ns);
  /// A counter value near the last observation, unwrapped to 64 bits.
  int64_t unwrap(uint32_t ticks) const;
  /// CLOCK_MONOTONIC ns of an unwrapped counter value. Requires valid().
  int64_t to_mono_ns(int64_t ticks) const;
  bool valid() const { return n_ > 0; }
  void reset() { n_ = 0; }

  /// The chip oscillator's error against CLOCK_MONOTONIC, ppm (+: the chip counts fast).
  double drift_ppm() const;
  uint32_t jumps() const { return jumps_; }
  int64_t last_residual_ns() const { return last_residual_ns_; }

 private:
  struct Obs {
    int64_t ticks;
    int64_t mono_ns;
  };
  void refit();
  void restart(const Obs& o, bool keep_slope);

  int64_t nominal_tick_ns_;
  std::array<Obs, kWindow> obs_{};
  std::size_t head_ = 0, n_ = 0;
  int64_t last_ticks_ = 0;
  // The fitted line: mono = ref_mono_ + (ticks - ref_ticks_) * ns_per_tick_.
  int64_t ref_ticks_ = 0, ref_mono_ = 0;
  double ns_per_tick_ = 0.0;
  uint32_t jumps_ = 0;
  int64_t last_residual_ns_ = 0;
};

}  // namespace hips::drivers::imu
