#include "firmware/estimation/gait_gate.hpp"

#include <algorithm>
#include <cmath>

#include "firmware/estimation/avx_clones.hpp"

namespace hips::estimation {
namespace {

/// Two step intervals within `ratio` of each other: a cadence does not jump more from a step to
/// the next.
bool steady(double a_s, double b_s, double ratio) {
  return a_s <= ratio * b_s && b_s <= ratio * a_s;
}

}  // namespace

GaitGate::GaitGate(const GaitGateSettings& s) : s_(s) {
  s_.confirm_steps = std::clamp(s_.confirm_steps, 1, kMaxHeld);
}

double GaitGate::swing(const Candidate& c) { return c.ev.a_max - c.ev.a_min; }

void GaitGate::reset() {
  n_held_ = 0;
  n_short_ = n_long_held_ = 0;
  confirmed_ = false;
  adopted_ = false;
  steps_forward_ = false;
  have_last_ = false;
  rise_m_ = 0.0;
  rise_known_ = true;
  last_interval_s_ = 0.0;
}

int GaitGate::end_bout_at(const Candidate& c) {
  reset();
  have_last_ = true;
  last_peak_us_ = c.ev.peak_t_us;
  return 0;
}

void GaitGate::restart(const Candidate& c) {
  held_[0] = c;
  n_held_ = 1;
  n_short_ = n_long_held_ = 0;
  confirmed_ = false;
  steps_forward_ = false;
  last_interval_s_ = 0.0;
}

bool GaitGate::carried_forward(const Candidate* first, int n) const {
  return n > 0 && first->lead_mag > 0.0 && progress(first, n);
}

bool GaitGate::progress(const Candidate* first, int n) const {
  Vec2 lead = Vec2::Zero();
  double mag = 0.0;
  for (const Candidate* c = first; c != first + n; ++c) {
    lead += c->lead;
    mag += c->lead_mag;
  }
  return !(mag > 0.0) || lead.norm() >= s_.min_forward_coherence * mag;
}

void GaitGate::keep_since(int64_t t_us) {
  int first = 0;
  while (first < n_held_ && held_[static_cast<std::size_t>(first)].ev.peak_t_us < t_us) ++first;
  if (first == 0) return;  // std::copy's target must lie outside its source
  std::copy(held_.begin() + first, held_.begin() + n_held_, held_.begin());
  n_held_ -= first;
}

bool GaitGate::periodic(const Rhythm& rhythm) const {
  auto matches = [&](double period) {
    return last_interval_s_ >= (1.0 - s_.period_tolerance) * period &&
           last_interval_s_ <= (1.0 + s_.period_tolerance) * period;
  };
  const double p = rhythm.step_period_s;
  return p > 0.0 && rhythm.correlation >= s_.min_correlation && (matches(p) || matches(0.5 * p));
}

int GaitGate::go_on(const Candidate& c, std::array<Candidate, kMaxHeld>* out) {
  if (n_short_ == 0 && !c.ev.short_swing) {
    steps_forward_ = carried_forward(&c, 1);
    (*out)[0] = c;
    return 1;
  }
  // After short swings the gait must go on at its own swing: for one candidate when the short
  // swings carried the pelvis forward (a U-turn's steps: counted as soon as the walk goes on),
  // else for two (the waist fidgeting after a stop makes one such swing now and then; a
  // recording without that cue). When the walk's steps carried the pelvis forward, the
  // candidate that releases them does too (the walk goes on: the first step out of a pivot,
  // coherence >= 0.36 on the simulator): a walker who stops and crouches or works a hose makes
  // a swing of the gait's size in place (0.04-0.14): it is held with them, and two are needed
  // (the crouch's next candidate leans). Steps without that cue (a phone in a back pocket, one
  // leg's steps in two) are asked nothing more.
  const bool forward = carried_forward(short_.data(), n_short_);
  const bool goes_on = !steps_forward_ || carried_forward(&c, 1);
  if (!c.ev.short_swing && (n_long_held_ > 0 || (forward && goes_on))) {
    std::copy(short_.begin(), short_.begin() + n_short_, out->begin());
    const int n = n_short_;
    n_short_ = n_long_held_ = 0;
    steps_forward_ = carried_forward(&c, 1);
    (*out)[static_cast<std::size_t>(n)] = c;
    return n + 1;
  }
  if (n_short_ == kMaxShort + 1) {  // the oldest goes
    n_long_held_ -= short_[0].ev.short_swing ? 0 : 1;
    std::copy(short_.begin() + 1, short_.end(), short_.begin());
    --n_short_;
  }
  short_[static_cast<std::size_t>(n_short_++)] = c;
  n_long_held_ += c.ev.short_swing ? 0 : 1;
  return 0;
}

int GaitGate::offer(const Candidate& c, bool upright, const Rhythm& rhythm,
                    std::array<Candidate, kMaxHeld>* out) {
  // The rise since the last candidate offered (a short swing skipped below is part of it).
  rise_m_ += c.ev.rise_m;
  rise_known_ = rise_known_ && c.ev.rise_known;
  // A short swing is short against a gait's: outside a confirmed bout it is no candidate.
  if (c.ev.short_swing && !confirmed_) return 0;
  // The detector's reference swing is new: adopted from short swings in a row (a period since
  // the last step), or a bout of its own after a stop (none). Adopted, the gait must be seen
  // carried forward before it counts, however its candidates are regrouped until then.
  if (c.ev.new_gait) adopted_ = c.ev.period_s > 0.0;
  const double interval =
      have_last_ ? static_cast<double>(c.ev.peak_t_us - last_peak_us_) * 1e-6 : 1e9;
  const bool level = !have_last_ || !rise_known_ || std::abs(rise_m_) <= s_.max_step_rise_m;
  have_last_ = true;
  last_peak_us_ = c.ev.peak_t_us;
  rise_m_ = 0.0;
  rise_known_ = true;
  if (!upright) return end_bout_at(c);  // not walking
  // Before a bout is confirmed, a candidate after which the pelvis rose or fell by more than a
  // stair's rise since the last is the end of crouching, kneeling, sitting down or standing
  // up, not a step, and the held ones before it were none: the walk starts after it. (A
  // confirmed bout has shown its gait; a peak missed in it joins two steps' motion.)
  if (!level && !confirmed_) return end_bout_at(c);
  const bool in_cadence = interval >= s_.min_interval_s && interval <= s_.max_interval_s;
  if (confirmed_) {
    // A confirmed bout lasts while the signal stays periodic at all (GaitPeriod has an
    // opinion): once it loses its period the candidates are held again until it shows one.
    // (The strides need not repeat: slowing to a stop, the last one does not.) Its rhythm
    // bounds the interval as when confirming: slowing to a stop, the last step may come up to
    // max_ratio later than the one before, past the slowest cadence; after it none can.
    // A step sooner than the signal's period (a braking step's peak ended early on its shallow
    // valley) is no quicker cadence: the next is judged against the period.
    // Whatever the slowest cadence, no candidate comes more than max_ratio later than the one
    // before (a brisk walker's cadence does not halve at once): a candidate in the sitting or
    // the crouch begun right after the last step does (1.8 s after 0.85 s steps), and so does
    // the waist fidgeting after a stop (its held short swings must not wait for the next walk),
    // where a pivot's steps follow one another. The first short swing is only held, and judged
    // as the walk's: the step into a pivot may come a step late, its braking peak missed.
    const double before_s = std::max(last_interval_s_, rhythm.step_period_s);
    const bool not_much_slower =
        interval <= s_.max_ratio * before_s || (c.ev.short_swing && n_short_ == 0);
    const bool last_within_cadence = last_interval_s_ <= s_.max_interval_s;
    const bool in_rhythm =
        (interval <= s_.max_interval_s || last_within_cadence) && not_much_slower;
    if (in_rhythm && rhythm.step_period_s > 0.0) {
      last_interval_s_ = interval;
      if (!c.ev.new_gait) return go_on(c, out);
      // A walker slowing for good: this one starts a bout of its own (the held short swings
      // are dropped), confirmed as any other (rhythm, period, strides), and only while it
      // carries the pelvis forward: swaying or bobbing on the spot at a cadence is as steady.
      restart(c);
      last_interval_s_ = interval;
    } else if (c.ev.short_swing) {
      // Out of the bout's rhythm, a short swing is the waist fidgeting or settling, not the
      // first step of a walk (which swings as a step does): it heads no bout.
      return end_bout_at(c);
    } else {
      restart(c);
    }
  } else {
    const bool in_step =
        last_interval_s_ <= 0.0 || steady(interval, last_interval_s_, s_.max_ratio);
    if (n_held_ > 0 && in_cadence && in_step) {
      if (n_held_ == kMaxHeld) {  // still no period in the signal: the oldest goes
        std::copy(held_.begin() + 1, held_.end(), held_.begin());
        --n_held_;
      }
      held_[static_cast<std::size_t>(n_held_++)] = c;
      last_interval_s_ = interval;
    } else {
      restart(c);
    }
  }
  if (!rhythm.strides_repeat) {  // no pelvis's sway yet: only a gait's setting off is kept
    keep_since(c.ev.peak_t_us -
               static_cast<int64_t>(2.0 * s_.initiation_strides * last_interval_s_ * 1e6));
    return 0;
  }
  if (n_held_ < s_.confirm_steps) return 0;
  // The whole signal must repeat at that cadence, not only its peaks (GaitPeriod's
  // autocorrelation): a hand turning or shaking a unit makes peaks, not a period.
  // The interval may also be half the period the signal shows (a swinging arm or a bag can
  // repeat once per stride where the peaks show both steps).
  if (!periodic(rhythm)) return 0;
  if (adopted_ && !progress(held_.data(), n_held_)) return 0;
  confirmed_ = true;
  adopted_ = false;
  // The bout's leading candidates that are much weaker than its steps are the weight shift
  // before the first step (or the last sway before it), not steps.
  double strongest = 0.0;
  for (int i = 0; i < n_held_; ++i)
    strongest = std::max(strongest, swing(held_[static_cast<std::size_t>(i)]));
  int first = 0;
  while (first < n_held_ - 1 &&
         swing(held_[static_cast<std::size_t>(first)]) < s_.lead_swing_frac * strongest)
    ++first;
  const int n = n_held_ - first;
  steps_forward_ = carried_forward(&held_[static_cast<std::size_t>(n_held_ - 1)], 1);
  std::copy(held_.begin() + first, held_.begin() + n_held_, out->begin());
  n_held_ = 0;
  return n;
}

HIPS_AVX_CLONES void GaitGate::Cues::update(double dt, double a_v, const Vec2& a_h,
                                            const Vec3* gyr_w, double cos_h, double sin_h) {
  if (!(dt > 0.0) || !std::isfinite(a_v) || !a_h.allFinite()) return;
  const double a = std::min(1.0, dt / s_.cue_time_constant_s);
  v_ += a * (a_v - v_);
  v2_ += a * (a_v * a_v - v2_);
  h_ += a * (a_h - h_);
  h2_ += a * (a_h.squaredNorm() - h2_);
  swing_v2_ += (a_v - v_) * (a_v - v_) * dt;
  swing_h2_ += (a_h - h_).squaredNorm() * dt;
  const Vec2 lead = have_av_ ? Vec2(a_h * (a_v - prev_av_)) : Vec2::Zero();
  prev_av_ = a_v;
  have_av_ = true;
  lead_ += lead;
  lead_mag_ += lead.norm();
  if (gyr_w && gyr_w->allFinite()) {
    const Vec2 tilt = gyr_w->head<2>();
    if (!have_gyr_) {
      tilt2_ = tilt.squaredNorm();
      tilt_lp_ = tilt;
      pushed_ = 0;
      since_push_s_ = 0.0;
    }
    tilt2_ += a * (tilt.squaredNorm() - tilt2_);
    tilt_lp_ += std::min(1.0, tilt_lp_rate_ * dt) * (tilt - tilt_lp_);
    have_gyr_ = true;
    since_gyr_s_ = 0.0;
    // The ring at a fixed rate (the stride's lag a whole number of its samples), levelled there:
    // the heading turns little within the low-pass's ~50 ms.
    if ((since_push_s_ += dt) >= 1.0 / kRingRateHz) {
      since_push_s_ = std::min(since_push_s_ - 1.0 / kRingRateHz, 1.0 / kRingRateHz);
      ring_[pushed_ & (kRing - 1)] = {
          static_cast<float>(cos_h * tilt_lp_.x() + sin_h * tilt_lp_.y()),
          static_cast<float>(-sin_h * tilt_lp_.x() + cos_h * tilt_lp_.y())};
      ++pushed_;
    }
  } else if ((since_gyr_s_ += dt) > s_.cue_time_constant_s) {
    have_gyr_ = false;  // an accelerometer-only stream: the cue is missing, not failed
  }
}

void GaitGate::Cues::reset() {
  on_candidate();
  have_av_ = false;
  have_gyr_ = false;  // the next gyro sample starts the ring over (as when the gyro reappears)
  since_gyr_s_ = 0.0;
}

double GaitGate::Cues::aperiodic_tilt_rps(double step_interval_s) const {
  if (!have_gyr_ || !(step_interval_s >= s_.min_interval_s && step_interval_s <= s_.max_interval_s))
    return -1.0;
  // A stride is one step of each leg, and their times differ by a few per cent (more with a
  // load or a limp): the stride is the last two steps, not twice the last.
  const double prev = last_interval_s_;
  const bool pair = prev > 0.0 && steady(prev, step_interval_s, s_.max_ratio);
  const double stride_s = pair ? step_interval_s + prev : 2.0 * step_interval_s;
  const auto lag = static_cast<std::size_t>(std::lround(stride_s * kRingRateHz));
  // Not two strides of gyro yet (or a max_interval_s beyond the slowest the ring holds).
  if (pushed_ < 2 * lag || 2 * lag > kRing) return -1.0;
  float sum = 0.0F;
  for (std::size_t i = pushed_ - lag; i < pushed_; ++i) {
    const auto& now = ring_[i & (kRing - 1)];
    const auto& before = ring_[(i - lag) & (kRing - 1)];
    const float dx = now[0] - before[0], dy = now[1] - before[1];
    sum += dx * dx + dy * dy;
  }
  // The difference of two equal-variance signals has twice their variance.
  return std::sqrt(0.5 * static_cast<double>(sum) / static_cast<double>(lag));
}

double GaitGate::Cues::vertical_share() const {
  const double var_v = std::max(0.0, v2_ - v_ * v_);
  const double var_h = std::max(0.0, h2_ - h_.squaredNorm());
  return var_v + var_h > 0.0 ? var_v / (var_v + var_h) : 0.0;
}

bool GaitGate::Cues::swing_bounces() const {
  const double total = swing_v2_ + swing_h2_;
  return !(total > 0.0) || swing_v2_ >= s_.min_swing_vertical_share * total;
}

bool GaitGate::Cues::gait_like() const {
  const double tilt = tilt_rate_rps();
  return vertical_share() >= s_.min_vertical_share && tilt <= s_.max_tilt_rate_rps;
}

HIPS_AVX_CLONES void GaitGate::Posture::learn(const Vec3& up_b, double dt) {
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

}  // namespace hips::estimation
