#include "firmware/estimation/gait_gate.hpp"

#include <algorithm>
#include <cmath>

namespace hips::est {

GaitGate::GaitGate(const GaitGateSettings& s) : s_(s) {
  s_.confirm_steps = std::clamp(s_.confirm_steps, 1, kMaxHeld);
}

double GaitGate::swing(const Candidate& c) { return c.ev.a_max - c.ev.a_min; }

void GaitGate::reset() {
  n_held_ = 0;
  confirmed_ = false;
  have_last_ = false;
  last_interval_s_ = 0.0;
}

void GaitGate::restart(const Candidate& c) {
  held_[0] = c;
  n_held_ = 1;
  confirmed_ = false;
  last_interval_s_ = 0.0;
}

int GaitGate::offer(const Candidate& c, bool upright, std::array<Candidate, kMaxHeld>* out) {
  const double interval =
      have_last_ ? static_cast<double>(c.ev.peak_t_us - last_peak_us_) * 1e-6 : 1e9;
  have_last_ = true;
  last_peak_us_ = c.ev.peak_t_us;
  if (!upright) {  // not walking: the bout ends here, and this candidate starts none
    reset();
    have_last_ = true;
    last_peak_us_ = c.ev.peak_t_us;
    return 0;
  }
  const bool in_cadence = interval >= s_.min_interval_s && interval <= s_.max_interval_s;
  if (confirmed_) {
    if (interval <= s_.max_interval_s) {
      (*out)[0] = c;
      return 1;
    }
    restart(c);
  } else {
    const bool steady = last_interval_s_ <= 0.0 ||
                        (interval <= s_.max_ratio * last_interval_s_ &&
                         interval * s_.max_ratio >= last_interval_s_);
    if (n_held_ > 0 && in_cadence && steady) {
      held_[static_cast<std::size_t>(n_held_++)] = c;
      last_interval_s_ = interval;
    } else {
      restart(c);
    }
  }
  if (n_held_ < s_.confirm_steps) return 0;
  confirmed_ = true;
  // The bout's leading candidates that are much weaker than its steps are the weight shift
  // before the first step (or the last sway before it), not steps.
  double strongest = 0.0;
  for (int i = 0; i < n_held_; ++i) strongest = std::max(strongest, swing(held_[static_cast<std::size_t>(i)]));
  int first = 0;
  while (first < n_held_ - 1 && swing(held_[static_cast<std::size_t>(first)]) < s_.lead_swing_frac * strongest)
    ++first;
  const int n = n_held_ - first;
  std::copy(held_.begin() + first, held_.begin() + n_held_, out->begin());
  n_held_ = 0;
  return n;
}

void GaitGate::Posture::learn(const Vec3& up_b, double dt) {
  const double n = up_b.norm();
  if (!(n > 0.0) || !(dt > 0.0)) return;
  if (!have_) {
    set(up_b);
    return;
  }
  const double a = std::min(1.0, dt / s_.posture_time_constant_s);
  ref_ = (ref_ + a * (up_b / n - ref_)).normalized();
}

bool GaitGate::Posture::close(const Vec3& a, const Vec3& b) const {
  const double n = a.norm() * b.norm();
  return n > 0.0 && a.dot(b) / n >= std::cos(0.5 * s_.max_lean_rad);
}

bool GaitGate::Posture::upright(const Vec3& up_b) const {
  const double n = up_b.norm();
  if (!have_ || !(n > 0.0)) return true;
  return ref_.dot(up_b / n) >= std::cos(s_.max_lean_rad);
}

}  // namespace hips::est
