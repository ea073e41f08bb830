// Properties any correct step detector, gait-period estimator and activity classifier has, on
// clean synthetic signals (docs/math.md §4): one step per cycle of a clean gait at any sample
// rate, nothing from a constant signal, the period of a sinusoid, still when nothing moves.
// They hold whatever the detector's internals; milliseconds each.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <vector>

#include "firmware/estimation/activity.hpp"
#include "firmware/estimation/step_detector.hpp"

namespace hips::estimation {
namespace {

using Signal = std::function<double(double)>;  // vertical acceleration (m/s^2) at t (s)

// A clean walk: one cosine cycle of vertical acceleration per step (the inverted pendulum's
// bounce), starting at mid-swing so the first cycle is complete.
Signal clean_gait(double f_hz, double amp) {
  return [=](double t) { return amp * std::sin(2.0 * kPi * f_hz * t); };
}

// Steps counted (as a double, to compare with expectations in cycles).
double count_steps(const Signal& a_v, double rate_hz, double seconds) {
  StepDetector d{StepSettings{}};
  const double dt = 1.0 / rate_hz;
  long steps = 0;
  const long n = static_cast<long>(seconds * rate_hz + 0.5);
  for (long i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) * dt;
    StepEvent ev;
    if (d.update(static_cast<int64_t>(std::llround(t * 1e6)), dt, a_v(t), &ev)) ++steps;
  }
  return static_cast<double>(steps);
}

class CleanGait : public ::testing::TestWithParam<double> {};

TEST_P(CleanGait, CountsOneStepPerCycle) {
  const double f = 1.8, seconds = 30.0;
  const double expected = f * seconds;
  for (const double amp : {1.0, 2.5}) {
    EXPECT_NEAR(count_steps(clean_gait(f, amp), GetParam(), seconds), expected, 1)
        << amp << " m/s^2 at " << GetParam() << " Hz";
  }
}

TEST_P(CleanGait, ConstantSignalCountsNoStep) {
  for (const double level : {0.0, 2.0, -1.5})
    EXPECT_EQ(count_steps([=](double) { return level; }, GetParam(), 20.0), 0.0) << level;
}

INSTANTIATE_TEST_SUITE_P(SampleRates, CleanGait, ::testing::Values(50.0, 100.0, 400.0));

TEST(CleanGaitSteps, StepCountFollowsTheCadence) {
  // Twice the cadence over the same time: twice the steps (within one each).
  const double slow = count_steps(clean_gait(1.2, 2.0), 100.0, 30.0);
  const double fast = count_steps(clean_gait(2.4, 2.0), 100.0, 30.0);
  EXPECT_NEAR(slow, 36, 1);
  EXPECT_NEAR(fast, 72, 1);
}

TEST(CleanGaitSteps, StepsStopWhenTheSignalStops) {
  // 10 s of gait, then 10 s of a constant: the count is that of the walking part.
  const Signal walk_then_stand = [](double t) {
    return t < 10.0 ? 2.0 * std::sin(2.0 * kPi * 1.8 * t) : 0.0;
  };
  EXPECT_NEAR(count_steps(walk_then_stand, 100.0, 20.0), 18, 1);
}

TEST(CleanGaitSteps, ShortStepsOfATurnCountAfterLongOnes) {
  // Slowing into a U-turn the walker shortens its steps from ~0.9 m to ~0.3 m within one: the
  // bounce's swing falls from 10 to 0.8 m/s^2 (by Weinberg, (1/3)^4 of it is a third of the
  // step), stays there for the turn's few steps and rises again after it (a simulated pivot
  // turn: valley -3.2, peak +1.0, then +-0.4; amplitudes per half cycle, changing where the
  // signal crosses zero). Each cycle is a candidate step: neither the fall after the first
  // short peak (smaller than the rise to it from the last long step's valley) nor the long
  // steps' amplitude may hide the short ones (the gait gate decides on them).
  const double f = 1.5;
  const Signal into_a_turn = [=](double t) {
    const long half = static_cast<long>(std::floor(2.0 * f * t));  // even: a peak's half cycle
    const double amps[] = {5.0, 3.2, 1.0, 0.4, 0.4, 0.4, 0.4, 0.4, 0.4, 0.4, 1.0, 3.2, 5.0};
    const long first = 29;  // the valley half cycle of the last long step (t ~ 9.7 s)
    const long k = std::clamp(half - first + 1, 0L, 12L);
    return amps[k] * std::sin(2.0 * kPi * f * t);
  };
  EXPECT_NEAR(count_steps(into_a_turn, 100.0, 20.0), f * 20.0, 1);
}

TEST(CleanGaitSteps, TheWaistSettlingAfterTheLastStepIsNoStep) {
  // A walk that stops part-way through a step: after the last step's valley the signal rises a
  // little and settles at zero (standing) instead of going on into the next valley. No valley:
  // no step, however long the detector waits (StepsStopWhenTheSignalStops stops at a zero).
  const double f = 1.5;
  const Signal walk_then_settle = [=](double t) {
    const double t_stop = 10.0 + 0.75 / f;  // the last valley of a sine starting at zero
    if (t < t_stop) return 1.25 * std::sin(2.0 * kPi * f * t);
    const double u = t - t_stop;  // from -1.25 up to a bump of ~0.2, then down to rest
    return -1.25 * std::exp(-u / 0.12) + 0.5 * (1.0 - std::exp(-u / 0.12)) * std::exp(-u / 0.35);
  };
  EXPECT_NEAR(count_steps(walk_then_settle, 100.0, 20.0), 15.0, 0.5);
}

double gait_period_of(const Signal& y, double rate_hz, double seconds) {
  GaitPeriod p;
  const double dt = 1.0 / rate_hz;
  const long n = static_cast<long>(seconds * rate_hz + 0.5);
  for (long i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) * dt;
    p.update(static_cast<int64_t>(std::llround(t * 1e6)), y(t));
  }
  return p.step_period_s();
}

TEST(GaitPeriodUnits, ASinusoidsPeriodIsItsStepPeriod) {
  // A symmetric gait (every step alike) repeats once per step: the step period is 1/f.
  for (const double f : {1.5, 1.8, 2.2}) {
    for (const double rate : {50.0, 200.0}) {
      const double p = gait_period_of(clean_gait(f, 1.5), rate, 10.0);
      EXPECT_NEAR(p, 1.0 / f, 0.02 / f) << f << " Hz at " << rate << " Hz";
    }
  }
}

TEST(GaitPeriodUnits, ConstantSignalHasNoPeriod) {
  EXPECT_EQ(gait_period_of([](double) { return 0.7; }, 100.0, 10.0), 0.0);
}

// Runs the classifier on a(t) with the step detector's steps; returns the activity at each
// whole second.
std::vector<Activity> classify(const Signal& a_v, double rate_hz, double seconds) {
  ActivityClassifier c{ActivitySettings{}};
  StepDetector d{StepSettings{}};
  std::vector<Activity> per_second;
  const double dt = 1.0 / rate_hz;
  const long n = static_cast<long>(seconds * rate_hz + 0.5);
  const long per_s = static_cast<long>(rate_hz + 0.5);
  for (long i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) * dt;
    const auto t_us = static_cast<int64_t>(std::llround(t * 1e6));
    StepEvent ev;
    const bool step = d.update(t_us, dt, a_v(t), &ev);
    const Activity act = c.update(t_us, a_v(t), step, step ? ev.period_s : 0.0);
    if ((i + 1) % per_s == 0) per_second.push_back(act);
  }
  return per_second;
}

TEST(ActivityUnits, ConstantSignalIsStillAndQuiet) {
  ActivityClassifier c{ActivitySettings{}};
  for (int i = 0; i < 300; ++i) c.update(i * 10000, 0.3, false, 0.0);
  EXPECT_EQ(c.activity(), Activity::kStill);
  EXPECT_TRUE(c.quiet());
  EXPECT_NEAR(c.variance(), 0.0, 1e-12);
}

TEST(ActivityUnits, VarianceIsThatOfTheWindow) {
  // A sinusoid of amplitude A has variance A^2 / 2 over whole periods: above alpha for a walk.
  ActivityClassifier c{ActivitySettings{}};
  const double A = 1.0;
  for (int i = 0; i < 500; ++i)
    c.update(i * 10000, A * std::sin(2.0 * kPi * 2.0 * i * 0.01), false, 0.0);
  EXPECT_NEAR(c.variance(), A * A / 2.0, 0.05 * A * A);
  EXPECT_FALSE(c.quiet());
}

TEST(ActivityUnits, WalkWhileStepsComeStillSoonAfterTheyStop) {
  const ActivitySettings s;
  const Signal walk_then_stand = [](double t) {
    return t < 10.0 ? 2.0 * std::sin(2.0 * kPi * 1.8 * t) : 0.0;
  };
  const std::vector<Activity> a = classify(walk_then_stand, 100.0, 20.0);
  ASSERT_EQ(a.size(), 20u);
  for (std::size_t i = 3; i < 10; ++i) EXPECT_EQ(a[i], Activity::kWalk) << "second " << i + 1;
  // Still once the window no longer holds motion and no step is recent (the two together,
  // plus a second of margin).
  const auto settle = static_cast<std::size_t>(std::ceil(s.window_max_s + s.walk_hold_s)) + 1;
  for (std::size_t i = 10 + settle; i < 20; ++i)
    EXPECT_EQ(a[i], Activity::kStill) << "second " << i + 1;
}

}  // namespace
}  // namespace hips::estimation
