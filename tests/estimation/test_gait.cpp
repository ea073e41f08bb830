// Pattern recognition, step detection and Weinberg length, dead-reckoning covariance.
#include <gtest/gtest.h>

#include <functional>
#include <random>

#include "firmware/estimation/activity.hpp"
#include "firmware/estimation/gait_gate.hpp"
#include "firmware/estimation/pdr.hpp"
#include "firmware/estimation/step_detector.hpp"

namespace hips::estimation {
namespace {

// Vertical acceleration of a walker: the inverted-pendulum bounce at the step frequency, a heel
// strike transient at each contact, and sensor noise.
double gait_signal(double t, double f, double amp, double heel, std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 0.05);
  const double phase = f * t;
  const double since_contact = (phase - std::floor(phase)) / f;
  const double transient =
      heel * std::sin(2.0 * kPi * 22.0 * since_contact) * std::exp(-since_contact / 0.03);
  return amp * std::cos(2.0 * kPi * phase) + transient + n(rng);
}

struct Count {
  long steps = 0;
  double swing_sum = 0.0;
};

Count run_walk(double rate_hz, double f, double amp, double heel, double seconds, uint64_t seed) {
  StepSettings s;
  StepDetector d(s);
  std::mt19937_64 rng(seed);
  Count c;
  const double dt = 1.0 / rate_hz;
  for (long i = 0; static_cast<double>(i) * dt < seconds; ++i) {
    const double t = static_cast<double>(i) * dt;
    StepEvent ev;
    if (d.update(static_cast<int64_t>(t * 1e6), dt, gait_signal(t, f, amp, heel, rng), &ev)) {
      ++c.steps;
      c.swing_sum += ev.a_max - ev.a_min;
    }
  }
  return c;
}

struct WalkCase {
  const char* name;
  double f_hz, amp, heel;
};

class StepDetection : public ::testing::TestWithParam<std::tuple<WalkCase, double>> {};

TEST_P(StepDetection, CountsEveryStepAtAnyRate) {
  const auto& [w, rate] = GetParam();
  const double seconds = 60.0;
  const Count c = run_walk(rate, w.f_hz, w.amp, w.heel, seconds, 7);
  const double truth = w.f_hz * seconds;
  EXPECT_NEAR(static_cast<double>(c.steps), truth, 2.0) << w.name << " at " << rate << " Hz";
}

INSTANTIATE_TEST_SUITE_P(
    Gaits, StepDetection,
    ::testing::Combine(::testing::Values(WalkCase{"slow 0.5 m/s", 1.05, 0.7, 0.8},
                                         WalkCase{"normal 1.0 m/s", 1.7, 2.2, 1.5},
                                         WalkCase{"brisk 1.5 m/s", 2.1, 5.0, 2.5}),
                       ::testing::Values(50.0, 104.0, 285.714, 500.0)));

// A phone in a back pocket (measured on the Oxford recordings): the pattern repeats once per
// stride, with three peaks in it (contact of the pocket's leg, the thigh's swing, contact of
// the other leg) at phases 0, 0.33 and 0.58 of the stride.
double pocket_signal(double t, double stride_s, std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 0.05);
  const double ph = t / stride_s - std::floor(t / stride_s);
  auto pulse = [&](double at, double amp, double width_s) {
    double d = (ph - at) * stride_s;
    if (d > 0.5 * stride_s) d -= stride_s;
    if (d < -0.5 * stride_s) d += stride_s;
    return amp * std::exp(-0.5 * d * d / (width_s * width_s));
  };
  return pulse(0.0, 2.5, 0.05) + pulse(0.33, 1.6, 0.05) + pulse(0.58, 2.2, 0.05) - 0.8 + n(rng);
}

long count_steps(const StepSettings& s, double seconds, double rate_hz,
                 const std::function<double(double)>& signal, GaitPeriod* last = nullptr) {
  StepDetector d(s);
  long steps = 0;
  const double dt = 1.0 / rate_hz;
  for (long i = 0; static_cast<double>(i) * dt < seconds; ++i) {
    const double t = static_cast<double>(i) * dt;
    steps += d.update(static_cast<int64_t>(t * 1e6), dt, signal(t), nullptr) ? 1 : 0;
  }
  if (last) *last = d.gait_period();
  return steps;
}

TEST(GaitPeriod, ReadsTheStepPeriodFromStridesStepsAndSlowSteps) {
  std::mt19937_64 rng(21);
  GaitPeriod g;
  // Waist, normal walking: symmetric, the fundamental is the step.
  count_steps(
      StepSettings{}, 30, 100, [&](double t) { return gait_signal(t, 1.7, 2.2, 1.5, rng); }, &g);
  EXPECT_NEAR(g.step_period_s(), 1.0 / 1.7, 0.02);
  EXPECT_GT(g.correlation(), 0.8);
  // Pocket: the fundamental is the stride (1.07 s), the step half of it.
  count_steps(
      StepSettings{}, 30, 100, [&](double t) { return pocket_signal(t, 1.07, rng); }, &g);
  EXPECT_NEAR(g.fundamental_s(), 1.07, 0.03);
  EXPECT_NEAR(g.step_period_s(), 0.535, 0.02);
  // A slow walker (0.8 s steps) with a second peak in each step: the fundamental is long
  // enough to be a stride, but it is the step.
  count_steps(
      StepSettings{}, 30, 100,
      [&](double t) {
        const double ph = 2.0 * kPi * t / 0.8;
        return 1.0 * std::cos(ph) + 0.6 * std::cos(2.0 * ph + 0.3);
      },
      &g);
  EXPECT_NEAR(g.step_period_s(), 0.8, 0.03);
  // Noise: no opinion.
  std::normal_distribution<double> n(0.0, 0.2);
  count_steps(
      StepSettings{}, 30, 100, [&](double) { return n(rng); }, &g);
  EXPECT_EQ(g.step_period_s(), 0.0);
}

TEST(StepDetection, APocketsStridePatternCountsTwoStepsPerStride) {
  std::mt19937_64 rng(22);
  const double seconds = 60.0, stride = 1.07;
  const double truth = 2.0 * seconds / stride;
  for (double rate : {100.0, 405.0}) {
    const long n = count_steps(StepSettings{}, seconds, rate,
                               [&](double t) { return pocket_signal(t, stride, rng); });
    EXPECT_NEAR(static_cast<double>(n), truth, 0.03 * truth) << rate << " Hz";
    // The check is what makes the difference: without it the extra peak counts too.
    StepSettings off;
    off.period_guard_frac = off.period_guard_strong_frac = 0.0;
    const long n_off =
        count_steps(off, seconds, rate, [&](double t) { return pocket_signal(t, stride, rng); });
    EXPECT_GT(static_cast<double>(n_off), 1.2 * truth) << rate << " Hz";
  }
}

TEST(StepDetection, ACadenceChangeDoesNotLoseSteps) {
  // 30 s of slow walking, then 30 s brisk (1.4 -> 2.4 steps/s) and back: the gait period lags
  // the change by its window, and must not refuse the faster steps meanwhile.
  std::mt19937_64 rng(23);
  double phase = 0.0, last_t = 0.0;
  auto signal = [&](double t) {
    const double f = (t < 30.0 || t >= 60.0) ? 1.4 : 2.4;
    phase += f * (t - last_t);
    last_t = t;
    std::normal_distribution<double> n(0.0, 0.05);
    const double amp = f < 2.0 ? 1.2 : 4.0;
    return amp * std::cos(2.0 * kPi * phase) + n(rng);
  };
  const long n = count_steps(StepSettings{}, 90.0, 100.0, signal);
  StepSettings off;
  off.period_guard_frac = off.period_guard_strong_frac = 0.0;
  phase = last_t = 0.0;
  const long n_off = count_steps(off, 90.0, 100.0, signal);
  const double truth = 30.0 * 1.4 + 30.0 * 2.4 + 30.0 * 1.4;
  EXPECT_NEAR(static_cast<double>(n), truth, 3.0);  // the bout's first swing is no step
  EXPECT_GE(n, n_off - 2) << "the period check costs at most a step per cadence change";
}

// A creeping walker's slow steps (1.7 s each, a bounce of 0.3 m/s^2 peak to peak): the signal
// falls back from a peak far enough to confirm it only ~0.35 s later, past the gait cycle
// (2 s) the search waits from the last step's peak. The pending peak is still a step; on main
// the search restarted first and every other step was lost.
TEST(StepDetection, ACreepingWalkersSlowStepsAllCount) {
  std::mt19937_64 rng(31);
  std::normal_distribution<double> noise(0.0, 0.005);
  const double step_s = 1.7, seconds = 68.0;
  const long n = count_steps(StepSettings{}, seconds, 104.0, [&](double t) {
    return 0.15 * std::cos(2.0 * kPi * t / step_s) + noise(rng);
  });
  EXPECT_NEAR(static_cast<double>(n), seconds / step_s, 2.0);
}

// Noise 7x a consumer accelerometer's: the detector may propose swings near its floor, but
// they form no rhythm, so none counts.
TEST(StepDetection, NoiseAloneGivesNoStep) {
  StepSettings s;
  StepDetector d(s);
  GaitGate gate{GaitGateSettings{}};
  std::array<GaitGate::Candidate, GaitGate::kMaxHeld> out{};
  std::mt19937_64 rng(8);
  std::normal_distribution<double> n(0.0, 0.05);
  long steps = 0;
  for (int i = 0; i < 6000; ++i) {
    GaitGate::Candidate c;
    if (d.update(i * 10000, 0.01, n(rng), &c.ev))
      steps += gate.offer(c, true, {d.gait_period().step_period_s(), d.gait_period().correlation()},
                          &out);
  }
  EXPECT_EQ(steps, 0);
}

TEST(StepLength, WeinbergIsKTimesTheFourthRootOfTheSwing) {
  StepSettings s;
  StepDetector d(s);
  StepEvent e;
  e.a_max = 2.0;
  e.a_min = -1.0;
  EXPECT_NEAR(d.length(e, 0.5), 0.5 * std::pow(3.0, 0.25), 1e-12);
  // A stronger swing is a longer step.
  const Count slow = run_walk(100, 1.05, 0.7, 0.8, 30, 9);
  const Count brisk = run_walk(100, 2.1, 5.0, 2.5, 30, 9);
  EXPECT_GT(brisk.swing_sum / static_cast<double>(brisk.steps),
            3.0 * slow.swing_sum / static_cast<double>(slow.steps));
}

TEST(Activity, StillWalkingAndTurningOnTheSpot) {
  ActivitySettings s;
  std::mt19937_64 rng(10);
  std::normal_distribution<double> n(0.0, 0.01);
  {
    ActivityClassifier a(s);
    for (int i = 0; i < 500; ++i) a.update(i * 10000, n(rng), false, 0.0);
    EXPECT_EQ(a.activity(), Activity::kStill);
    EXPECT_TRUE(a.quiet());
  }
  {
    ActivityClassifier a(s);
    StepDetector d(StepSettings{});
    for (int i = 0; i < 1000; ++i) {
      const double t = i * 0.01;
      const double v = gait_signal(t, 1.7, 2.2, 1.5, rng);
      StepEvent ev;
      const bool st = d.update(i * 10000, 0.01, v, &ev);
      a.update(i * 10000, v, st, ev.period_s);
    }
    EXPECT_EQ(a.activity(), Activity::kWalk);
    EXPECT_GT(a.window_s(), 1.0);  // adapted to two step periods (~1.2 s)
  }
  {
    // Turning on the spot: the body moves (variance above alpha) but there is no gait.
    ActivityClassifier a(s);
    std::normal_distribution<double> jitter(0.0, 0.4);
    for (int i = 0; i < 500; ++i) a.update(i * 10000, jitter(rng), false, 0.0);
    EXPECT_FALSE(a.quiet());
    EXPECT_EQ(a.activity(), Activity::kStill);
  }
}

TEST(Pdr, CovarianceIsJacobianOfStepAndHeading) {
  Pdr p;
  p.reset(Vec2(1.0, 2.0), 0.0);
  const double s = 0.7, th = 0.5, vs = 0.01, vth = 0.002;
  p.step(s, th, vs, vth);
  EXPECT_TRUE(p.p().isApprox(Vec2(1.0 + s * std::cos(th), 2.0 + s * std::sin(th))));
  Mat2 J;
  J << std::cos(th), -s * std::sin(th), std::sin(th), s * std::cos(th);
  const Mat2 Q = J * Vec2(vs, vth).asDiagonal() * J.transpose();
  EXPECT_TRUE(p.P().isApprox(Q, 1e-12));
  // Full rank: uncertainty both along and across the step (the design's v P v^T is rank one).
  EXPECT_GT(Q.determinant(), 0.0);
}

}  // namespace
}  // namespace hips::estimation
