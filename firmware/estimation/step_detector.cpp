#include "firmware/estimation/step_detector.hpp"

#include <algorithm>
#include <cmath>

#include "firmware/estimation/avx_clones.hpp"

namespace hips::estimation {

void StepDetector::reset() {
  primed_ = false;
  seek_peak_ = true;
  have_valley_ = false;
  have_step_ = false;
  n_short_ = 0;
  period_ema_s_ = 0.0;
  win_max_ = -1e9;
  win_min_ = 1e9;
  anchored_at_step_ = false;
  period_.reset();
}

double StepDetector::length(const StepEvent& e, double k) const {
  const double swing = std::max(0.0, e.a_max - e.a_min);
  return std::clamp(k * std::pow(swing, 0.25), s_.min_length_m, s_.max_length_m);
}

double StepDetector::min_step_interval(bool weak) const {
  const double p_gait = period_.step_period_s();
  if (p_gait > 0.0)
    return std::max(s_.min_period_s,
                    (weak ? s_.period_guard_frac : s_.period_guard_strong_frac) * p_gait);
  return period_ema_s_ > 0.0 && weak ? std::max(s_.min_period_s, s_.min_period_frac * period_ema_s_)
                                     : s_.min_period_s;
}

void StepDetector::learn_swing(double swing, double since, bool shallow, StepEvent* ev) {
  const bool is_short = have_step_ && (shallow || swing < s_.min_amplitude_frac * swing_ema_);
  // A short swing is judged against the gait's own, never folded into it: otherwise the waist's
  // fidgeting after a stop shrinks the reference until it is no longer short. More short swings
  // in a row than a U-turn takes (2-4), each interval within a gait's step-to-step variation
  // (a few %) of the one before, are the walker's new gait (slowing for good): their swing
  // becomes the reference, and the gait gate confirms them anew. Fidgeting is not that steady.
  const bool steady = n_short_ > 0 && std::abs(since - short_interval_s_) <=
                                          s_.adopt_interval_tolerance * short_interval_s_;
  short_ema_ = is_short && steady ? 0.7 * short_ema_ + 0.3 * swing : swing;
  n_short_ = !is_short ? 0 : steady ? n_short_ + 1 : 1;
  short_interval_s_ = since;
  const bool adopt = n_short_ >= s_.adopt_short_steps;
  if (!is_short || adopt) {
    swing_ema_ = !have_step_ ? swing : adopt ? short_ema_ : 0.7 * swing_ema_ + 0.3 * swing;
    last_swing_ = swing;
    n_short_ = 0;
  }
  if (ev) {
    ev->short_swing = is_short && !adopt;
    ev->new_gait = adopt || !have_step_;  // or the first after a search timed out
  }
}

// The helpers below are update's steps, inlined: per sample, a call costs more than their work.
[[gnu::always_inline]] inline void StepDetector::filter(int64_t t_us, double dt, double a_v) {
  const double a = 1.0 - lp_exp_(dt, -2.0 * kPi * s_.lp_cutoff_hz * dt);
  y1_ += a * (a_v - y1_);
  y2_ += a * (y1_ - y2_);
  period_.update(t_us, y2_);
  const double b = 1.0 - len_lp_exp_(dt, -2.0 * kPi * s_.len_lp_cutoff_hz * dt);
  l1_ += b * (a_v - l1_);
  l2_ += b * (l1_ - l2_);
  win_max_ = std::max(win_max_, l2_);
  win_min_ = std::min(win_min_, l2_);
  // The signal's long-run mean (the sensor's bias), for the rise after a pause.
  const double averaged_s =
      std::max(dt, std::min(kBiasAverageS, static_cast<double>(t_us - primed_us_) * 1e-6));
  bias_mps2_ += dt / averaged_s * (y2_ - bias_mps2_);
  climb_mps_ += y2_ * dt;
  height_m_ += climb_mps_ * dt;
  // Beyond the longest a step can take, the integrals start over (the sensor's bias grows them
  // without bound): the next step's rise is not known.
  if (static_cast<double>(t_us - anchor_us_) * 1e-6 > kMaxStepRatio * s_.max_period_s) {
    anchor(t_us, climb_mps_, height_m_);
    anchored_at_step_ = false;
  }
}

void StepDetector::anchor(int64_t t_ref_us, double climb_mps, double height_m) {
  // Subtracting a line from the height and its slope from the climb keeps them integrals.
  auto shift = [&](int64_t t_us, double* climb, double* height) {
    *height -= height_m + climb_mps * static_cast<double>(t_us - t_ref_us) * 1e-6;
    *climb -= climb_mps;
  };
  shift(last_t_us_, &climb_mps_, &height_m_);
  shift(ext_t_us_, &ext_climb_mps_, &ext_height_m_);
  anchor_us_ = t_ref_us;
}

[[gnu::always_inline]] inline void StepDetector::restart_if_stopped(int64_t t_us) {
  // A step search that ran longer than a gait cycle restarts: the walker has stopped. A peak
  // within a gait cycle of the last step, and in its rhythm (the interval within kMaxStepRatio
  // of the recent period), is a step's until its fall confirms it (at most a step after it,
  // peak_ended): a creeping walker's (1.5-1.6 s a step) falls slowly, and its confirmation came
  // after the cycle had timed out: every other step of a slow turn was lost.
  if (!have_step_ || static_cast<double>(t_us - last_step_peak_us_) * 1e-6 <= s_.max_period_s)
    return;
  const double peak_since_step_s = static_cast<double>(ext_t_us_ - last_step_peak_us_) * 1e-6;
  const double step_s = period_ema_s_ > 0.0 ? period_ema_s_ : peak_since_step_s;
  const bool peak_pending = seek_peak_ && have_valley_ && peak_since_step_s <= s_.max_period_s &&
                            peak_since_step_s <= kMaxStepRatio * step_s &&
                            static_cast<double>(t_us - ext_t_us_) * 1e-6 <= step_s;
  if (peak_pending) return;
  // A new bout starts from scratch: an old valley must not make its first swing a step.
  have_step_ = false;
  n_short_ = 0;
  have_valley_ = false;
  seek_peak_ = false;
  period_ema_s_ = 0.0;
  ext_ = y2_;
  note_extreme(t_us);
  win_max_ = l2_;
  win_min_ = l2_;
}

[[gnu::always_inline]] inline double StepDetector::valley_margin(double min_swing) const {
  return std::max(0.5 * s_.min_amplitude_mps2, 0.5 * min_swing * s_.hysteresis_frac);
}

[[gnu::always_inline]] inline bool StepDetector::peak_ended(int64_t t_us, double y, double h,
                                                            double min_swing, bool* shallow) const {
  // A peak is confirmed when the signal falls back a fraction of the rise to it, or when its
  // valley has begun where it is due, half a step to a step later: the body vaulting over the
  // stance leg accelerates downwards (below the signal's zero, by a fraction of the peak's
  // height). A walker slowing into a turn shortens its step within one, so the fall after a
  // peak can be far smaller than the rise from the last long step's valley: waiting for it
  // missed every later, smaller peak until the search timed out. A waist coming to rest after
  // the last step settles at zero instead: no valley.
  const double since_peak_s = static_cast<double>(t_us - ext_t_us_) * 1e-6;
  const bool valley_due =
      period_ema_s_ > 0.0 && since_peak_s >= 0.5 * period_ema_s_ && since_peak_s <= period_ema_s_;
  const bool valley_begun =
      valley_due && y < -std::max(s_.min_amplitude_mps2, s_.hysteresis_frac * ext_);
  // The step into a pivot brakes the walker: its peak stands above the pivot's bounce, a few
  // hundredths of a m/s^2, which never falls that far. Where the valley is due, a fall of a
  // step's smallest swing that rises again (by the valley search's own margin) is the valley
  // passed, however shallow: waiting for more held the search on that peak until it timed out,
  // and the pivot's steps were lost. The waist settling after the last step makes such a peak
  // too: a shallow one is short (the gait gate counts it only when the walk goes on).
  const bool fell = y < ext_ - h || valley_begun;
  *shallow = !fell && valley_due && ext_ - fall_min_ >= min_swing &&
             y > fall_min_ + valley_margin(min_swing);
  return fell || *shallow;
}

[[gnu::always_inline]] inline bool StepDetector::is_step(double swing, double since,
                                                         double min_swing) const {
  // A walker's cadence does not halve from one step to the next: a peak much sooner than
  // the recent step period is a second peak of the same step (heel strike and push-off,
  // or a phone bouncing in a pocket), not a step.
  // A swing as strong as the last step's is a step whatever its timing (the cadence did
  // change), so the rule cannot lock onto strides.
  const bool weak = swing < 0.7 * last_swing_;
  // When the signal's autocorrelation shows its period (GaitPeriod), that bounds every
  // peak: a peak well before the step period belongs to the same step. A peak as strong as
  // the last step's gets a little more room (an asymmetric gait puts one leg's peak early
  // in its step).
  // The detector's own recent period is only the fallback: it is learnt from the peaks it
  // accepted, so one wrong peak (or one missed) can teach it the wrong cadence.
  // (Asked only for a swing that can be a step: the period costs an autocorrelation.)
  return have_valley_ && swing >= min_swing && since >= min_step_interval(weak);
}

[[gnu::always_inline]] inline void StepDetector::take_step(int64_t t_us, double swing, double since,
                                                           bool shallow, StepEvent* ev) {
  if (ev) {
    ev->t_us = t_us;
    ev->peak_t_us = ext_t_us_;
    ev->a_max = win_max_;
    ev->a_min = win_min_;
    ev->period_s = (have_step_ && since <= s_.max_period_s) ? since : 0.0;
    // At a step's peak the pelvis is at rest vertically (the bounce's lowest point; or where
    // crouching, sitting down or standing up ends): the climb the integral shows there (it
    // started from rest at the last step's) is its error, a bias's growing evenly (the
    // trapezoid: the sensor's bias and the attitude's error cancel). The first peak after a
    // pause has no step before it to keep its phase: it may come as a motion from rest is under
    // way (standing up begins with its largest upward acceleration), so after it the pelvis is
    // taken at rest only at the later peak: the error a constant speed's since the first, and
    // the bias's, which no longer cancels, taken as the signal's long-run mean.
    ev->rise_known = anchored_at_step_ && have_step_;
    const double since_anchor_s = static_cast<double>(ext_t_us_ - anchor_us_) * 1e-6;
    // (An uncalibrated unit's 0.2 m/s^2 over a creeper's 1.6 s step is 0.26 m.)
    const double error_m =
        anchor_after_pause_
            ? ext_climb_mps_ * since_anchor_s - 0.5 * bias_mps2_ * since_anchor_s * since_anchor_s
            : 0.5 * ext_climb_mps_ * since_anchor_s;
    ev->rise_m = ev->rise_known ? ext_height_m_ - error_m : 0.0;
  }
  anchor_after_pause_ = !(anchored_at_step_ && have_step_);
  anchor(ext_t_us_, ext_climb_mps_, ext_height_m_);
  anchored_at_step_ = true;
  if (have_step_ && since <= s_.max_period_s)
    period_ema_s_ = period_ema_s_ > 0.0 ? 0.7 * period_ema_s_ + 0.3 * since : since;
  learn_swing(swing, since, shallow, ev);
  have_step_ = true;
  last_step_peak_us_ = ext_t_us_;
  win_max_ = l2_;
  win_min_ = l2_;
}

[[gnu::always_inline]] inline bool StepDetector::seek_peak(int64_t t_us, double y, double min_swing,
                                                           StepEvent* ev) {
  if (y > ext_) {
    ext_ = fall_min_ = y;
    note_extreme(t_us);
  }
  fall_min_ = std::min(y, fall_min_);
  const double swing = have_valley_ ? ext_ - last_valley_ : 0.0;
  const double h = std::max(0.5 * s_.min_amplitude_mps2, s_.hysteresis_frac * swing);
  bool shallow = false;
  if (!peak_ended(t_us, y, h, min_swing, &shallow)) return false;
  const double since =
      have_step_ ? static_cast<double>(ext_t_us_ - last_step_peak_us_) * 1e-6 : 1e9;
  const bool stepped = is_step(swing, since, min_swing);
  if (stepped) take_step(t_us, swing, since, shallow, ev);
  // A shallow ending has passed its valley (the signal rose from it by the valley search's own
  // margin): that valley is the next swing's, not the current sample (already the margin above).
  if (shallow) {
    last_valley_ = fall_min_;
    have_valley_ = true;
  }
  seek_peak_ = shallow;
  ext_ = fall_min_ = y;
  note_extreme(t_us);
  return stepped;
}

[[gnu::always_inline]] inline void StepDetector::seek_valley(int64_t t_us, double y,
                                                             double min_swing) {
  if (y < ext_) {
    ext_ = y;
    note_extreme(t_us);
  }
  if (y > ext_ + valley_margin(min_swing)) {
    last_valley_ = ext_;
    have_valley_ = true;
    seek_peak_ = true;
    ext_ = fall_min_ = y;
    note_extreme(t_us);
  }
}

HIPS_AVX_CLONES bool StepDetector::update(int64_t t_us, double dt, double a_v, StepEvent* ev) {
  if (!std::isfinite(a_v)) return false;
  if (!primed_) {
    y1_ = y2_ = l1_ = l2_ = a_v;
    ext_ = fall_min_ = a_v;
    climb_mps_ = height_m_ = 0.0;
    last_t_us_ = anchor_us_ = t_us;
    if (!bias_started_) {  // the sensor's bias outlasts a gap (reset)
      bias_mps2_ = a_v;
      primed_us_ = t_us;
      bias_started_ = true;
    }
    note_extreme(t_us);
    primed_ = true;
    return false;
  }
  if (!(dt > 0.0)) return false;
  last_t_us_ = t_us;
  filter(t_us, dt, a_v);
  restart_if_stopped(t_us);
  // The smallest swing that is a step: the sensor's floor at the start of a bout, then a
  // fraction of this walker's own recent swing (Weinberg: a step frac^(1/4) as long as the
  // recent ones). A swing threshold fixed in m/s^2 would miss every step shorter than
  // K threshold^(1/4): the smooth, short steps of a slow walker.
  const double min_swing =
      have_step_ ? std::max(s_.min_amplitude_mps2, s_.min_short_amplitude_frac * swing_ema_)
                 : s_.min_amplitude_mps2;
  if (seek_peak_) return seek_peak(t_us, y2_, min_swing, ev);
  seek_valley(t_us, y2_, min_swing);
  return false;
}

}  // namespace hips::estimation
