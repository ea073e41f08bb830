#include "drivers/imu/chip_clock.hpp"

#include <cmath>
#include <cstdlib>

namespace hips::drivers::imu {

int64_t ChipClock::unwrap(uint32_t ticks) const {
  // The nearest 64-bit value with these low 32 bits (+-2^31 ticks = +-15 h around the last one).
  const auto delta = static_cast<int32_t>(ticks - static_cast<uint32_t>(last_ticks_));
  return last_ticks_ + delta;
}

int64_t ChipClock::to_mono_ns(int64_t ticks) const {
  return ref_mono_ + std::llround(static_cast<double>(ticks - ref_ticks_) * ns_per_tick_);
}

double ChipClock::drift_ppm() const {
  if (n_ == 0 || ns_per_tick_ <= 0.0) return 0.0;
  return (static_cast<double>(nominal_tick_ns_) / ns_per_tick_ - 1.0) * 1e6;
}

void ChipClock::restart(const Obs& o, bool keep_slope) {
  head_ = 0;
  obs_[0] = o;
  n_ = 1;
  ref_ticks_ = o.ticks;
  ref_mono_ = o.mono_ns;
  if (!keep_slope) ns_per_tick_ = static_cast<double>(nominal_tick_ns_);
}

bool ChipClock::observe(uint32_t ticks, int64_t before_ns, int64_t after_ns) {
  if (after_ns - before_ns > kMaxBracketNs || after_ns < before_ns) return false;
  const Obs o{n_ == 0 ? static_cast<int64_t>(ticks) : unwrap(ticks),
              before_ns + (after_ns - before_ns) / 2};
  last_ticks_ = o.ticks;
  if (n_ == 0) {
    restart(o, false);
    return true;
  }
  last_residual_ns_ = o.mono_ns - to_mono_ns(o.ticks);
  if (std::llabs(last_residual_ns_) > kJumpNs) {
    ++jumps_;
    restart(o, true);
    return true;
  }
  const Obs& newest = obs_[(head_ + n_ - 1) % kWindow];
  if (o.mono_ns - newest.mono_ns < kMinSpacingNs) return true;
  if (n_ == kWindow) {
    head_ = (head_ + 1) % kWindow;
    --n_;
  }
  obs_[(head_ + n_) % kWindow] = o;
  ++n_;
  refit();
  return true;
}

void ChipClock::refit() {
  const Obs& first = obs_[head_];
  const Obs& last = obs_[(head_ + n_ - 1) % kWindow];
  double mt = 0.0, mm = 0.0;
  for (std::size_t i = 0; i < n_; ++i) {
    const Obs& o = obs_[(head_ + i) % kWindow];
    mt += static_cast<double>(o.ticks - first.ticks);
    mm += static_cast<double>(o.mono_ns - first.mono_ns);
  }
  mt /= static_cast<double>(n_);
  mm /= static_cast<double>(n_);
  if (last.mono_ns - first.mono_ns >= kMinSpanNs) {
    double stt = 0.0, stm = 0.0;
    for (std::size_t i = 0; i < n_; ++i) {
      const Obs& o = obs_[(head_ + i) % kWindow];
      const double dt = static_cast<double>(o.ticks - first.ticks) - mt;
      stt += dt * dt;
      stm += dt * (static_cast<double>(o.mono_ns - first.mono_ns) - mm);
    }
    if (stt > 0.0) ns_per_tick_ = stm / stt;
  }
  // The line through the window's centroid.
  ref_ticks_ = first.ticks + std::llround(mt);
  ref_mono_ = first.mono_ns + std::llround(mm - (mt - std::round(mt)) * ns_per_tick_);
}

}  // namespace hips::drivers::imu
