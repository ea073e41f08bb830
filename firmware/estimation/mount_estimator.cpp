#include "firmware/estimation/mount_estimator.hpp"

#include <algorithm>
#include <cmath>

#include "firmware/estimation/avx_clones.hpp"

namespace hips::estimation {

HIPS_AVX_CLONES void MountEstimator::update(double dt, const Vec2& a_h_level, double a_v_filtered,
                                            bool walking) {
  if (!(dt > 0.0) || !a_h_level.allFinite() || !std::isfinite(a_v_filtered)) return;
  if (!primed_) {
    f1_ = f2_ = a_h_level;
    prev_av_ = a_v_filtered;
    primed_ = true;
    return;
  }
  const double a = 1.0 - lp_exp_(dt, -2.0 * kPi * s_.lp_cutoff_hz * dt);
  f1_ += a * (a_h_level - f1_);
  f2_ += a * (f1_ - f2_);
  const double rate = (a_v_filtered - prev_av_) / dt;
  prev_av_ = a_v_filtered;
  if (!walking) return;
  const double keep = memory_exp_(dt, -dt / s_.memory_s);
  const Vec2 e = f2_ * rate * dt;
  sum_ *= keep;
  mag_ *= keep;
  last_sum_ *= keep;
  last_mag_ *= keep;
  step_sum_ = keep * step_sum_ + e;
  step_mag_ = keep * step_mag_ + e.norm();
}

void MountEstimator::on_gap() {
  primed_ = false;
  last_sum_ = step_sum_ = Vec2::Zero();
  last_mag_ = step_mag_ = 0.0;
  last_straight_ = false;
  headings_ = 0;
}

void MountEstimator::on_step(double heading_rad) {
  // The last step's evidence is kept when the strides ending at it and at this step were both
  // straight: a turn that sets in late in a step shows in the next step's heading.
  const bool straight =
      headings_ == 2 && std::abs(wrap_pi(heading_rad - step_heading_[1])) <= s_.max_stride_turn_rad;
  step_heading_[1] = step_heading_[0];
  step_heading_[0] = heading_rad;
  headings_ = std::min(headings_ + 1, 2);
  ++steps_;
  // A step walked before the gait was confirmed (released with the bout) has no evidence.
  if (straight && last_straight_ && last_mag_ > 0.0) {
    sum_ += last_sum_;
    mag_ += last_mag_;
    ++straight_steps_;
  }
  last_straight_ = straight;
  last_sum_ = step_sum_;
  last_mag_ = step_mag_;
  step_sum_.setZero();
  step_mag_ = 0.0;
  coherence_ = mag_ > 0.0 ? sum_.norm() / mag_ : 0.0;
  if (steps_ >= s_.lock_steps && straight_steps_ >= s_.min_straight_steps &&
      coherence_ >= s_.min_coherence) {
    locked_ = true;
    const double est = std::atan2(sum_.y(), sum_.x());
    const double s2 = s_.estimate_spread_rad * s_.estimate_spread_rad;
    offset_ = est * est / (est * est + s2) * est;
  }
}

}  // namespace hips::estimation
