// Pattern recognition, step detection and Weinberg length, dead-reckoning covariance.
#include <gtest/gtest.h>

#include <random>

#include "firmware/estimation/activity.hpp"
#include "firmware/estimation/pdr.hpp"
#include "firmware/estimation/step_detector.hpp"

namespace hips::est {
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

TEST(StepDetection, NoiseAloneGivesNoStep) {
  StepSettings s;
  StepDetector d(s);
  std::mt19937_64 rng(8);
  std::normal_distribution<double> n(0.0, 0.05);
  long steps = 0;
  for (int i = 0; i < 6000; ++i) steps += d.update(i * 10000, 0.01, n(rng), nullptr) ? 1 : 0;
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
  // Full rank: uncertainty both along and across the step (the seed's v P v^T is rank one).
  EXPECT_GT(Q.determinant(), 0.0);
}

}  // namespace
}  // namespace hips::est
