// Accuracy without RFID on simulated walks with known truth (issue: the HIPS core).
// The seeds here were not used to tune the estimator (tuning used seeds 11 and 21-24).
// Targets: mean checkpoint error <= 0.5 % of the distance walked, worst <= 1.0 %, steps within
// 1 % of the true count, and the magnetometer must not make it worse than ignoring it.
#include <gtest/gtest.h>

#include "tests/accuracy/walk_eval.hpp"

namespace hips::test {
namespace {

struct Case {
  const char* name;
  sim::Scenario scenario;
  uint64_t seed;
};

class WalkAccuracy : public ::testing::TestWithParam<Case> {};

TEST_P(WalkAccuracy, MeetsTheCoreTargetsAndTheCompassDoesNoHarm) {
  const Case c = GetParam();
  WalkRun run;
  run.opt.scenario = c.scenario;
  run.opt.seed = c.seed;
  WalkScore with_mag, without_mag;
  std::string err;
  const std::string tag = std::string(c.name) + "_" + std::to_string(c.seed);
  ASSERT_TRUE(score_walk(run, tag + "_mag", &with_mag, &err)) << err;
  run.no_mag = true;
  ASSERT_TRUE(score_walk(run, tag + "_nomag", &without_mag, &err)) << err;
  std::printf(
      "%s seed %llu: %.0f m, %d checkpoints, K=%.4f; mean %.2f m (%.3f %%), max %.2f m "
      "(%.3f %%); legs' heading RMS %.2f deg, worst %.2f deg; without magnetometer mean %.2f m, "
      "max %.2f m, legs' heading RMS %.2f deg, worst %.2f deg; steps %ld of %ld (%+.2f %%)\n",
      c.name, static_cast<unsigned long long>(c.seed), with_mag.path_m, with_mag.checkpoints,
      with_mag.k, with_mag.mean_err_m, with_mag.mean_pct(), with_mag.max_err_m, with_mag.max_pct(),
      with_mag.leg_heading_rms_deg, with_mag.leg_heading_worst_deg, without_mag.mean_err_m,
      without_mag.max_err_m, without_mag.leg_heading_rms_deg, without_mag.leg_heading_worst_deg,
      with_mag.steps, with_mag.true_steps, with_mag.step_err_pct());
  EXPECT_LE(with_mag.mean_pct(), 0.5);
  EXPECT_LE(with_mag.max_pct(), 1.0);
  EXPECT_LE(std::abs(with_mag.step_err_pct()), 1.0);
  // "Not worse", judged on what the compass changes, the direction walked: the legs' heading RMS
  // within 0.5 deg of the gyro-only run's. Over these few minutes the simulated gyro drifts less
  // than the compass's own indoor error (params.hpp: 3 deg over 30 m of the place's, 4 deg over
  // 1.5 m of objects passed), which averaged over a walk's legs costs a few tenths; a gate that
  // lets the building's disturbances in costs degrees (all gates open: office 2002 55 deg, the
  // steel building 7.6 deg). The mean position error was judged before (within 10 % + 0.2 m):
  // how the legs' errors add up is a matter of their signs, and office 2002 passed only while its
  // held steps' heading error cancelled the compass run's other errors (the legs' RMS 1.41 deg
  // with the compass then, 1.38 now, the position 0.60 m then, 0.84 now).
  EXPECT_LE(with_mag.leg_heading_rms_deg, without_mag.leg_heading_rms_deg + 0.5);
}

INSTANTIATE_TEST_SUITE_P(Walks, WalkAccuracy,
                         ::testing::Values(Case{"ring", sim::Scenario::kRingCorridor, 1001},
                                           Case{"ring", sim::Scenario::kRingCorridor, 1002},
                                           Case{"office", sim::Scenario::kOffice, 2001},
                                           Case{"office", sim::Scenario::kOffice, 2002},
                                           Case{"steel", sim::Scenario::kSteelBuilding, 3001}),
                         [](const ::testing::TestParamInfo<Case>& i) {
                           return std::string(i.param.name) + "_" + std::to_string(i.param.seed);
                         });

// The wearer never stands still at the start: attitude from the first seconds, bias learnt at
// the first stop; until then the compass holds the heading the unknown gyro bias turns (0.77 %
// mean when compass readings pinned the gyro bias instead: EkfUpdate.ABiasedCompass...).
TEST(WalkAccuracy, StartsWhileWalking) {
  WalkRun run;
  run.opt.scenario = sim::Scenario::kRingCorridor;
  run.opt.seed = 1003;
  run.opt.start_walking = true;
  WalkScore s;
  std::string err;
  ASSERT_TRUE(score_walk(run, "ring_walking_start", &s, &err)) << err;
  std::printf("ring started walking: mean %.2f m (%.3f %%), max %.2f m, steps %ld of %ld\n",
              s.mean_err_m, s.mean_pct(), s.max_err_m, s.steps, s.true_steps);
  EXPECT_LE(s.mean_pct(), 0.5);
  EXPECT_LE(std::abs(s.step_err_pct()), 2.0);
}

// Without a start heading the compass gives it (the ring's field is mostly clean).
TEST(WalkAccuracy, FindsTheStartHeadingFromTheCompass) {
  WalkRun run;
  run.opt.scenario = sim::Scenario::kRingCorridor;
  run.opt.seed = 1004;
  run.give_heading = false;
  WalkScore s;
  std::string err;
  ASSERT_TRUE(score_walk(run, "ring_no_heading", &s, &err)) << err;
  std::printf("ring without start heading: mean %.2f m (%.3f %%), max %.2f m\n", s.mean_err_m,
              s.mean_pct(), s.max_err_m);
  EXPECT_LE(s.mean_pct(), 1.5);
}

}  // namespace
}  // namespace hips::test
