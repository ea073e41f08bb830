// Accuracy on a simulated mission: four laps of a 60 m x 20 m ring corridor (640 m), with a
// heading bias that drifts and steps 5 % too long. Compares dead reckoning alone, position
// corrections alone, and position plus heading corrections. Figures are recorded as test
// properties (ctest --output-on-failure or --gtest_output=xml shows them).
#include <gtest/gtest.h>

#include <cmath>

#include "tests/rfid/rfid_sim.hpp"
#include "tests/rfid/rfid_test_util.hpp"

namespace hips::rfid {
namespace {

using test::Leg;
using test::make_map;
using test::SimConfig;
using test::simulate;
using test::tag_with_centre;

struct Errors {
  double mean = 0.0;
  double max = 0.0;
  double end = 0.0;
};

Errors errors_of(const test::SimResult& r) {
  Errors e;
  for (const auto& t : r.ticks) {
    const double d = (t.est - t.truth).norm();
    e.mean += d;
    e.max = std::max(e.max, d);
  }
  e.mean /= static_cast<double>(r.ticks.size());
  e.end = (r.ticks.back().est - r.ticks.back().truth).norm();
  return e;
}

TEST(RfidAccuracy, RingCorridorMission) {
  // Wall tags (range 2.5 m, lobe radius 1.25 m) 3 m after each corner and mid-side; lobe
  // centres 0.2 m off the walking line.
  const TagMap map = make_map({tag_with_centre("A1", Vec2(3, 0.2), -90, 2.5),
                               tag_with_centre("A2", Vec2(30, -0.2), 90, 2.5),
                               tag_with_centre("A3", Vec2(60.2, 3), 180, 2.5),
                               tag_with_centre("A4", Vec2(59.8, 10), 0, 2.5),
                               tag_with_centre("A5", Vec2(57, 20.2), -90, 2.5),
                               tag_with_centre("A6", Vec2(30, 19.8), 90, 2.5),
                               tag_with_centre("A7", Vec2(-0.2, 17), 0, 2.5),
                               tag_with_centre("A8", Vec2(0.2, 10), 180, 2.5)});
  SimConfig base;
  for (int lap = 0; lap < 4; ++lap) {
    base.legs.push_back(Leg{0.0, 60.0});
    base.legs.push_back(Leg{kPi / 2, 20.0});
    base.legs.push_back(Leg{kPi, 60.0});
    base.legs.push_back(Leg{-kPi / 2, 20.0});
  }
  base.speed_mps = 1.2;
  base.step_scale = 1.05;
  base.heading_bias_rad = 4.0 * kDegToRad;
  base.heading_drift_rad_per_s = 0.01 * kDegToRad;  // +5.3 deg over the 533 s mission
  base.yaw_q_rad2_per_s = std::pow(0.05 * kDegToRad, 2);

  double sum_dr = 0, sum_pos = 0, sum_head = 0;
  double max_pos = 0, max_head = 0;
  const unsigned kSeeds = 5;
  for (unsigned seed = 1; seed <= kSeeds; ++seed) {
    base.seed = seed;
    const TagMap empty = make_map({make_tag("FFFF", 1e4, 1e4, test::kOmni, 1.0)});
    RfidCorrector dr_only(empty);
    const Errors dr = errors_of(simulate(base, empty, dr_only));

    SimConfig pos_cfg = base;
    pos_cfg.apply_heading_fixes = false;
    RfidCorrector pos(map);
    const Errors ep = errors_of(simulate(pos_cfg, map, pos));

    RfidCorrector head(map);
    const auto rh = simulate(base, map, head);
    const Errors eh = errors_of(rh);

    // (On a closed ring the step-scale error cancels every lap, so dead reckoning alone is
    // not as bad as on an open walk.)
    EXPECT_LT(ep.mean, 0.7 * dr.mean) << "seed " << seed;
    EXPECT_LT(eh.mean, 0.7 * ep.mean) << "seed " << seed;
    EXPECT_LT(eh.max, ep.max) << "seed " << seed;
    EXPECT_GT(head.stats().heading_fixes, 10u);
    EXPECT_EQ(head.stats().rejected_far, 0u);
    // Every lap passes 8 tags: 32 passes, each corrected once.
    EXPECT_EQ(head.stats().fixes, 32u) << "seed " << seed;
    sum_dr += dr.mean;
    sum_pos += ep.mean;
    sum_head += eh.mean;
    max_pos = std::max(max_pos, ep.max);
    max_head = std::max(max_head, eh.max);
  }
  RecordProperty("mean_error_dead_reckoning_m", std::to_string(sum_dr / kSeeds));
  RecordProperty("mean_error_position_fixes_m", std::to_string(sum_pos / kSeeds));
  RecordProperty("mean_error_position_and_heading_m", std::to_string(sum_head / kSeeds));
  RecordProperty("max_error_position_fixes_m", std::to_string(max_pos));
  RecordProperty("max_error_position_and_heading_m", std::to_string(max_head));
}

}  // namespace
}  // namespace hips::rfid
