#include "firmware/estimation/mount_estimator.hpp"

#include <algorithm>
#include <cmath>

namespace hips::est {

void MountEstimator::update(double dt, const Vec2& a_h_level, double a_v_filtered, bool walking) {
  if (!(dt > 0.0) || !a_h_level.allFinite() || !std::isfinite(a_v_filtered)) return;
  if (!primed_) {
    f1_ = f2_ = a_h_level;
    prev_av_ = a_v_filtered;
    primed_ = true;
    return;
  }
  const double a = 1.0 - std::exp(-2.0 * kPi * s_.lp_cutoff_hz * dt);
  f1_ += a * (a_h_level - f1_);
  f2_ += a * (f1_ - f2_);
  const double rate = (a_v_filtered - prev_av_) / dt;
  prev_av_ = a_v_filtered;
  if (!walking) return;
  const double keep = std::exp(-dt / s_.memory_s);
  const Vec2 e = f2_ * rate * dt;
  sum_ = keep * sum_ + e;
  mag_ = keep * mag_ + e.norm();
  // The prior: prior_steps steps' worth of evidence along body x, with the same magnitude per
  // step as what is measured.
  const double per_step = steps_ > 0 ? mag_ / std::min<double>(static_cast<double>(steps_), s_.memory_steps) : 0.0;
  const Vec2 total = sum_ + Vec2(s_.prior_steps * per_step, 0.0);
  const double total_mag = mag_ + s_.prior_steps * per_step;
  coherence_ = total_mag > 0.0 ? total.norm() / total_mag : 0.0;
  if (steps_ >= s_.lock_steps && coherence_ >= s_.min_coherence) {
    locked_ = true;
    const double est = std::atan2(total.y(), total.x());
    const double s2 = s_.estimate_spread_rad * s_.estimate_spread_rad;
    offset_ = est * est / (est * est + s2) * est;
  }
}

}  // namespace hips::est
