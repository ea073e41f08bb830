// RFID corrections on simulated walks (issue: RFID). The design's Table 1 deployments on the ring
// corridor (tags on the corridor walls, lobes facing into it) and tags at the crossings of a
// magnetically disturbed 1 km building. Seeds not used for tuning.
#include <gtest/gtest.h>

#include "tests/accuracy/walk_eval.hpp"

namespace hips::test {
namespace {

struct TagCase {
  const char* name;
  sim::Scenario scenario;
  sim::TagSet tags;
  uint64_t seed;
  double worst_m;  ///< the issue's bound on the worst checkpoint error
};

class RfidAccuracy : public ::testing::TestWithParam<TagCase> {};

TEST_P(RfidAccuracy, WorstCheckpointWithinBound) {
  const TagCase c = GetParam();
  WalkRun run;
  run.opt.scenario = c.scenario;
  run.opt.seed = c.seed;
  run.opt.tags = c.tags;
  run.use_tags = true;
  WalkScore s;
  std::string err;
  ASSERT_TRUE(score_walk(run, std::string("tags_") + c.name, &s, &err)) << err;
  std::printf("%s seed %llu: %.0f m, %ld corrections, mean %.2f m, worst %.2f m (bound %.1f)\n",
              c.name, static_cast<unsigned long long>(c.seed), s.path_m, s.corrections,
              s.mean_err_m, s.max_err_m, c.worst_m);
  EXPECT_GT(s.corrections, 0);
  EXPECT_LE(s.max_err_m, c.worst_m);
}

INSTANTIATE_TEST_SUITE_P(
    Deployments, RfidAccuracy,
    ::testing::Values(
        TagCase{"ring_all", sim::Scenario::kRingCorridor, sim::TagSet::kAll, 5001, 1.5},
        TagCase{"ring_all_but_one", sim::Scenario::kRingCorridor, sim::TagSet::kAllButOne, 5002,
                1.5},
        TagCase{"ring_corners", sim::Scenario::kRingCorridor, sim::TagSet::kCorners, 5003, 2.0},
        TagCase{"ring_corridor", sim::Scenario::kRingCorridor, sim::TagSet::kCorridor, 5004, 2.5},
        TagCase{"steel_corners", sim::Scenario::kSteelBuilding, sim::TagSet::kCorners, 5005, 3.0}),
    [](const ::testing::TestParamInfo<TagCase>& i) { return std::string(i.param.name); });

}  // namespace
}  // namespace hips::test
