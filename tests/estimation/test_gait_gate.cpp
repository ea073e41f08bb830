// Steps only inside a gait (GaitGate) and the walking direction from the gait (MountEstimator).
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <initializer_list>
#include <memory>
#include <random>
#include <utility>
#include <vector>

#include "firmware/estimation/gait_gate.hpp"
#include "firmware/estimation/mount_estimator.hpp"
#include "firmware/estimation/step_detector.hpp"

namespace hips::estimation {
namespace {

GaitGate::Candidate candidate(double t_s, double swing) {
  GaitGate::Candidate c;
  c.ev.peak_t_us = static_cast<int64_t>(t_s * 1e6);
  c.ev.t_us = c.ev.peak_t_us + 150000;
  c.ev.a_max = 0.5 * swing;
  c.ev.a_min = -0.5 * swing;
  return c;
}

// A walker's signal: it repeats at its step period, strongly correlated stride to stride.
GaitGate::Rhythm periodic(double step_s) { return {step_s, 0.9}; }

// Offers candidates at the given times (all upright, swing 2 m/s^2, the signal periodic at
// 0.55 s unless told otherwise); returns the steps counted.
long count(GaitGate& g, const std::vector<double>& times, double swing = 2.0,
           GaitGate::Rhythm rhythm = periodic(0.55)) {
  std::array<GaitGate::Candidate, GaitGate::kMaxHeld> out{};
  long n = 0;
  for (double t : times) n += g.offer(candidate(t, swing), true, rhythm, &out);
  return n;
}

std::vector<double> cadence(double t0, double step_s, int n) {
  std::vector<double> t;
  for (int i = 0; i < n; ++i) t.push_back(t0 + step_s * i);
  return t;
}

TEST(GaitGate, PeaksAtACadenceWithoutAPeriodicSignalCountNothing) {
  // A hand turning a unit: its peaks may come at a walking cadence, the signal does not repeat.
  GaitGate g{GaitGateSettings{}};
  EXPECT_EQ(count(g, cadence(10.0, 0.55, 12), 2.0, GaitGate::Rhythm{}), 0);
  GaitGate weak{GaitGateSettings{}};  // a period, but hardly correlated stride to stride
  EXPECT_EQ(count(weak, cadence(10.0, 0.55, 12), 2.0, GaitGate::Rhythm{0.55, 0.4}), 0);
  GaitGate other{GaitGateSettings{}};  // a strong period, but not the peaks' cadence
  EXPECT_EQ(count(other, cadence(10.0, 0.55, 12), 2.0, periodic(1.6)), 0);
}

TEST(GaitGate, AStridePeriodConfirmsItsSteps) {
  // A swinging carry repeats once per stride: the steps come at half the signal's period.
  GaitGate g{GaitGateSettings{}};
  EXPECT_EQ(count(g, cadence(10.0, 0.55, 12), 2.0, periodic(1.1)), 12);
}

TEST(GaitGate, ABoutThatLosesItsPeriodHoldsItsCandidatesUntilItComesBack) {
  GaitGate g{GaitGateSettings{}};
  EXPECT_EQ(count(g, cadence(10.0, 0.55, 6)), 6);
  // The signal stops repeating (a U-turn, or the walker stopped and fidgets): nothing counts...
  EXPECT_EQ(count(g, cadence(13.3, 0.55, 4), 2.0, GaitGate::Rhythm{}), 0);
  // ... until it repeats again: then the held candidates count too (steps of a turn, once).
  EXPECT_EQ(count(g, cadence(15.5, 0.55, 4)), 8);
  // Fidgeting that never repeats counts nothing.
  EXPECT_EQ(count(g, cadence(30.0, 0.55, 10), 2.0, GaitGate::Rhythm{}), 0);
}

TEST(GaitGate, ARhythmCountsEveryStepIncludingTheFirstOnes) {
  GaitGate g{GaitGateSettings{}};
  std::vector<double> t;
  for (int i = 0; i < 12; ++i) t.push_back(10.0 + 0.55 * i);
  EXPECT_EQ(count(g, t), 12);
}

TEST(GaitGate, IsolatedOrIrregularEventsCountNothing) {
  GaitGate g{GaitGateSettings{}};
  // A bend, a sit-down, a knock: events seconds apart; then two bumps 0.6 s apart (a weight
  // shift and back) and, 0.3 s later, a third (the cadence halved from one step to the next).
  EXPECT_EQ(count(g, {1.0, 4.0, 9.5, 20.0, 20.6, 20.9}), 0);
  EXPECT_FALSE(g.confirmed());
}

// A walker creeping at 0.3-0.35 m/s steps every ~1.45 s, its left and right steps up to ~10 %
// apart (1.3 / 1.6 s): every step counts, the first ones too (a slowest cadence of 1.5 s
// restarted the bout at each longer step: nothing was ever confirmed).
TEST(GaitGate, ACreepingWalkersAsymmetricStepsCountFromTheFirst) {
  std::vector<double> walk;
  for (int i = 0; i < 12; ++i) walk.push_back(10.0 + 1.45 * i + (i % 2 ? 0.15 : 0.0));
  GaitGate g{GaitGateSettings{}};
  EXPECT_EQ(count(g, walk, 0.6, periodic(1.45)), 12);
}

// A walker slowing to a stop takes its last step later than its cadence: the slowest walkers'
// (1.4 s a step) after more than the slowest cadence's 1.8 s. Within the bout's rhythm (the
// interval within max_ratio of the one before) it is still a step of the bout; a candidate
// later than that is not (it starts a bout of its own, which nothing confirms).
TEST(GaitGate, ASlowWalkersLastStepCountsThoughSlowerThanTheSlowestCadence) {
  std::vector<double> walk = cadence(10.0, 1.4, 8);
  walk.push_back(walk.back() + 2.3);
  GaitGate g{GaitGateSettings{}};
  EXPECT_EQ(count(g, walk, 2.0, periodic(1.4)), 9);
  walk.back() += 1.0;  // 3.3 s: beyond 1.8 x 1.4
  GaitGate late{GaitGateSettings{}};
  EXPECT_EQ(count(late, walk, 2.0, periodic(1.4)), 8);
}

// Only the last step may come later than the slowest cadence: intervals that keep growing by
// up to max_ratio (2.5, 4.4, 7.9 s: weight shifts after stopping) are not steps.
TEST(GaitGate, OnlyOneStepMayComeLaterThanTheSlowestCadence) {
  std::vector<double> walk = cadence(10.0, 1.4, 8);
  for (const double interval : {2.5, 4.4, 7.9}) walk.push_back(walk.back() + interval);
  GaitGate g{GaitGateSettings{}};
  EXPECT_EQ(count(g, walk, 2.0, periodic(1.4)), 9);
}

// A walker's cadence does not halve from one step to the next, however slow a cadence could
// be: a candidate 1.75 s after a 0.85 s step (sitting down 0.2 s after the last step) is no step.
TEST(GaitGate, ACandidateFarSlowerThanTheBoutsCadenceIsNoStep) {
  std::vector<double> walk = cadence(10.0, 0.85, 8);
  walk.push_back(walk.back() + 1.75);
  GaitGate g{GaitGateSettings{}};
  EXPECT_EQ(count(g, walk, 2.0, periodic(0.85)), 8);
}

TEST(GaitGate, AShortSwingCountsOnlyWhenTheGaitGoesOnAfterIt) {
  // The steps of a U-turn's pivot are short (StepEvent::short_swing); so is the waist fidgeting
  // after a stop. They count when two candidates of the gait's own swing follow in rhythm (the
  // walk after the turn), not when the bout ends with them.
  std::array<GaitGate::Candidate, GaitGate::kMaxHeld> out{};
  auto offer = [&](GaitGate& g, double t, bool short_swing) {
    GaitGate::Candidate c = candidate(t, short_swing ? 0.3 : 2.0);
    c.ev.short_swing = short_swing;
    return g.offer(c, true, periodic(0.55), &out);
  };
  GaitGate turn{GaitGateSettings{}};
  long n = count(turn, cadence(10.0, 0.55, 8));
  ASSERT_EQ(n, 8);
  for (int i = 0; i < 3; ++i) n += offer(turn, 10.0 + 0.55 * (8 + i), true);  // the pivot
  n += offer(turn, 10.0 + 0.55 * 11, false);
  EXPECT_EQ(n, 8);  // held: one step of the gait's swing may be the waist's
  n += offer(turn, 10.0 + 0.55 * 12, false);
  EXPECT_EQ(n, 13);  // the walk went on: the pivot's steps and both after it count
  GaitGate stop{GaitGateSettings{}};
  long m = count(stop, cadence(10.0, 0.55, 8));
  for (int i = 0; i < 4; ++i) m += offer(stop, 10.0 + 0.55 * (8 + i), true);  // fidgeting
  m += offer(stop, 30.0, false);  // the next walk, long after
  EXPECT_EQ(m, 8);
}

// 8 steps 0.55 s apart, short swings of `swing` after the given intervals, then `walk_on` steps
// 0.55 s apart from `set_off_s` after the last short swing: the steps counted.
long walk_fidget_walk(std::initializer_list<double> intervals, double swing, double set_off_s,
                      int walk_on) {
  std::array<GaitGate::Candidate, GaitGate::kMaxHeld> out{};
  GaitGate g{GaitGateSettings{}};
  long n = count(g, cadence(10.0, 0.55, 8));
  EXPECT_EQ(n, 8);
  double t = 10.0 + 0.55 * 7;
  for (const double interval : intervals) {
    t += interval;
    GaitGate::Candidate c = candidate(t, swing);
    c.ev.short_swing = true;
    n += g.offer(c, true, periodic(0.55), &out);
  }
  for (int i = 0; i < walk_on; ++i)
    n += g.offer(candidate(t + set_off_s + 0.55 * i, 2.0), true, periodic(0.55), &out);
  return n;
}

TEST(GaitGate, ShortSwingsWithoutARhythmAreNotHeldForTheNextWalk) {
  // After a brisk walk the waist fidgets: six short swings at no cadence (1.6 s after 0.7 s),
  // then the walk goes on. A pivot's steps follow one another, each within max_ratio of the
  // one before; these are no steps and must not count with the walk (16 when every short
  // swing was held). The walk's two steps are a new bout's, held until it is confirmed.
  EXPECT_EQ(walk_fidget_walk({0.9, 1.4, 0.7, 1.6, 1.1, 1.3}, 0.3, 1.35, 2), 8);
}

// A short swing that breaks the held swings' rhythm ends the bout and heads none: the waist
// fidgeting after a stop, the next walk setting off 0.8 s later (review10: 17 counted when it
// started the walk's bout and was released with it).
TEST(GaitGate, AShortSwingOutOfRhythmHeadsNoBout) {
  EXPECT_EQ(walk_fidget_walk({0.9, 1.4, 0.7, 1.6}, 0.5, 0.8, 8), 16);
}

TEST(GaitGate, APivotsStepsCountThoughTheStepIntoItCameAStepLate) {
  // The braking step into a pivot is missed now and then (its peak stands little above the
  // next): the first short swing comes two steps after the last (robustness seed 12, walker
  // 1004 trial 0). The pivot's steps keep their rhythm after it; all count when the walk goes
  // on (none of the 6 when the first short swing too had to be within max_ratio of the step
  // before).
  std::array<GaitGate::Candidate, GaitGate::kMaxHeld> out{};
  GaitGate g{GaitGateSettings{}};
  std::vector<double> t = cadence(10.0, 0.835, 8);
  long n = count(g, t, 2.0, periodic(0.8));
  ASSERT_EQ(n, 8);
  for (const double interval : {1.679, 0.816, 0.863, 0.768, 0.921, 0.749}) {
    t.push_back(t.back() + interval);
    const bool pivot = t.size() <= 8 + 4;
    GaitGate::Candidate c = candidate(t.back(), pivot ? 0.3 : 2.0);
    c.ev.short_swing = pivot;
    n += g.offer(c, true, periodic(0.8), &out);
  }
  EXPECT_EQ(n, 14);
}

// Detector and gate on a vertical-acceleration signal sampled at 100 Hz, the rhythm from the
// detector's own GaitPeriod (as the navigator does); the steps counted.
long gated_steps(const std::function<double(double)>& a_v, double seconds,
                 const GaitGateSettings& gs = GaitGateSettings{}) {
  StepDetector d{StepSettings{}};
  GaitGate g{gs};
  std::array<GaitGate::Candidate, GaitGate::kMaxHeld> out{};
  long n = 0;
  const double dt = 0.01;
  for (long i = 0; static_cast<double>(i) * dt < seconds; ++i) {
    const double t = static_cast<double>(i) * dt;
    GaitGate::Candidate c;
    if (!d.update(static_cast<int64_t>(std::llround(t * 1e6)), dt, a_v(t), &c.ev)) continue;
    const GaitPeriod& gp = d.gait_period();
    n += g.offer(c, true, {gp.step_period_s(), gp.correlation(), true}, &out);
  }
  return n;
}

// 10 s of brisk walking (1.8 Hz, swing 10 m/s^2: ~0.8 m steps), then `after` from t = 10 s
// (its own time from there).
std::function<double(double)> brisk_then(std::function<double(double)> after) {
  return [after](double t) {
    return t < 10.0 ? 5.0 * std::sin(2.0 * kPi * 1.8 * t) : after(t - 10.0);
  };
}

TEST(GaitGateWithDetector, FidgetingAfterAStopCountsNoStep) {
  // Standing after the walk, the waist fidgets: bursts of 1-4 cycles of 0.2-0.5 m/s^2 at
  // 1.5-2 Hz (a weight shift, a sway), 0.6-1.5 s apart: as short as a pivot's steps, and as
  // quick as the walk's, but the walk does not go on after them.
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> amp(0.2, 0.5), freq(1.5, 2.0), rest(0.6, 1.5);
  std::uniform_int_distribution<int> burst(1, 4);
  std::vector<std::pair<double, double>> cycles;  // (start s, amplitude); 0: at rest
  for (double t = 0.3; t < 25.0; t += rest(rng)) {
    for (int i = burst(rng); i > 0; --i, t += 1.0 / freq(rng)) cycles.emplace_back(t, amp(rng));
    cycles.emplace_back(t, 0.0);
  }
  const auto fidget = [cycles](double u) {
    std::size_t k = 0;
    while (k + 1 < cycles.size() && cycles[k + 1].first <= u) ++k;
    if (u < cycles[0].first || k + 1 == cycles.size()) return 0.0;
    const double len = cycles[k + 1].first - cycles[k].first;
    return cycles[k].second * std::sin(2.0 * kPi * (u - cycles[k].first) / len);
  };
  EXPECT_NEAR(static_cast<double>(gated_steps(brisk_then(fidget), 35.0)), 18.0, 1.0);
}

TEST(GaitGateWithDetector, FidgetingBetweenTwoWalksCountsNoStep) {
  // A walker stops for 4 s, the waist fidgeting (as above), and walks on: the fidget's short
  // swings at no cadence are not the walk's steps when it goes on (1-4 more were counted when
  // every short swing was held). Both walks count, nothing more. (Within a stop of 2 s the
  // fidget's few swings can keep the walk's cadence, as a pivot's do: they count.)
  for (const double stop_s : {4.0})
    for (const unsigned seed : {1U, 2U, 3U, 4U, 5U, 6U, 7U, 8U}) {
      std::mt19937_64 rng(seed);
      std::uniform_real_distribution<double> amp(0.2, 0.5), freq(1.5, 2.0), rest(0.6, 1.5);
      std::uniform_int_distribution<int> burst(1, 4);
      std::vector<std::pair<double, double>> cycles;  // (start s, amplitude); 0: at rest
      for (double t = 0.3; t < stop_s; t += rest(rng)) {
        for (int i = burst(rng); i > 0; --i, t += 1.0 / freq(rng)) cycles.emplace_back(t, amp(rng));
        cycles.emplace_back(t, 0.0);
      }
      const auto stop_and_go = [cycles, stop_s](double u) {
        if (u >= stop_s) return -5.0 * std::sin(2.0 * kPi * 1.8 * (u - stop_s));
        std::size_t k = 0;
        while (k + 1 < cycles.size() && cycles[k + 1].first <= u) ++k;
        if (u < cycles[0].first || k + 1 == cycles.size()) return 0.0;
        const double len = cycles[k + 1].first - cycles[k].first;
        return cycles[k].second * std::sin(2.0 * kPi * (u - cycles[k].first) / len);
      };
      const double walk_on_s = 10.0;
      const double n = static_cast<double>(
          gated_steps(brisk_then(stop_and_go), 10.0 + stop_s + walk_on_s + 0.3));
      EXPECT_LE(n, 18.0 + 1.8 * walk_on_s) << "stop " << stop_s << " s, seed " << seed;
      EXPECT_GE(n, 18.0 + 1.8 * walk_on_s - 2.0) << "stop " << stop_s << " s, seed " << seed;
    }
}

// A walker stops, crouches 0.5 m (1.2 s down, 4 s held, 1.2 s up: the pelvis's height a raised
// cosine), stands 0.5 s and walks on: 10 s at 1.8 Hz each, from mid-stance (the pelvis at rest).
// The sensor's vertical reads 0.05 m/s^2 high throughout.
double walk_crouch_walk(double t) {
  constexpr double kDepth = 0.5, kRamp = 1.2, kDown = 10.3, kUp = 15.5, kWalkOn = kUp + kRamp + 0.5;
  const double w = kPi / kRamp;
  const auto ramp = [&](double tau) { return 0.5 * kDepth * w * w * std::cos(w * tau); };
  double a = 0.05;
  if (t < 10.0 || (t >= kWalkOn && t < kWalkOn + 10.0))
    a -= 5.0 * std::cos(2.0 * kPi * 1.8 * (t < 10.0 ? t : t - kWalkOn));
  if (t >= kDown && t < kDown + kRamp) a -= ramp(t - kDown);
  if (t >= kUp && t < kUp + kRamp) a += ramp(t - kUp);
  return a;
}

TEST(StepDetector, ThePelvisKeepsItsLevelWalkingAndRisesStandingUp) {
  // Each candidate's rise since the last: the walk's within a few cm of level (the bias
  // cancels); the crouch's bottom's the fall; the first candidate after standing up (its peak at
  // the top, the last one's, the first after the hold, as the rise was under way) the rise
  // (+0.32 when that one was taken at rest too: its climb counted as the integral's error).
  StepDetector d{StepSettings{}};
  std::vector<std::pair<double, double>> rises;  // (peak s, rise m), known ones
  for (long i = 0; i < 2800; ++i) {
    const double t = 0.01 * static_cast<double>(i);
    StepEvent ev;
    if (d.update(static_cast<int64_t>(std::llround(t * 1e6)), 0.01, walk_crouch_walk(t), &ev) &&
        ev.rise_known)
      rises.emplace_back(static_cast<double>(ev.peak_t_us) * 1e-6, ev.rise_m);
  }
  int walking = 0;
  double down = 0.0, up = 0.0;
  for (const auto& [t, rise] : rises) {
    if ((t > 1.0 && t < 10.0) || (t > 18.0 && t < 27.0)) {
      EXPECT_LT(std::abs(rise), 0.03) << "walking, at " << t << " s";
      ++walking;
    }
    if (t > 10.3 && t < 12.0) down = std::min(down, rise);
    if (t > 15.5 && t < 17.5) up = std::max(up, rise);
  }
  EXPECT_GE(walking, 30);
  EXPECT_NEAR(down, -0.5, 0.1);
  EXPECT_NEAR(up, 0.5, 0.1);
}

TEST(GaitGateWithDetector, TheWaistSettlingAfterABriskWalkIsNoStep) {
  // A brisk walk stops after a step's valley: the waist rises a little (1 m/s^2, a tenth of a
  // step's swing), falls a little where the next valley is due, rises again and settles. A
  // peak ended on that shallow valley is a short swing, counted only if the walk goes on; it
  // does not: the settling adds no step to the walk's (one more when a shallow ending was not
  // short: its swing is more than a quarter of the walk's).
  constexpr double f = 1.8, stop_s = (17.0 + 0.75) / f;  // the 18th step's valley
  const auto walk_then_settle = [](double t) {
    if (t < stop_s) return 5.0 * std::sin(2.0 * kPi * f * t);
    const double u = t - stop_s;  // from -5 up to a bump of ~0.8, then down to rest
    const auto bump = [u](double at_s, double height) {
      return height * std::exp(-(u - at_s) * (u - at_s) / (0.2 * 0.2));
    };
    return -5.0 * std::exp(-u / 0.12) + bump(0.4, 1.0) + bump(1.0, 0.6);
  };
  const auto walk_then_rest = [](double t) {
    return t < stop_s ? 5.0 * std::sin(2.0 * kPi * f * t) : -5.0 * std::exp(-(t - stop_s) / 0.12);
  };
  EXPECT_EQ(gated_steps(walk_then_settle, 20.0), gated_steps(walk_then_rest, 20.0));
}

TEST(GaitGateWithDetector, AWalkerSlowingForGoodKeepsCounting) {
  // From brisk walking to creeping (0.3 m/s: ~0.3 m steps at 1 Hz, swing 0.6 m/s^2, 1/17 of
  // the brisk one's) within a step, for 30 s: more short steps in a row than any U-turn takes,
  // in a gait's rhythm: the new gait. A few are lost while it is confirmed, not all 30.
  const auto creep = [](double u) { return 0.3 * std::sin(2.0 * kPi * 1.0 * u); };
  const double n = static_cast<double>(gated_steps(brisk_then(creep), 40.0));
  EXPECT_GE(n, 18.0 + 30.0 - 10.0);
  EXPECT_LE(n, 18.0 + 30.0 + 1.0);
}

TEST(GaitGate, AUTurnsShortStepsAllCountWithTheStepsIntoAndOutOfIt) {
  // A U-turn's pivot takes up to four short steps, and the braking step into it and the first
  // step out of it are short too: six short swings, then the walk goes on (two steps of the
  // gait's swing: no forward cue here). Every one counts.
  std::array<GaitGate::Candidate, GaitGate::kMaxHeld> out{};
  GaitGate g{GaitGateSettings{}};
  long n = count(g, cadence(10.0, 0.55, 8));
  ASSERT_EQ(n, 8);
  for (int i = 0; i < 8; ++i) {
    GaitGate::Candidate c = candidate(10.0 + 0.55 * (8 + i), i < 6 ? 0.3 : 2.0);
    c.ev.short_swing = i < 6;
    n += g.offer(c, true, periodic(0.55), &out);
  }
  EXPECT_EQ(n, 16);
}

TEST(GaitGate, ASlowPivotsStepsCountThoughTheBrakingStepCameEarly) {
  // A slow walker (1.31 s a step) brakes into a pivot: the braking step's peak ends early on
  // its shallow valley (0.94 s), the pivot's first step comes 1.90 s after it, beyond the
  // slowest cadence and more than max_ratio x 0.94 s later, yet within max_ratio of the gait's
  // period: no quicker cadence came before it, the bout goes on (robustness seed 5, 1011/2).
  std::array<GaitGate::Candidate, GaitGate::kMaxHeld> out{};
  GaitGate g{GaitGateSettings{}};
  std::vector<double> t = cadence(10.0, 1.31, 8);
  long n = count(g, t, 2.0, periodic(1.31));
  ASSERT_EQ(n, 8);
  for (const double interval : {0.94, 1.90, 1.45, 1.59, 1.27, 1.60, 1.32, 1.37}) {
    t.push_back(t.back() + interval);
    const bool pivot = t.size() <= 8 + 5;
    GaitGate::Candidate c = candidate(t.back(), pivot ? 0.1 : 2.0);
    c.ev.short_swing = pivot;
    n += g.offer(c, true, periodic(1.31), &out);
  }
  EXPECT_EQ(n, 16);
}

TEST(GaitGateWithDetector, APivotsStepsAfterTheBrakingStepCount) {
  // From brisk walking (1.8 Hz, swing 10 m/s^2) the step into a pivot brakes: its peak (0.6
  // m/s^2) stands well above the pivot's four steps, whose bounce (0.1 m/s^2, as the
  // simulator's pivots) never falls back a third of the rise from the last brisk valley. Then
  // the walk goes on (from its valley). The braking step, the pivot's and the walk's all count
  // (34 of 41 when the detector waits for the braking step's peak to fall that far).
  constexpr double f = 1.8, brake_s = 0.5 / f, pivot_s = brake_s + 4.0 / f;
  const auto pivot = [](double u) {
    if (u < brake_s) return 0.6 * std::sin(2.0 * kPi * f * u);
    if (u < pivot_s) return -0.1 * std::sin(2.0 * kPi * f * (u - brake_s));
    return -5.0 * std::sin(2.0 * kPi * f * (u - pivot_s));
  };
  const double walk_on_s = 10.0;  // and half a step for the last one's confirmation
  const double seconds = 10.0 + pivot_s + walk_on_s + 0.5 / f;
  const double n = static_cast<double>(gated_steps(brisk_then(pivot), seconds));
  EXPECT_NEAR(n, 18.0 + 1.0 + 4.0 + f * walk_on_s, 1.0);
}

TEST(GaitGateWithDetector, APivotsShallowerStepsCountFromTheValleyTheBrakingStepEndedOn) {
  // A shallow ending has passed its valley: the next swing is measured from it. Restarting the
  // valley search from the sample that ended the peak (already the search's margin above the
  // dip) measured the pivot's next swing that much too small: with a bounce of 0.07 m/s^2 a
  // pivot step was lost (39 of 41).
  for (const double bounce : {0.07, 0.1}) {
    constexpr double f = 1.8, brake_s = 0.5 / f, pivot_s = brake_s + 4.0 / f;
    const auto pivot = [bounce](double u) {
      if (u < brake_s) return 0.6 * std::sin(2.0 * kPi * f * u);
      if (u < pivot_s) return -bounce * std::sin(2.0 * kPi * f * (u - brake_s));
      return -5.0 * std::sin(2.0 * kPi * f * (u - pivot_s));
    };
    const double walk_on_s = 10.0;
    const double seconds = 10.0 + pivot_s + walk_on_s + 0.5 / f;
    const double n = static_cast<double>(gated_steps(brisk_then(pivot), seconds));
    EXPECT_NEAR(n, 18.0 + 1.0 + 4.0 + f * walk_on_s, 1.0) << "bounce " << bounce;
  }
}

TEST(GaitGate, AShortSwingCarriedForwardCountsWithTheFirstStepAfterIt) {
  // A U-turn's short steps carry the pelvis forward as any step does (the horizontal
  // acceleration follows the bounce's rate in one direction: Candidate::lead): they count as
  // soon as one step of the gait's own swing follows, not a step later (the track would take
  // them in late, into the walk after the turn). Without that cue, two are needed.
  std::array<GaitGate::Candidate, GaitGate::kMaxHeld> out{};
  auto offer = [&](GaitGate& g, double t, bool short_swing, const Vec2& lead) {
    GaitGate::Candidate c = candidate(t, short_swing ? 0.3 : 2.0);
    c.ev.short_swing = short_swing;
    c.lead = lead;
    c.lead_mag = 1.0;
    return g.offer(c, true, periodic(0.55), &out);
  };
  const auto scattered = [](int i) -> Vec2 {
    return Vec2(0.5 * std::cos(2.1 * i), 0.5 * std::sin(2.1 * i));
  };
  for (const bool forward : {true, false}) {
    GaitGate g{GaitGateSettings{}};
    long n = 0;
    for (double t : cadence(10.0, 0.55, 8)) n += offer(g, t, false, Vec2(0.9, 0.0));
    ASSERT_EQ(n, 8);
    // The pivot: forward, each step's evidence along the body's forward axis (0.5 of its
    // magnitude, as the simulator's pivots show); else scattered (a sway: no direction).
    for (int i = 0; i < 3; ++i)
      n += offer(g, 10.0 + 0.55 * (8 + i), true, forward ? Vec2(0.5, 0.0) : scattered(i));
    n += offer(g, 10.0 + 0.55 * 11, false, Vec2(0.9, 0.0));
    EXPECT_EQ(n, forward ? 12 : 8) << (forward ? "carried forward" : "no direction");
  }
}

TEST(GaitGate, ASwingInPlaceAfterTheLastStepDoesNotReleaseTheHeldSwing) {
  // A walker stops and crouches (or works a hose): the waist settles after the last step (a
  // short swing, carried on by the walk's deceleration), then the crouch makes a swing of the
  // gait's size in rhythm, in place (review9's splices: coherence 0.04-0.05). That is no step
  // of the walk going on: it released the held swing and itself as two steps. The first step
  // out of a pivot carries the pelvis forward (>= 0.36 on the simulator).
  std::array<GaitGate::Candidate, GaitGate::kMaxHeld> out{};
  auto offer = [&](GaitGate& g, double t, bool short_swing, const Vec2& lead) {
    GaitGate::Candidate c = candidate(t, short_swing ? 0.2 : 2.0);
    c.ev.short_swing = short_swing;
    c.lead = lead;
    c.lead_mag = 1.0;
    return g.offer(c, true, periodic(1.0), &out);
  };
  for (const bool in_place : {true, false}) {
    GaitGate g{GaitGateSettings{}};
    long n = 0;
    for (double t : cadence(10.0, 1.0, 8)) n += offer(g, t, false, Vec2(0.9, 0.0));
    ASSERT_EQ(n, 8);
    n += offer(g, 18.3, true, Vec2(0.6, 0.0));  // the waist settling, 1.3 s after the last step
    n += offer(g, 19.6, false, in_place ? Vec2(0.05, 0.0) : Vec2(0.9, 0.0));
    EXPECT_EQ(n, in_place ? 8 : 10) << (in_place ? "a swing in place" : "the walk goes on");
  }
}

TEST(GaitGate, ALeanEndsTheBoutAndCountsNothing) {
  GaitGate g{GaitGateSettings{}};
  std::array<GaitGate::Candidate, GaitGate::kMaxHeld> out{};
  long n = 0;
  for (int i = 0; i < 10; ++i) n += g.offer(candidate(0.6 * i, 2.0), false, periodic(0.6), &out);
  EXPECT_EQ(n, 0);
}

// Candidates at the given peak times (s), each after the given rise (m; the first's not known),
// at a rhythm of `period`: the steps counted.
long counted_after_rises(const std::vector<std::pair<double, double>>& peaks_and_rises,
                         double period, const GaitGateSettings& s = GaitGateSettings{}) {
  GaitGate g{s};
  std::array<GaitGate::Candidate, GaitGate::kMaxHeld> out{};
  long n = 0;
  for (std::size_t i = 0; i < peaks_and_rises.size(); ++i) {
    GaitGate::Candidate c = candidate(peaks_and_rises[i].first, 2.0);
    c.ev.rise_m = peaks_and_rises[i].second;
    c.ev.rise_known = i > 0;
    n += g.offer(c, true, periodic(period), &out);
  }
  return n;
}

// Steps of a flight from a standstill, each rising by `rise`, every 0.65 s: the steps counted.
long steps_up_a_flight(double rise, int steps) {
  std::vector<std::pair<double, double>> flight;
  for (int i = 0; i < steps; ++i) flight.emplace_back(10.0 + 0.65 * i, i > 0 ? rise : 0.0);
  return counted_after_rises(flight, 0.65);
}

TEST(GaitGate, StairsRiseOrFallByAStairAStepAndCount) {
  // Up and down by a stair's rise from rest to rest (0.18 m a step: a steady climb reads level
  // in the detector, StepDetector.AFlightClimbedSteadilyReadsLevel), from the first step on.
  for (const double rise : {0.18, -0.18}) EXPECT_EQ(steps_up_a_flight(rise, 12), 12) << rise;
}

TEST(GaitGate, CrouchingDownAndStandingUpInARowAreNoSteps) {
  // Two rises beyond a stair's in a row, the second the other way: no stairs. The walk counts
  // from the first step after standing up.
  const std::vector<std::pair<double, double>> walk_crouch_walk = {
      {20.0, 0.0}, {20.6, -0.4}, {21.3, 0.4}, {22.0, 0.0}, {22.6, 0.0}, {23.2, 0.0},
      {23.8, 0.0}, {24.4, 0.0},  {25.0, 0.0}, {25.6, 0.0}, {26.2, 0.0}};
  EXPECT_EQ(counted_after_rises(walk_crouch_walk, 0.65), 8);
}

TEST(GaitGate, ACandidateAfterARiseBeyondAStairsIsNoStepNorAreTheHeldOnes) {
  // Crouched, the walker stands up (0.4 m; its candidates as the rise begins and where it ends,
  // at a walking interval before the walk's first step) and walks on: the walk's steps count,
  // from its first, not the crouch's (held with them, they counted when the walk confirmed).
  const std::vector<std::pair<double, double>> crouch_then_walk = {
      {20.0, 0.0}, {21.1, 0.4}, {21.8, -0.03}, {22.4, 0.0}, {23.0, 0.0},
      {23.6, 0.0}, {24.2, 0.0}, {24.8, 0.0},   {25.4, 0.0}, {26.0, 0.0}};
  EXPECT_EQ(counted_after_rises(crouch_then_walk, 0.6), 8);
  GaitGateSettings any_rise;
  any_rise.max_step_rise_m = 1e9;
  EXPECT_EQ(counted_after_rises(crouch_then_walk, 0.6, any_rise), 10);  // without the level
}

TEST(GaitGate, TheWeightShiftBeforeTheFirstStepIsNotAStep) {
  GaitGate g{GaitGateSettings{}};
  std::array<GaitGate::Candidate, GaitGate::kMaxHeld> out{};
  long n = g.offer(candidate(0.0, 0.3), true, periodic(0.7),
                   &out);  // weight shift: 1/10 of a step's swing
  for (int i = 1; i <= 8; ++i) n += g.offer(candidate(0.7 * i, 3.0), true, periodic(0.7), &out);
  EXPECT_EQ(n, 8);
}

// The cues over 4 s of motion at 1.8 Hz: a_v = v cos, horizontal a_h = h (cos, sin) at the same
// rate, the world-frame rotation rate `gyr` (nullptr: no gyro).
bool gait_like(double v, double h, const Vec3* gyr) {
  GaitGateSettings s;
  GaitGate::Cues cues(s);
  for (int i = 0; i < 400; ++i) {
    const double w = 2.0 * kPi * 1.8 * 0.01 * i;
    cues.update(0.01, v * std::cos(w), h * Vec2(std::cos(w + 1.0), std::sin(w + 1.0)), gyr);
  }
  return cues.gait_like();
}

TEST(GaitGate, CuesAWalkingTrunkBouncesVertically) {
  // A slow walker: small, but the vertical carries as much as the horizontal.
  EXPECT_TRUE(gait_like(0.15, 0.12, nullptr));
  // A unit moved sideways by hand: horizontal motion with little vertical in it.
  EXPECT_FALSE(gait_like(0.3, 1.5, nullptr));
}

TEST(GaitGate, CuesEachSwingMustBounceNotOnlyTheRecentMotion) {
  // 4 s of walking at 1.8 Hz (vertical as large as horizontal), a candidate, then a hose hauled
  // fore and aft at 1 Hz (its vertical a sixth of its horizontal) for 0.7 s: the running means
  // still hold the walk (gait_like), the swing since the candidate does not bounce.
  GaitGate::Cues cues{GaitGateSettings{}};
  for (int i = 0; i < 400; ++i) {
    const double w = 2.0 * kPi * 1.8 * 0.01 * i;
    cues.update(0.01, 2.0 * std::cos(w), 2.0 * Vec2(std::cos(w + 1.0), 0.3 * std::sin(w)), nullptr);
  }
  EXPECT_TRUE(cues.swing_bounces());
  cues.on_candidate(0.55);
  for (int i = 0; i < 70; ++i) {
    const double w = 2.0 * kPi * 1.0 * 0.01 * i;
    cues.update(0.01, 0.5 * std::cos(w + 0.7), Vec2(3.0 * std::cos(w), 0.0), nullptr);
  }
  EXPECT_TRUE(cues.gait_like());
  EXPECT_FALSE(cues.swing_bounces());
  // A slow walker's smooth step: small, its vertical as large as its horizontal.
  cues.on_candidate(0.7);
  for (int i = 0; i < 70; ++i) {
    const double w = 2.0 * kPi * 1.4 * 0.01 * i;
    cues.update(0.01, 0.15 * std::cos(w), Vec2(0.12 * std::cos(w + 1.0), 0.0), nullptr);
  }
  EXPECT_TRUE(cues.swing_bounces());
}

TEST(GaitGate, CuesAGaitCarriesThePelvisForward) {
  // Over a stride (two steps at 1.8 Hz): the walking pelvis's forward acceleration follows the
  // bounce's rate (an inverted pendulum), its sideways sway runs at half the step rate (one
  // step's evidence sideways, the next one's back: it cancels over a stride, as over the held
  // candidates the gate sums); swaying on the spot has the sway alone, bobbing has some
  // horizontal motion in phase with the bounce itself (a unit a little tilted).
  auto coherence = [](double forward, double sideways, double in_phase) {
    GaitGateSettings s;
    GaitGate::Cues cues(s);
    cues.update(0.01, 0.0, Vec2::Zero(), nullptr);
    cues.on_candidate();
    for (int i = 1; i <= 111; ++i) {
      const double w = 2.0 * kPi * 1.8 * 0.01 * i;
      const Vec2 a_h(forward * std::cos(w) + in_phase * std::sin(w), sideways * std::sin(0.5 * w));
      cues.update(0.01, std::sin(w), a_h, nullptr);
    }
    return cues.forward_coherence();
  };
  EXPECT_GT(coherence(0.5, 0.2, 0.0), 0.6);  // walking
  EXPECT_LT(coherence(0.0, 0.3, 0.0), 0.3);  // swaying on the spot
  EXPECT_LT(coherence(0.0, 0.0, 0.3), 0.3);  // bobbing, the unit tilted a little
}

TEST(GaitGate, CuesAWalkingTrunkDoesNotSpinOverButMayTurn) {
  const Vec3 sway(0.3, 0.2, 0.0);       // pelvic tilt and roll: ~20 deg/s
  const Vec3 turning(0.3, 0.2, 2.0);    // the same while turning at 115 deg/s about gravity
  const Vec3 tumbling(2.5, -1.5, 0.5);  // a unit turned over by hand
  EXPECT_TRUE(gait_like(1.5, 1.0, &sway));
  EXPECT_TRUE(gait_like(1.5, 1.0, &turning));
  EXPECT_FALSE(gait_like(1.5, 1.0, &tumbling));
}

// A motion at a walking cadence through the step detector, the cues and the gate, as the
// navigator runs them (upright throughout): the vertical and horizontal acceleration and the
// rotation rate in the levelled frame at time t. Returns the steps counted.
struct Motion {
  std::function<double(double)> a_v;
  std::function<Vec2(double)> a_h;
  std::function<Vec3(double)> gyr_level;
};

long count_motion(const Motion& m, double seconds, const GaitGateSettings& gs = {}) {
  StepDetector det{StepSettings{}};
  GaitGate gate(gs);
  GaitGate::Cues cues(gs);
  std::array<GaitGate::Candidate, GaitGate::kMaxHeld> out{};
  long n = 0;
  const double dt = 0.01;
  for (long i = 1; static_cast<double>(i) * dt < seconds; ++i) {
    const double t = static_cast<double>(i) * dt;
    StepEvent ev;
    const bool candidate = det.update(static_cast<int64_t>(t * 1e6), dt, m.a_v(t), &ev);
    const Vec3 g = m.gyr_level(t);
    cues.update(dt, det.filtered(), m.a_h(t), &g);
    if (!candidate) continue;
    GaitGate::Candidate c;
    c.ev = ev;
    c.lead = cues.forward_lead();
    c.lead_mag = cues.forward_lead_magnitude();
    const bool repeat = cues.strides_repeat(ev.period_s);
    cues.on_candidate(ev.period_s);
    const GaitPeriod& gp = det.gait_period();
    n += gate.offer(c, cues.gait_like(), {gp.step_period_s(), gp.correlation(), repeat}, &out);
  }
  return n;
}

// 10 s of brisk walking, then `after`, through detector, cues and gate; the pelvis's sway
// (roll at the stride rate, pitch at the step rate) repeats stride after stride throughout.
// While walking the horizontal acceleration follows the bounce's rate forward.
long brisk_then_motion(const std::function<double(double)>& a_v_after,
                       const std::function<Vec2(double)>& a_h_after, double seconds) {
  Motion m;
  m.a_v = [a_v_after](double t) {
    return t < 10.0 ? 5.0 * std::sin(2.0 * kPi * 1.8 * t) : a_v_after(t - 10.0);
  };
  m.a_h = [a_h_after](double t) {
    return t < 10.0 ? Vec2(1.5 * std::cos(2.0 * kPi * 1.8 * t), 0.4 * std::sin(kPi * 1.8 * t))
                    : a_h_after(t - 10.0);
  };
  m.gyr_level = [](double t) {
    const double d = kDegToRad;
    return Vec3(14.0 * d * std::cos(kPi * 1.8 * t), 8.0 * d * std::sin(2.0 * kPi * 1.8 * t), 0.0);
  };
  return count_motion(m, seconds);
}

TEST(GaitGateWithDetector, AnAsymmetricGaitsStridesRepeat) {
  // A stride is one step of each leg, and their times differ by a few per cent in healthy
  // adults, more with a load or a limp: here the left steps' phase lasts 12 % longer than the
  // right's (0.47 and 0.44 s between the detector's peaks at 2.2 steps/s). The pelvis rolls at
  // the stride rate and pitches at the step rate (45 and 55 deg/s: 6.5 and 4 deg), in the
  // gait's own phase. Its strides repeat at the sum of the last two steps; compared at twice
  // the last one they did not (17 of 26 steps counted), and in a walk the bout was confirmed
  // only when the step-to-step variation evened the two out, with only its last strides' steps.
  constexpr double f = 2.2, asym = 0.06;
  const auto phase = [](double t) {  // the gait phase: contacts at integers
    const double p = f * t;
    return p + 0.5 * asym * (std::cos(kPi * p) - 1.0);
  };
  Motion m;
  m.a_v = [phase](double t) { return 4.0 * std::sin(2.0 * kPi * phase(t)); };
  m.a_h = [phase](double t) {
    return Vec2(1.5 * std::cos(2.0 * kPi * phase(t)), 0.4 * std::sin(kPi * phase(t)));
  };
  m.gyr_level = [phase](double t) {
    const double d = kDegToRad, p = phase(t);
    return Vec3(45.0 * d * std::cos(kPi * p), 55.0 * d * std::sin(2.0 * kPi * p), 0.0);
  };
  const double seconds = 12.0;
  EXPECT_NEAR(static_cast<double>(count_motion(m, seconds)), std::floor(phase(seconds)), 2.0);
}

TEST(GaitGateWithDetector, SwayingOnTheSpotAtACadenceCountsNothing) {
  // After the walk the wearer stands and sways for 25 s: the bounce as steady as a creeping
  // walker's (0.3 m/s^2 at 1.8 Hz, far more short swings in a row than a U-turn takes), the
  // pelvis moving sideways at half that rate, and nowhere forward: the horizontal acceleration
  // has no phase relation with the bounce's rate. No step.
  const auto bob = [](double u) { return 0.3 * std::sin(2.0 * kPi * 1.8 * u); };
  const auto sway = [](double u) { return Vec2(0.0, 0.1 * std::sin(kPi * 1.8 * u)); };
  EXPECT_NEAR(static_cast<double>(brisk_then_motion(bob, sway, 35.0)), 18.0, 1.0);
  // ... also when the sway falters once (a held bout starts over): it went nowhere before.
  const auto faltering = [bob](double u) { return u >= 12.0 && u < 12.5 ? 0.0 : bob(u); };
  EXPECT_NEAR(static_cast<double>(brisk_then_motion(faltering, sway, 35.0)), 18.0, 1.0);
  // The same bounce carried forward (the walker slowing for good): the new gait counts.
  const auto ahead = [](double u) {
    return Vec2(0.1 * std::cos(2.0 * kPi * 1.8 * u), 0.1 * std::sin(kPi * 1.8 * u));
  };
  EXPECT_GE(static_cast<double>(brisk_then_motion(bob, ahead, 35.0)), 18.0 + 45.0 - 12.0);
}

// A slow shuffle (1.1 steps/s, a 0.3 m/s^2 bounce) and a hand moving a unit up and down at the
// same rhythm with the same bounce: what tells them apart is the rotation. The walking pelvis
// rolls at the stride rate (half the step rate) and pitches at the step rate, the same stride
// after stride; the hand turns the unit as it goes, ~25 deg/s (the gentlest hand in BROAD),
// wobbling at rates of its own. Both rotate well within the steady-trunk bound.
Motion shuffle_or_hand(bool hand) {
  constexpr double f = 1.1;
  auto noise = std::make_shared<std::mt19937_64>(5);
  Motion m;
  m.a_v = [noise](double t) {
    std::normal_distribution<double> n(0.0, 0.02);
    return 0.3 * std::cos(2.0 * kPi * f * t) + n(*noise);
  };
  m.a_h = [](double t) {
    return Vec2(0.15 * std::sin(2.0 * kPi * f * t), 0.08 * std::sin(kPi * f * t));
  };
  m.gyr_level = [hand](double t) {
    const double d = kDegToRad;
    if (!hand)
      return Vec3(14.0 * d * std::cos(kPi * f * t), 8.0 * d * std::sin(2.0 * kPi * f * t),
                  20.0 * d * std::sin(kPi * f * t));
    // A wrist's wobble: a few incommensurate rates between 0.3 and 2 Hz.
    return Vec3(
        d * (20.0 * std::sin(2.0 * kPi * 0.43 * t) + 12.0 * std::sin(2.0 * kPi * 1.37 * t)),
        d * (18.0 * std::sin(2.0 * kPi * 0.71 * t + 1.0) + 10.0 * std::sin(2.0 * kPi * 1.91 * t)),
        d * 15.0 * std::sin(2.0 * kPi * 0.29 * t));
  };
  return m;
}

TEST(GaitGate, CuesThePelvisRepeatsItsTiltStrideAfterStride) {
  const double seconds = 60.0;
  const long shuffle = count_motion(shuffle_or_hand(false), seconds);
  const long hand = count_motion(shuffle_or_hand(true), seconds);
  std::printf("1.1 steps/s for %.0f s: slow shuffle %ld steps, hand-moved unit %ld\n", seconds,
              shuffle, hand);
  EXPECT_NEAR(static_cast<double>(shuffle), 1.1 * seconds, 3.0);
  EXPECT_EQ(hand, 0);
  // The hand's rotation is no faster than a walking trunk's: it is its not repeating that counts.
  GaitGateSettings no_stride_cue;
  no_stride_cue.max_aperiodic_tilt_rps = 1e9;
  EXPECT_GT(count_motion(shuffle_or_hand(true), seconds, no_stride_cue), 30);
}

// Setting off after a standstill at a brisk 1.8 steps/s: the pelvis rolls by ~3 deg per stride
// and pitches by ~1.5 deg per step (~20 deg/s each). The first two strides cannot repeat the
// stillness before them, yet they are steps: they are held and count once the third stride
// repeats the second.
TEST(GaitGate, CuesAWalkFromAStandstillCountsItsFirstSteps) {
  constexpr double f = 1.8, still_s = 5.0, seconds = 25.0;
  auto walking = [](double t) { return t >= still_s ? 1.0 : 0.0; };
  Motion m;
  m.a_v = [&](double t) { return walking(t) * 2.0 * std::cos(2.0 * kPi * f * (t - still_s)); };
  m.a_h = [&](double t) -> Vec2 {
    const double x = t - still_s;
    return walking(t) * Vec2(0.8 * std::sin(2.0 * kPi * f * x), 0.2 * std::sin(kPi * f * x));
  };
  m.gyr_level = [&](double t) -> Vec3 {
    const double x = t - still_s;
    return walking(t) * kDegToRad *
           Vec3(20.0 * std::cos(kPi * f * x), 17.0 * std::sin(2.0 * kPi * f * x),
                25.0 * std::sin(kPi * f * x));
  };
  // One step short at most: the walk's last step is recognised after the recording ends.
  EXPECT_NEAR(static_cast<double>(count_motion(m, seconds)), f * (seconds - still_s), 1.5);
}

// A hand's wobble (incommensurate tilt rates, rad/s) for `samples` of 10 ms, the vertical
// acceleration bouncing at bounce_hz.
void feed_wobble(GaitGate::Cues& cues, int samples, double bounce_hz) {
  for (int i = 0; i < samples; ++i) {
    const double t = 0.01 * i;
    const Vec3 wobble(0.5 * std::sin(2.0 * kPi * 0.43 * t), 0.4 * std::sin(2.0 * kPi * 1.37 * t),
                      0.0);
    cues.update(0.01, std::cos(2.0 * kPi * bounce_hz * t), Vec2::Zero(), &wobble);
  }
}

TEST(GaitGate, CuesStrideRepetitionHasNoOpinionWithoutAGyroOrAnInterval) {
  GaitGateSettings s;
  GaitGate::Cues cues(s);
  feed_wobble(cues, 600, 1.8);
  EXPECT_GT(cues.aperiodic_tilt_rps(0.55), s.max_aperiodic_tilt_rps);
  EXPECT_LT(cues.aperiodic_tilt_rps(0.0), 0.0);  // the first candidate of a bout: no interval
  EXPECT_LT(cues.aperiodic_tilt_rps(3.0), 0.0);  // not a walking cadence
  GaitGate::Cues acc_only(s);
  for (int i = 0; i < 600; ++i) acc_only.update(0.01, std::cos(0.11 * i), Vec2::Zero(), nullptr);
  EXPECT_LT(acc_only.aperiodic_tilt_rps(0.55), 0.0);
}

// Two strides of the slowest cadence fit in the cue's ring (a static_assert ties the ring to
// kSlowestStepS). A max_interval_s raised beyond it must not compare a stride with samples the
// ring has already overwritten: the cue has no opinion there, as for any cadence it cannot see.
TEST(GaitGate, CuesStrideRepetitionHasNoOpinionBeyondTheRing) {
  GaitGateSettings s;
  s.max_interval_s = 6.0;
  GaitGate::Cues cues(s);
  feed_wobble(cues, 4000, 0.2);
  EXPECT_GT(cues.aperiodic_tilt_rps(1.2), s.max_aperiodic_tilt_rps);  // within the ring: a verdict
  EXPECT_LT(cues.aperiodic_tilt_rps(5.5), 0.0);  // 2 x 2 x 5.5 s of ring: more than it holds
}

// After a gap in the input the stride comparison and the forward lead start over: a stride is
// not compared with one before the gap, a swing not summed across it (the navigator's gap).
TEST(GaitGate, CuesAGapStartsTheStridesAndTheForwardLeadOver) {
  GaitGateSettings s;
  GaitGate::Cues cues(s);
  feed_wobble(cues, 600, 1.8);
  const Vec3 no_tilt = Vec3::Zero();
  cues.update(0.01, 0.5, Vec2(1.0, 0.0), &no_tilt);
  ASSERT_GT(cues.forward_lead_magnitude(), 0.0);
  ASSERT_GE(cues.aperiodic_tilt_rps(0.55), 0.0);
  cues.reset();
  EXPECT_EQ(cues.forward_lead_magnitude(), 0.0);
  cues.update(0.01, 2.0, Vec2(1.0, 0.0), &no_tilt);  // the bounce moved in the gap: no swing
  EXPECT_EQ(cues.forward_lead_magnitude(), 0.0);
  feed_wobble(cues, 110, 1.8);  // one stride at 0.55 s a step
  EXPECT_LT(cues.aperiodic_tilt_rps(0.55), 0.0);
  feed_wobble(cues, 110, 1.8);  // two
  EXPECT_GE(cues.aperiodic_tilt_rps(0.55), 0.0);
}

TEST(GaitGate, PostureIsTheWalkingLeanNotTheSensorAxis) {
  GaitGateSettings s;
  GaitGate::Posture p(s);
  // Worn tilted 40 deg: upright is where the unit's "up" was while walking.
  const Vec3 walk_up(std::sin(40.0 * kDegToRad), 0.0, std::cos(40.0 * kDegToRad));
  p.set(walk_up);
  EXPECT_TRUE(p.upright(walk_up));
  const Vec3 bent(std::sin(80.0 * kDegToRad), 0.0, std::cos(80.0 * kDegToRad));  // bent 40 deg more
  EXPECT_FALSE(p.upright(bent));
  const Vec3 a_little(std::sin(50.0 * kDegToRad), 0.0, std::cos(50.0 * kDegToRad));
  EXPECT_TRUE(p.upright(a_little));
}

// Waist accelerations of an inverted-pendulum gait at step frequency f walking along `dir_rad`
// in the levelled body frame: vertical a_v = A cos(2 pi f t); forward a_f = B d(cos)/dt scaled
// (it decelerates while a_v falls to its mid-stance minimum); lateral sway at f/2; noise.
struct GaitSample {
  Vec2 a_h;
  double a_v;
};
GaitSample gait(double t, double f, double dir_rad, std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 0.05);
  const double w = 2.0 * kPi * f;
  const double a_v = 1.5 * std::cos(w * t);
  const double fwd = -0.8 * std::sin(w * t);
  const double lat = 0.6 * std::sin(0.5 * w * t);
  const Vec2 e_f(std::cos(dir_rad), std::sin(dir_rad)), e_l(-std::sin(dir_rad), std::cos(dir_rad));
  return {fwd * e_f + lat * e_l + Vec2(n(rng), n(rng)), a_v + n(rng)};
}

double estimate_mount(double dir_deg, int steps, double f = 1.8) {
  MountEstimator m{MountSettings{}};
  std::mt19937_64 rng(7);
  const double dt = 0.01;
  double y1 = 0.0, y2 = 0.0;  // the step detector's low-pass of a_v
  const double a = 1.0 - std::exp(-2.0 * kPi * 4.0 * dt);
  double next_step = 1.0 / f;
  for (double t = 0.0; t < steps / f; t += dt) {
    const GaitSample s = gait(t, f, dir_deg * kDegToRad, rng);
    y1 += a * (s.a_v - y1);
    y2 += a * (y1 - y2);
    m.update(dt, s.a_h, y2, true);
    if (t >= next_step) {
      m.on_step();
      next_step += 1.0 / f;
    }
  }
  return m.locked() ? m.yaw_offset_rad() * kRadToDeg : std::nan("");
}

TEST(MountEstimator, FindsTheWalkingDirectionInAnyMountingWithinTwentyFiveSteps) {
  for (double dir : {0.0, 25.0, -70.0, 120.0, 180.0}) {
    const double est = estimate_mount(dir, 25);
    ASSERT_TRUE(std::isfinite(est)) << dir;
    EXPECT_NEAR(wrap_pi((est - dir) * kDegToRad) * kRadToDeg, 0.0, 3.0) << dir;
  }
}

TEST(MountEstimator, SaysNothingBeforeItHasSeenEnoughSteps) {
  EXPECT_TRUE(std::isnan(estimate_mount(40.0, 10)));
}

// The rises a detector reports on a_v sampled at 100 Hz (the known ones, m).
std::vector<double> known_rises(const std::function<double(double)>& a_v, double seconds) {
  StepDetector d{StepSettings{}};
  std::vector<double> out;
  for (long i = 0; static_cast<double>(i) * 0.01 < seconds; ++i) {
    const double t = 0.01 * static_cast<double>(i);
    StepEvent ev;
    if (d.update(static_cast<int64_t>(std::llround(t * 1e6)), 0.01, a_v(t), &ev) && ev.rise_known)
      out.push_back(ev.rise_m);
  }
  return out;
}

TEST(StepDetector, ABiasCancelsBetweenASlowWalkersSteps) {
  // Creeping at 1.6 s a step, the vertical read 0.2 m/s^2 high (an uncalibrated unit: 20 mg
  // zero-g offset): between steps the trapezoid cancels it (-0.01 m); without it each step
  // reads b T^2 / 2 = +0.25 m. (The first rise after the standstill is the after-pause rule's,
  // which does not cancel it: -0.26 m, left out here.)
  const auto creep = [](double t) {
    return 0.2 + (t < 3.0 ? 0.0 : -1.0 * std::cos(2.0 * kPi * (t - 3.0) / 1.6));
  };
  const std::vector<double> rises = known_rises(creep, 3.0 + 12.0 * 1.6);
  ASSERT_GE(rises.size(), 10U);
  for (std::size_t i = 1; i < rises.size(); ++i) EXPECT_LT(std::abs(rises[i]), 0.05) << i;
}

TEST(StepDetector, AFlightClimbedSteadilyReadsLevel) {
  // Up a flight at 1.8 Hz, 0.18 m a step (or 0.36, two at a time), the pelvis's vertical speed
  // (R/T)(1 - cos): at rest once a step. The acceleration peaks where the speed is its mean,
  // and the rise between peaks is only the part of the motion away from that speed: a flight's
  // steady climb reads level, whatever the stairs' rise (the level tells rest-to-rest rises).
  for (const double rise : {0.18, 0.36}) {
    const double w = 2.0 * kPi * 1.8;
    const auto flight = [&](double t) {
      return t < 2.0 ? 0.0 : rise * 1.8 * w * std::sin(w * (t - 2.0));
    };
    const std::vector<double> rises = known_rises(flight, 10.0);
    ASSERT_GE(rises.size(), 10U);
    for (const double r : rises) EXPECT_LT(std::abs(r), 0.05) << rise;
  }
}

// A creeper (1.6 s a step) sets off from a standstill on a unit whose vertical reads 0.2 m/s^2
// high: the first rise after the pause takes the pelvis at rest only at the later peak, where
// the bias does not cancel; less its long-run mean it reads level, and every step counts (with
// the bias left in: -0.26 m, beyond max_step_rise_m, 18 of 20).
TEST(GaitGateWithDetector, ASlowWalkerOnAnUncalibratedUnitCountsFromItsFirstStep) {
  const auto creep = [](double t) {
    return 0.2 + (t < 3.0 ? 0.0 : -1.0 * std::cos(2.0 * kPi * (t - 3.0) / 1.6));
  };
  GaitGateSettings any_rise;
  any_rise.max_step_rise_m = 1e9;
  const double seconds = 3.0 + 20.0 * 1.6 + 0.2;
  ASSERT_EQ(gated_steps(creep, seconds, any_rise), 20);
  EXPECT_EQ(gated_steps(creep, seconds), 20);
}

}  // namespace
}  // namespace hips::estimation
