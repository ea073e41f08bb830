// The walking direction from the gait (MountEstimator) on walks that turn: only straight steps
// are evidence, straight meaning "the heading a stride before", so the pelvis's yaw sway
// (alternating from step to step) does not hide them; the lock counts every step.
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
// pelvis's yaw sway in the steps' headings (+-sway_deg, alternating). Every turn_every-th step
// is a 90 deg left turn: the path's heading turns over that step and the centripetal
// acceleration (4 m/s^2, a brisk walker's) pushes to the left, rising and falling within half
// the step; the body turns with the path, so the walking direction in the body frame stays.
Walked walk(const MountSettings& s, double dir_deg, int steps, int turn_every, double sway_deg) {
  MountEstimator m{s};
  std::mt19937_64 rng(11);
  std::normal_distribution<double> noise(0.0, 0.05);
  const double f = 1.8, dt = 0.01, w = 2.0 * kPi * f, period = 1.0 / f;
  const double dir = dir_deg * kDegToRad;
  const Vec2 e_f(std::cos(dir), std::sin(dir)), e_l(-std::sin(dir), std::cos(dir));
  const double a = 1.0 - std::exp(-2.0 * kPi * 4.0 * dt);  // the step detector's low-pass
  double y1 = 0.0, y2 = 0.0, heading = 0.0;
  int step = 0;
  double step_start = 0.0;
  for (double t = 0.0; step < steps; t += dt) {
    const bool turning = turn_every > 0 && step % turn_every == turn_every - 1;
    const double x = (t - step_start) / period;  // 0..1 through this step
    const double a_c = turning && x < 0.5 ? 4.0 * std::pow(std::sin(2.0 * kPi * x), 2) : 0.0;
    const double a_v = 1.5 * std::cos(w * t) + noise(rng);
    const Vec2 a_h = -0.8 * std::sin(w * t) * e_f + a_c * e_l + Vec2(noise(rng), noise(rng));
    y1 += a * (a_v - y1);
    y2 += a * (y1 - y2);
    m.update(dt, a_h, y2, true);
    if (t - step_start >= period) {
      if (turning) heading += 0.5 * kPi;
      const double sway = (step % 2 ? 1.0 : -1.0) * sway_deg * kDegToRad;
      m.on_step(wrap_pi(heading + sway));
      ++step;
      step_start += period;
    }
  }
  Walked r;
  if (m.locked()) r.est_deg = m.yaw_offset_rad() * kRadToDeg;
  r.straight_steps = m.straight_steps();
  return r;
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

}  // namespace
}  // namespace hips::estimation
