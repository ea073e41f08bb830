#include "firmware/estimation/activity.hpp"

#include <algorithm>

#include "firmware/estimation/avx_clones.hpp"

namespace hips::estimation {

void ActivityClassifier::recompute() {
  sum_ = sum2_ = 0.0;
  for (std::size_t i = 0; i < buf_.size(); ++i) {
    sum_ += buf_[i].v;
    sum2_ += buf_[i].v * buf_[i].v;
  }
}

HIPS_AVX_CLONES Activity ActivityClassifier::update(int64_t t_us, double a_v, bool step,
                                                    double step_period_s) {
  if (step) {
    have_step_ = true;
    last_step_us_ = t_us;
    if (step_period_s > 0.0) period_s_ = step_period_s;
  }
  window_s_ = std::clamp(period_s_ > 0.0 ? 2.0 * period_s_ : s_.window_min_s, s_.window_min_s,
                         s_.window_max_s);
  if (buf_.full()) {  // the ring overwrites its oldest: take it out of the sums first
    sum_ -= buf_.front().v;
    sum2_ -= buf_.front().v * buf_.front().v;
  }
  buf_.push(Point{t_us, a_v});
  sum_ += a_v;
  sum2_ += a_v * a_v;
  const auto window_us = static_cast<int64_t>(window_s_ * 1e6);
  while (buf_.size() > 1 && t_us - buf_.front().t_us > window_us) {
    sum_ -= buf_.front().v;
    sum2_ -= buf_.front().v * buf_.front().v;
    buf_.pop_front();
  }
  if (++pushes_ % 2048 == 0) recompute();  // bound the rounding drift of the running sums
  const double n = static_cast<double>(buf_.size());
  const double mean = sum_ / n;
  var_ = std::max(0.0, sum2_ / n - mean * mean);
  quiet_ = var_ < s_.variance_threshold_m2s4;

  const double hold = std::max(s_.walk_hold_s, 1.5 * period_s_);
  const bool recent_step = have_step_ && static_cast<double>(t_us - last_step_us_) * 1e-6 <= hold;
  // A counted step is a gait (the gait gate saw its rhythm): walking, however smoothly (a
  // 0.3 m/s shuffle's variance is below alpha). Without one, moving or quiet is standing.
  activity_ = recent_step ? Activity::kWalk : Activity::kStill;
  return activity_;
}

}  // namespace hips::estimation
