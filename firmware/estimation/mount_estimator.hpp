// The walking direction in the body frame, from the gait itself (issue 12): the unit may be worn
// anywhere round the belt, and the configured mounting is a prior, not a truth.
//
// Physics: the walking pelvis is an inverted pendulum. It slows down while it rises over the
// stance foot and speeds up while it falls, so at the step frequency the forward acceleration
// follows the rate of change of the vertical acceleration (both are negative while the body
// rises to mid-stance, where a_v is lowest: horizontal acceleration leads the vertical bounce
// by a quarter step). The lateral sway runs at half the step frequency and does not correlate
// with it; a heel strike's braking follows a_v itself, not its rate (the mean of a * da/dt is
// zero). So the mean of a_h * (da_v/dt) over the steps points forward, in any mounting.
//
// The horizontal acceleration is taken in the levelled body frame (the body's heading removed),
// low-passed like the step detector's signal so both have the same lag; the mean forgets with
// time constant memory_s (a few tens of steps). Locked: at least lock_steps steps seen and the
// evidence coherent (|sum| / sum|.| >= min_coherence). The configured mounting is the prior: the
// offset used is shrunk toward it within the estimate's own spread (params.hpp).
#pragma once

#include "firmware/estimation/params.hpp"
#include "firmware/estimation/period_exp.hpp"
#include "firmware/estimation/types.hpp"

namespace hips::estimation {

class MountEstimator {
 public:
  explicit MountEstimator(const MountSettings& s) : s_(s) {}
  /// One sample: horizontal acceleration in the levelled body frame (m/s^2), the step
  /// detector's filtered vertical acceleration, and whether the wearer is walking (in a gait).
  void update(double dt, const Vec2& a_h_level, double a_v_filtered, bool walking);
  /// A step was counted (the evidence is measured per step).
  void on_step() { ++steps_; }
  bool locked() const { return locked_; }
  /// The horizontal acceleration low-passed like the step detector's signal (as of the last
  /// update).
  const Vec2& horizontal_filtered() const { return f2_; }
  /// Walking direction minus the body x axis's heading (rad, CCW); 0 until locked.
  double yaw_offset_rad() const { return locked_ ? offset_ : 0.0; }
  /// |mean| / mean magnitude of the evidence, 0..1.
  double coherence() const { return coherence_; }
  long steps() const { return steps_; }

 private:
  MountSettings s_;
  PeriodExp lp_exp_, memory_exp_;  ///< the low-pass and memory decay factors per period
  bool primed_ = false;
  Vec2 f1_ = Vec2::Zero(), f2_ = Vec2::Zero();  ///< two one-pole stages, as the step detector's
  double prev_av_ = 0.0;
  Vec2 sum_ = Vec2::Zero();
  double mag_ = 0.0;
  long steps_ = 0;
  bool locked_ = false;
  double offset_ = 0.0, coherence_ = 0.0;
};

}  // namespace hips::estimation
