// Step detection (RISING design section 3.3) from the local maximum and minimum of vertical
// acceleration over the gait cycle, and the step length by Weinberg: s = K (a_max - a_min)^(1/4)
// (docs/math.md section 3.4).
//
// One step (foot contact) gives one maximum of vertical acceleration (the body is lowest and
// decelerates its fall at double support) and one minimum (mid-stance, highest). The detector
// follows the low-passed signal with hysteresis: a peak is confirmed once the signal has fallen
// back by a fraction of the last peak-to-valley swing; it is a step when that swing is large
// enough and the step is not faster than a human's. Where the valley is due (a step period on),
// a shallow valley passed ends the peak too, as a short swing (the braking step into a pivot
// never falls that far). The filters are one-pole stages whose
// coefficients come from each sample's dt, so the behaviour is the same at any rate.
#pragma once

#include "firmware/estimation/gait_period.hpp"
#include "firmware/estimation/params.hpp"
#include "firmware/estimation/period_exp.hpp"

namespace hips::estimation {

struct StepEvent {
  int64_t t_us = 0;                 ///< when the step was recognised (causal)
  int64_t peak_t_us = 0;            ///< when its acceleration peak happened
  double a_max = 0.0, a_min = 0.0;  ///< extremes of vertical acceleration within the step
  double period_s = 0.0;            ///< time since the previous step, 0 for the first of a bout
  /// A swing well below the walker's recent ones (StepSettings::min_amplitude_frac), or a peak
  /// that ended on a shallow valley (peak_ended): a short step into a U-turn (or the braking
  /// one), or the waist settling or fidgeting after the last step. The gait gate decides.
  bool short_swing = false;
  /// The last of StepSettings::adopt_short_steps short swings in a row (slowing for good), or
  /// the first swing after the step search timed out: the swing judged against is new, the
  /// gait gate confirms the gait anew.
  bool new_gait = false;
  /// The pelvis's rise from the last step's peak to this one's (StepDetector: the detection
  /// signal integrated twice between them, at rest at both; after a pause's first peak, at this
  /// one only), when known (a last step within the time the integration is trusted).
  double rise_m = 0.0;
  bool rise_known = false;
};

class StepDetector {
 public:
  explicit StepDetector(const StepSettings& s) : s_(s) {}
  /// One sample of vertical acceleration (m/s^2, gravity removed). True when a step ends here.
  bool update(int64_t t_us, double dt, double a_v, StepEvent* ev);
  /// Weinberg length for an event with constant K.
  double length(const StepEvent& e, double k) const;
  double filtered() const { return y2_; }
  const GaitPeriod& gait_period() const { return period_; }
  void reset();

 private:
  /// A walker's cadence changes by less from one step to the next (GaitGateSettings::max_ratio).
  static constexpr double kMaxStepRatio = 1.8;
  /// The detection signal's mean over this long is the sensor's vertical bias: the pelvis's
  /// vertical speed stays within ~1 m/s, so its acceleration averages out (s).
  static constexpr double kBiasAverageS = 20.0;
  /// The shortest time since the last step at which a peak is another step (s).
  double min_step_interval(bool weak) const;
  /// Learns a step's swing (`since`: the time since the last step; `shallow`: its peak ended on
  /// a shallow valley, short whatever its swing): writes StepEvent::short_swing and new_gait.
  void learn_swing(double swing, double since, bool shallow, StepEvent* ev);
  // update's steps: the two low-passes; the search's restart after a gait cycle without a step;
  // a peak's end (fall-back or due valley); whether a peak is a step, and taking it; the two
  // searches (true: a step).
  void filter(int64_t t_us, double dt, double a_v);
  void restart_if_stopped(int64_t t_us);
  /// `shallow`: ended only by a shallow valley passed where it was due.
  bool peak_ended(int64_t t_us, double y, double h, double min_swing, bool* shallow) const;
  /// How far the signal rises from its lowest before that is a valley (m/s^2).
  double valley_margin(double min_swing) const;
  bool is_step(double swing, double since, double min_swing) const;
  void take_step(int64_t t_us, double swing, double since, bool shallow, StepEvent* ev);
  bool seek_peak(int64_t t_us, double y, double min_swing, StepEvent* ev);
  void seek_valley(int64_t t_us, double y, double min_swing);
  /// The height and climb rate become relative to those at t_ref (climb, height there).
  void anchor(int64_t t_ref_us, double climb_mps, double height_m);
  void note_extreme(int64_t t_us) {
    ext_t_us_ = t_us;
    ext_climb_mps_ = climb_mps_;
    ext_height_m_ = height_m_;
  }
  StepSettings s_;
  PeriodExp lp_exp_, len_lp_exp_;  ///< the two low-passes' decay factors per period
  GaitPeriod period_;
  bool primed_ = false;
  double y1_ = 0.0, y2_ = 0.0;  ///< detection low-pass
  double l1_ = 0.0, l2_ = 0.0;  ///< step-length low-pass
  bool seek_peak_ = true;
  double ext_ = 0.0;       ///< running extreme of the current search
  double fall_min_ = 0.0;  ///< the lowest since the peak search's extreme (peak_ended)
  int64_t ext_t_us_ = 0;
  double last_valley_ = 0.0;
  bool have_valley_ = false;
  bool have_step_ = false;
  int64_t last_step_peak_us_ = 0;
  double period_ema_s_ = 0.0;              ///< recent step period within the bout (0: none yet)
  double last_swing_ = 0.0;                ///< peak-to-valley of the last step
  double swing_ema_ = 0.0;                 ///< recent peak-to-valley within the bout
  int n_short_ = 0;                        ///< short swings in a row (StepEvent::short_swing)
  double short_ema_ = 0.0;                 ///< their peak-to-valley
  double short_interval_s_ = 0.0;          ///< the last one's time since the step before
  double win_max_ = -1e9, win_min_ = 1e9;  ///< extremes of the length signal since the last step
  /// The detection signal integrated once and twice since anchor_us_ (StepEvent::rise_m).
  double climb_mps_ = 0.0, height_m_ = 0.0;
  double bias_mps2_ = 0.0;  ///< the detection signal's long-run mean: the bias
  int64_t primed_us_ = 0;   ///< since then, until kBiasAverageS, the mean of every sample
  bool bias_started_ = false;
  double ext_climb_mps_ = 0.0, ext_height_m_ = 0.0;  ///< at the running extreme (ext_t_us_)
  int64_t anchor_us_ = 0, last_t_us_ = 0;
  bool anchored_at_step_ = false;    ///< anchor_us_ is the last step's peak
  bool anchor_after_pause_ = false;  ///< ... the first after a pause (no step before it)
};

}  // namespace hips::estimation
