// Steps only inside a gait (issue 12). The step detector proposes candidates (one swing of the
// vertical acceleration each); the gate counts them only when they form a gait:
//
//  - Rhythm. Walking is periodic: each step follows the last at a walking cadence, and the
//    cadence changes little from one step to the next. A bout starts with a candidate that
//    comes more than max_interval after the previous one; its candidates are held until
//    confirm_steps of them follow one another within [min_interval, max_interval], each
//    interval within a factor max_ratio of the previous one. Then they all count (each with the
//    length and heading it had when it happened), and later candidates count as they come, as
//    long as the bout lasts. One event or two is not a rhythm: bending, sitting down, a knock,
//    the shuffle of a pivot.
//    Of the held candidates, leading ones much weaker than the bout's strongest (below
//    lead_swing_frac of its swing) are dropped: the weight shift before a first step.
//  - Posture. The trunk is upright while walking. A candidate while the trunk leans more than
//    max_lean from its walking posture (GaitGate::Posture) ends the bout: bending, crouching,
//    sitting down and standing up move the hips up and down but are not steps.
//
// Fixed memory (confirm_steps candidates at most are held), nothing on the heap.
#pragma once

#include <array>

#include "firmware/estimation/params.hpp"
#include "firmware/estimation/step_detector.hpp"

namespace hips::est {

class GaitGate {
 public:
  static constexpr int kMaxHeld = 8;
  struct Candidate {
    StepEvent ev;
    double length_m = 0.0;
    double heading_rad = 0.0;
  };

  explicit GaitGate(const GaitGateSettings& s);
  /// A candidate step. Writes the steps that count now (in order) to out[0..n) and returns n:
  /// 0 while a bout is not confirmed, all held candidates when it becomes so.
  int offer(const Candidate& c, bool upright, std::array<Candidate, kMaxHeld>* out);
  /// True once the current bout has shown its rhythm.
  bool confirmed() const { return confirmed_; }
  void reset();

  /// The walking posture: the direction of "up" in the body frame while walking (a low-pass
  /// over the confirmed bouts; at first the direction at the initial standstill). upright()
  /// compares the current one with it.
  class Posture {
   public:
    explicit Posture(const GaitGateSettings& s) : s_(s) {}
    void set(const Vec3& up_b) { ref_ = up_b.normalized(); have_ = true; }
    /// One sample while walking: the posture follows slowly (a walker's lean changes over
    /// tens of seconds, a bend within one).
    void learn(const Vec3& up_b, double dt);
    bool upright(const Vec3& up_b) const;
    /// Two directions of up within half the allowed lean of each other.
    bool close(const Vec3& a, const Vec3& b) const;
    bool known() const { return have_; }
    const Vec3& reference() const { return ref_; }

   private:
    GaitGateSettings s_;
    Vec3 ref_ = Vec3::UnitZ();
    bool have_ = false;
  };

 private:
  void restart(const Candidate& c);
  static double swing(const Candidate& c);
  GaitGateSettings s_;
  std::array<Candidate, kMaxHeld> held_{};
  int n_held_ = 0;
  bool confirmed_ = false;
  bool have_last_ = false;
  int64_t last_peak_us_ = 0;
  double last_interval_s_ = 0.0;
};

}  // namespace hips::est
