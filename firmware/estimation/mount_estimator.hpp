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
// time constant memory_s (a few tens of steps). Only straight steps are evidence: in a turn the
// centripetal acceleration is lateral and comes and goes within a step or two, so its step-rate
// content correlates with the bounce's rate with either sign. Each step's evidence is held until
// the step is counted and kept when its heading is within max_stride_turn_rad of the one a
// stride (two steps) before, and so is the next one (a turn that sets in late in a step shows in
// the next step's heading): the pelvis's yaw sway repeats every stride and cancels. A step
// walked before its bout was confirmed (released with it) has no evidence.
// Locked: at least lock_steps steps counted, straight or not (counting only the straight ones
// delayed the lock on turning walks by 10-20 s, while an undeclared mounting's heading went off:
// robustness benchmark), of them at least min_straight_steps straight ones with evidence (two
// strides: one step's evidence is off by the yaw sway, which cancels over a stride; a lock on 1
// was up to 10 deg off, on 3 up to 3.5), and the evidence coherent (|sum| / sum|.| >=
// min_coherence). A walk that turns every third step (or more often) has no straight step, each
// step's stride or the next one's having a turn: it does not lock, and the configured mounting is
// used; the turns' pulses would pull an estimate aside. After a gap in the input (on_gap) the
// strides start over. The configured mounting is the prior: the offset used is shrunk toward it
// within the estimate's own spread (params.hpp).
#pragma once

#include <array>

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
  /// A step was counted, walking in heading_rad (any fixed reference: only its change over a
  /// stride counts; by default straight on). Keeps the evidence since the last step when the
  /// walker went straight, and updates the estimate.
  void on_step(double heading_rad = 0.0);
  /// The input had a gap (the motion in it is unknown, the heading not followed through it): the
  /// strides start over. The evidence held and the step's so far are dropped (whether the walker
  /// went straight round them cannot be known), the next headings are compared only with each
  /// other, the low-pass starts from the next sample. The evidence kept and the estimate stay:
  /// the unit did not move on the belt.
  void on_gap();
  bool locked() const { return locked_; }
  /// The horizontal acceleration low-passed like the step detector's signal (as of the last
  /// update).
  const Vec2& horizontal_filtered() const { return f2_; }
  /// Walking direction minus the body x axis's heading (rad, CCW); 0 until locked.
  double yaw_offset_rad() const { return locked_ ? offset_ : 0.0; }
  /// |mean| / mean magnitude of the evidence, 0..1.
  double coherence() const { return coherence_; }
  long steps() const { return steps_; }
  /// Those whose evidence was kept (straight).
  long straight_steps() const { return straight_steps_; }

 private:
  MountSettings s_;
  PeriodExp lp_exp_, memory_exp_;  ///< the low-pass and memory decay factors per period
  bool primed_ = false;
  Vec2 f1_ = Vec2::Zero(), f2_ = Vec2::Zero();  ///< two one-pole stages, as the step detector's
  double prev_av_ = 0.0;
  /// Kept; of the last step (held until the next shows whether it was straight); since it.
  Vec2 sum_ = Vec2::Zero(), last_sum_ = Vec2::Zero(), step_sum_ = Vec2::Zero();
  double mag_ = 0.0, last_mag_ = 0.0, step_mag_ = 0.0;
  bool last_straight_ = false;            ///< the stride ending at the last step was straight
  std::array<double, 2> step_heading_{};  ///< the last step's heading, the one before
  int headings_ = 0;                      ///< of the last two steps known (0..2)
  long steps_ = 0, straight_steps_ = 0;
  bool locked_ = false;
  double offset_ = 0.0, coherence_ = 0.0;
};

}  // namespace hips::estimation
