// The walking direction from the gait (MountEstimator) on walks that turn: only straight steps
// are evidence, straight meaning "the heading a stride before", so the pelvis's yaw sway
// (alternating from step to step) does not hide them; the lock counts every step and asks for a
// few straight ones.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "firmware/estimation/mount_estimator.hpp"

namespace hips::estimation {
namespace {

struct Walked {
  double est_deg = std::nan("");  ///< the offset found (NaN: not locked)
  long straight_steps = 0;        ///< of those walked, the ones kept as evidence
};

// An inverted-pendulum gait at step frequency f along dir_deg in the levelled body frame
// (vertical a_v = 1.5 cos wt, forward -0.8 sin wt: it decelerates while a_v falls), with the
// pelvis's yaw sway in the steps' headings (+-sway_deg, alternating). A turning step is a 90 deg
// left turn: the path's heading turns over that step and the centripetal acceleration (4 m/s^2,
// a brisk walker's) pushes to the left, rising and falling within the step's first half; the
// body turns with the path, so the walking direction in the body frame stays. A late turn sets
// in in the step's second half: its heading shows it only at the next step (the navigator's
// window heading).
class Walker {
 public:
  Walker(const MountSettings& s, double dir_deg, double sway_deg)
      : m(s), dir_(dir_deg * kDegToRad), sway_(sway_deg * kDegToRad) {}
  void step(bool turning, bool late = false) {
    const Vec2 e_f(std::cos(dir_), std::sin(dir_)), e_l(-std::sin(dir_), std::cos(dir_));
    for (; t_ - step_start_ < period_; t_ += dt_) {
      const double x = (t_ - step_start_) / period_;  // 0..1 through this step
      const bool pulse = turning && (late ? x >= 0.5 : x < 0.5);
      const double a_c = pulse ? 4.0 * std::pow(std::sin(2.0 * kPi * x), 2) : 0.0;
      const double a_v = 1.5 * std::cos(w_ * t_) + noise_(rng_);
      const Vec2 a_h =
          -0.8 * std::sin(w_ * t_) * e_f + a_c * e_l + Vec2(noise_(rng_), noise_(rng_));
      y1_ += a_ * (a_v - y1_);
      y2_ += a_ * (y1_ - y2_);
      m.update(dt_, a_h, y2_, true);
    }
    if (turn_shown_next_) heading_ += 0.5 * kPi;
    turn_shown_next_ = turning && late;
    if (turning && !late) heading_ += 0.5 * kPi;
    const double sway = (steps_ % 2 ? 1.0 : -1.0) * sway_;
    m.on_step(wrap_pi(heading_ + sway));
    ++steps_;
    step_start_ += period_;
  }
  Walked result() const {
    Walked r;
    if (m.locked()) r.est_deg = m.yaw_offset_rad() * kRadToDeg;
    r.straight_steps = m.straight_steps();
    return r;
  }
  MountEstimator m;

 private:
  double dir_, sway_;
  std::mt19937_64 rng_{11};
  std::normal_distribution<double> noise_{0.0, 0.05};
  static constexpr double kF = 1.8;
  double dt_ = 0.01, w_ = 2.0 * kPi * kF, period_ = 1.0 / kF;
  double a_ = 1.0 - std::exp(-2.0 * kPi * 4.0 * 0.01);  // the step detector's low-pass
  double y1_ = 0.0, y2_ = 0.0, heading_ = 0.0, t_ = 0.0, step_start_ = 0.0;
  bool turn_shown_next_ = false;
  long steps_ = 0;
};

// Every turn_every-th step turns (0: none).
Walked walk(const MountSettings& s, double dir_deg, int steps, int turn_every, double sway_deg,
            bool late = false) {
  Walker w(s, dir_deg, sway_deg);
  for (int i = 0; i < steps; ++i) w.step(turn_every > 0 && i % turn_every == turn_every - 1, late);
  return w.result();
}

double error_deg(const Walked& r, double dir_deg) {
  return wrap_pi((r.est_deg - dir_deg) * kDegToRad) * kRadToDeg;
}

TEST(MountEstimator, TurningStepsAreNoEvidence) {
  // Round a room: a 90 deg turn every 6th step, 120 steps.
  const MountSettings s;
  const Walked r = walk(s, 30.0, 120, 6, 4.0);
  ASSERT_TRUE(std::isfinite(r.est_deg));
  EXPECT_NEAR(error_deg(r, 30.0), 0.0, 1.0);
  // The turns' centripetal pulses taken as evidence: the same walk's estimate is pulled aside.
  MountSettings open = s;
  open.max_stride_turn_rad = kPi;
  const Walked biased = walk(open, 30.0, 120, 6, 4.0);
  ASSERT_TRUE(std::isfinite(biased.est_deg));
  EXPECT_GT(std::abs(error_deg(biased, 30.0)), 3.0);
}

TEST(MountEstimator, ThePelvisSwayIsNoTurn) {
  // +-8 deg of yaw sway alternates by 16 deg from step to step, the same every stride: a
  // straight walk locks within its 25 steps.
  const Walked r = walk(MountSettings{}, -70.0, 25, 0, 8.0);
  ASSERT_TRUE(std::isfinite(r.est_deg));
  EXPECT_NEAR(error_deg(r, -70.0), 0.0, 3.0);
  EXPECT_GE(r.straight_steps, 20);
}

TEST(MountEstimator, LocksWithinTwentyStepsOfAWalkThatKeepsTurning) {
  // A turn every 4th step leaves one step in four straight (its stride and the next one's). The
  // lock counts every step (the heading of an undeclared mounting goes off until it is found),
  // the evidence only the straight ones: 25 steps, a handful of them straight, give the
  // direction.
  const Walked r = walk(MountSettings{}, 45.0, 25, 4, 4.0);
  EXPECT_GT(r.straight_steps, 0);
  EXPECT_LT(r.straight_steps, 20);
  ASSERT_TRUE(std::isfinite(r.est_deg));
  EXPECT_NEAR(error_deg(r, 45.0), 0.0, 2.0);
}

TEST(MountEstimator, AFewStraightStepsAreNoLock) {
  // 30 steps turning every 3rd, but for a run of 4 straight ones: two of them are evidence
  // (their strides and the next ones straight), 20 steps are counted. One step's evidence is off by
  // the pelvis's sway; two cannot outweigh the configured mounting.
  Walker w(MountSettings{}, 45.0, 8.0);
  for (int i = 0; i < 30; ++i) w.step(i < 9 ? i % 3 == 2 : i >= 13 && (i - 13) % 3 == 0);
  const Walked r = w.result();
  EXPECT_EQ(r.straight_steps, 2);
  EXPECT_FALSE(std::isfinite(r.est_deg));
  EXPECT_EQ(w.m.yaw_offset_rad(), 0.0);  // the configured mounting
  // Two strides straight more make four: locked, on the direction walked.
  for (int i = 0; i < 4; ++i) w.step(false);
  ASSERT_TRUE(std::isfinite(w.result().est_deg));
  EXPECT_NEAR(error_deg(w.result(), 45.0), 0.0, 3.0);
}

TEST(MountEstimator, AWalkTurningEveryThirdStepKeepsTheConfiguredMounting) {
  // Every step's stride or the next one's takes a turn: no step is evidence, so no lock however
  // long the walk (the turns' pulses would pull the estimate aside: TurningStepsAreNoEvidence),
  // and the offset used is the configured mounting's. Walking on straight, it locks.
  Walker w(MountSettings{}, 45.0, 4.0);
  for (int i = 0; i < 120; ++i) w.step(i % 3 == 2);
  EXPECT_EQ(w.result().straight_steps, 0);
  EXPECT_FALSE(w.m.locked());
  EXPECT_EQ(w.m.yaw_offset_rad(), 0.0);
  for (int i = 0; i < 8; ++i) w.step(false);
  ASSERT_TRUE(std::isfinite(w.result().est_deg));
  EXPECT_NEAR(error_deg(w.result(), 45.0), 0.0, 3.0);
}

TEST(MountEstimator, ATurnSettingInLateShowsInTheNextStepsHeading) {
  // A turn every 5th step, each setting in in its step's second half: that step's heading (and
  // its stride) are still straight, its evidence has the turn's centripetal pulse. Only the next
  // step's heading shows the turn: the next stride must be straight too.
  const MountSettings s;
  const Walked r = walk(s, -20.0, 120, 5, 4.0, true);
  ASSERT_TRUE(std::isfinite(r.est_deg));
  EXPECT_NEAR(error_deg(r, -20.0), 0.0, 1.0);
}

TEST(MountEstimator, StepsWalkedBeforeTheGaitShowedAreNoEvidence) {
  // A bout's held steps count together at its confirmation, with no walking sample between
  // them: none of them is a straight step's evidence.
  MountEstimator m{MountSettings{}};
  for (int i = 0; i < 10; ++i) m.on_step(0.0);
  EXPECT_EQ(m.straight_steps(), 0);
}

TEST(MountEstimator, AGapStartsTheStridesOverAndKeepsTheEstimate) {
  Walker w(MountSettings{}, 60.0, 4.0);
  for (int i = 0; i < 30; ++i) w.step(false);
  ASSERT_TRUE(w.m.locked());
  const double before = w.m.yaw_offset_rad();
  const long kept = w.m.straight_steps();
  // The input stops for a while; the heading was not followed through the gap. The first steps
  // after it have no stride to compare with: the third is the first whose stride is known (its
  // heading two steps after the gap's first), and its evidence is kept at the fourth.
  w.m.on_gap();
  EXPECT_TRUE(w.m.locked());
  EXPECT_EQ(w.m.yaw_offset_rad(), before);
  for (int i = 0; i < 3; ++i) w.step(false);
  EXPECT_EQ(w.m.straight_steps(), kept);
  w.step(false);
  EXPECT_EQ(w.m.straight_steps(), kept + 1);
  EXPECT_NEAR(w.m.yaw_offset_rad() * kRadToDeg, 60.0, 1.0);
}

}  // namespace
}  // namespace hips::estimation
