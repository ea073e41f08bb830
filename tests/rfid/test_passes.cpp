// Pass handling, heading fixes and trust: simulated walks past tags.
#include <gtest/gtest.h>

#include <cmath>

#include "tests/rfid/rfid_sim.hpp"
#include "tests/rfid/rfid_test_util.hpp"

namespace hips::rfid {
namespace {

using test::diag2;
using test::Leg;
using test::make_map;
using test::read_of;
using test::SimConfig;
using test::simulate;
using test::tag_with_centre;

constexpr int64_t kS = 1'000'000;

// GIVEN a straight 60 m corridor walk at 1.4 m/s past three wall tags (lobe centres on the
// path, radius 1.5 m) read at 5 Hz with 70 % probability, and a navigator whose steps are 15 %
// too long; WHEN it walks; THEN each pass corrects exactly once, and the correction lands near
// the true position (the distance walked since the pass time is kept), not back at the tag.
TEST(Passes, StraightWalkCorrectsOncePerPassWithoutPullingBack) {
  const TagMap map = make_map({tag_with_centre("0A", Vec2(15, 0), -90, 3.0),
                               tag_with_centre("0B", Vec2(30, 0), -90, 3.0),
                               tag_with_centre("0C", Vec2(45, 0), -90, 3.0)});
  double worst = 0.0;
  for (unsigned seed = 1; seed <= 20; ++seed) {
    SimConfig cfg;
    cfg.legs = {Leg{0.0, 60.0}};
    cfg.step_scale = 1.15;
    cfg.seed = seed;
    RfidCorrector rc(map);
    const auto res = simulate(cfg, map, rc);
    ASSERT_EQ(res.events.size(), 3u) << "seed " << seed;
    EXPECT_EQ(rc.stats().fixes, 3u);
    EXPECT_EQ(rc.stats().passes, 3u) << "seed " << seed;
    for (std::size_t i = 0; i < 3; ++i) {
      const CorrectionEvent& e = res.events[i];
      const Tag& tag = map.tag(static_cast<std::size_t>(e.tags[0]));
      EXPECT_EQ(e.n_tags, 1);
      EXPECT_EQ(e.strategy, 1) << "seed " << seed;
      EXPECT_NEAR(tag.lobe_centre.x(), 15.0 * static_cast<double>(i + 1), 1e-9);
      // Applied about 2 s after the pass time: the wearer is ~3 m past the tag.
      const double walked = 1.4 * static_cast<double>(e.t_us - e.t_pass_us) * 1e-6;
      EXPECT_GT(walked, 2.0);
      EXPECT_GT(e.after.x(), tag.lobe_centre.x() + 0.7 * walked) << "seed " << seed;
      const double err = (e.after - res.truth_at_event[i]).norm();
      EXPECT_LT(err, 1.0) << "seed " << seed << " pass " << i;
      // Pulling back to the tag would have left an error of the whole distance walked.
      EXPECT_LT(err, 0.5 * walked);
      worst = std::max(worst, err);
    }
  }
  RecordProperty("worst_error_after_fix_m", std::to_string(worst));
}

// GIVEN a 100 m straight walk at heading 30 deg with a 6 deg heading bias and tags every
// 20 m whose lobe centres sit 0.3 m left or right of the path; WHEN the navigator adds each
// HeadingFix to its heading; THEN the first fix measures the bias within 2 deg and the residual
// bias at the end is under 1.5 deg, and the end position is better than without heading fixes.
TEST(Heading, ConstantHeadingErrorIsRecovered) {
  const double h = 30.0 * kDegToRad;
  const Vec2 dir(std::cos(h), std::sin(h));
  const Vec2 left(-dir.y(), dir.x());
  std::vector<Tag> tags;
  const char* names[] = {"10", "11", "12", "13", "14"};
  for (int i = 0; i < 5; ++i) {
    const double side = (i % 2 == 0) ? 1.0 : -1.0;
    const Vec2 c = (10.0 + 20.0 * i) * dir + 0.3 * side * left;
    // Mounted on the wall on that side, facing the path.
    const double facing = std::atan2(-side * left.y(), -side * left.x()) * kRadToDeg;
    tags.push_back(tag_with_centre(names[i], c, facing, 3.0));
  }
  const TagMap map = make_map(tags);
  double worst_first = 0.0;
  double worst_final = 0.0;
  for (unsigned seed = 1; seed <= 10; ++seed) {
    SimConfig cfg;
    cfg.legs = {Leg{h, 105.0}};
    cfg.heading_bias_rad = 6.0 * kDegToRad;
    cfg.seed = seed;
    cfg.tail_s = 0.0;
    RfidCorrector rc(map);
    const auto res = simulate(cfg, map, rc);
    ASSERT_GE(res.heading_fixes.size(), 3u) << "seed " << seed;
    const HeadingFix& f = res.heading_fixes[0];
    EXPECT_NEAR(f.delta_rad, -6.0 * kDegToRad, 2.0 * kDegToRad) << "seed " << seed;
    EXPECT_NEAR(f.baseline_m, 20.0, 1.0);
    // The stated variance covers the error seen: 3 sigma.
    EXPECT_LT(std::abs(f.delta_rad + 6.0 * kDegToRad), 3.0 * std::sqrt(f.var_rad2));
    EXPECT_LT(std::sqrt(f.var_rad2), 8.0 * kDegToRad);
    EXPECT_LT(std::abs(res.final_bias_rad), 1.5 * kDegToRad) << "seed " << seed;
    worst_first = std::max(worst_first, std::abs(f.delta_rad + 6.0 * kDegToRad));
    worst_final = std::max(worst_final, std::abs(res.final_bias_rad));

    SimConfig off = cfg;
    off.apply_heading_fixes = false;
    RfidCorrector rc2(map);
    const auto res2 = simulate(off, map, rc2);
    const auto& a = res.ticks.back();
    const auto& b = res2.ticks.back();
    EXPECT_LT((a.est - a.truth).norm(), (b.est - b.truth).norm()) << "seed " << seed;
  }
  RecordProperty("worst_first_fix_error_deg", std::to_string(worst_first * kRadToDeg));
  RecordProperty("worst_final_bias_deg", std::to_string(worst_final * kRadToDeg));
}

// GIVEN fixes joined by an L-shaped walk (chord / path 0.71) or by a short stretch; THEN no
// heading fix is made.
TEST(Heading, CurvedOrShortStretchesGiveNoFix) {
  {
    const TagMap map = make_map(
        {make_tag("20", 1.0, 0.0, test::kOmni, 1.0), make_tag("21", 10.0, 7.0, test::kOmni, 1.0)});
    SimConfig cfg;
    cfg.legs = {Leg{0.0, 10.0}, Leg{kPi / 2, 10.0}};
    cfg.heading_bias_rad = 5.0 * kDegToRad;
    RfidCorrector rc(map);
    const auto res = simulate(cfg, map, rc);
    EXPECT_EQ(rc.stats().fixes, 2u);
    EXPECT_EQ(rc.stats().heading_fixes, 0u);
    EXPECT_EQ(rc.stats().heading_skipped, 1u);
    EXPECT_TRUE(res.heading_fixes.empty());
  }
  {
    const TagMap map = make_map(
        {make_tag("20", 1.0, 0.0, test::kOmni, 1.0), make_tag("21", 5.0, 0.0, test::kOmni, 1.0)});
    SimConfig cfg;
    cfg.legs = {Leg{0.0, 8.0}};
    RfidCorrector rc(map);
    simulate(cfg, map, rc);
    EXPECT_EQ(rc.stats().fixes, 2u);
    EXPECT_EQ(rc.stats().heading_fixes, 0u);
  }
}

class Trust : public ::testing::Test {
 protected:
  TagMap map_ = make_map(
      {make_tag("A0", 0, 0, test::kOmni, 2.0), make_tag("B0", 25, 0, test::kOmni, 2.0),
       make_tag("C0", 1.5, 0, test::kOmni, 2.0), make_tag("F0", 100, 0, test::kOmni, 2.0)});
  RfidOutput out_;

  // A first fix at A (reads over 1..2 s, closed at 3.1 s).
  void fix_at_a(RfidCorrector& rc, PositionState& s) {
    rc.on_position(0, s);
    for (int64_t t = kS; t <= 2 * kS; t += 200'000) rc.on_read(read_of("A0", t), s, &out_);
    ASSERT_EQ(rc.on_time(3 * kS + 100'000, s, &out_), 1);
  }
};

TEST_F(Trust, UnknownEpcNeverMovesTheEstimateAndIsCounted) {
  RfidCorrector rc(map_);
  PositionState s{Vec2(3, 4), diag2(25, 25)};
  rc.on_position(0, s);
  for (int64_t t = kS; t <= 3 * kS; t += 200'000) {
    EXPECT_EQ(rc.on_read(read_of("E2000000DEADBEEF", t), s, &out_), 0);
  }
  EXPECT_EQ(rc.on_time(10 * kS, s, &out_), 0);
  EXPECT_EQ(s.p, Vec2(3, 4));
  EXPECT_EQ(s.P, diag2(25, 25));
  EXPECT_EQ(rc.stats().reads, 11u);
  EXPECT_EQ(rc.stats().unknown_epc, 11u);
  EXPECT_EQ(rc.stats().fixes, 0u);
  ASSERT_EQ(rc.n_unknown_epcs(), 1);
  EXPECT_EQ(rc.unknown_epc(0).epc.view(), "E2000000DEADBEEF");
  EXPECT_EQ(rc.unknown_epc(0).count, 11u);
  EXPECT_EQ(rc.n_rejects(), 0);  // unknown EPCs have their own table, not the rejection log
}

TEST_F(Trust, ImpossibleReadIsRejectedWithItsEpc) {
  RfidCorrector rc(map_);
  PositionState s{Vec2(0.5, 0), diag2(1, 1)};
  fix_at_a(rc, s);
  const Vec2 p = s.p;
  // 100 m from the fix 2.5 s after it: the bound is 2.5 * 2.5 + 1 + 1 + 2 + 2 = 12.25 m.
  for (int64_t t = 4 * kS; t <= 5 * kS; t += 200'000) rc.on_read(read_of("F0", t), s, &out_);
  EXPECT_EQ(rc.on_time(7 * kS, s, &out_), 0);
  EXPECT_EQ(s.p, p);
  EXPECT_EQ(rc.stats().rejected_far, 6u);
  EXPECT_EQ(rc.tag_stats(static_cast<std::size_t>(map_.index_of(read_of("F0", 0).epc))).rejected,
            6u);
  const RejectRecord& r = rc.reject(rc.n_rejects() - 1);
  EXPECT_EQ(r.epc.view(), "F0");
  EXPECT_EQ(r.reason, RejectReason::kTooFarFromFix);
  EXPECT_GT(r.excess_m, 80.0);
  EXPECT_STREQ(to_string(r.reason), "too-far-from-last-fix");
  // 60 s later the same tag is reachable (150 m at 2.5 m/s): accepted and corrects.
  for (int64_t t = 62 * kS; t <= 63 * kS; t += 200'000) rc.on_read(read_of("F0", t), s, &out_);
  EXPECT_EQ(rc.on_time(65 * kS, s, &out_), 1);
  EXPECT_NEAR((s.p - Vec2(100, 0)).norm(), 0.0, 1e-9);
}

TEST_F(Trust, PlainDriftOfTenMetresIsStillCorrected) {
  RfidCorrector rc(map_);
  PositionState s{Vec2(0.5, 0), diag2(1, 1)};
  fix_at_a(rc, s);
  // The wearer walks 25 m east in 20 s; dead reckoning drifts 10 m north on the way.
  const Vec2 start = s.p;
  for (int k = 1; k <= 40; ++k) {
    const int64_t t = 3 * kS + k * 500'000;
    s.p = start + (k / 40.0) * Vec2(25.0, 10.0);
    s.P += 0.05 * Mat2::Identity();
    rc.on_position(t, s);
    rc.on_time(t, s, &out_);
  }
  for (int64_t t = 23 * kS; t <= 24 * kS; t += 200'000) rc.on_read(read_of("B0", t), s, &out_);
  ASSERT_EQ(rc.on_time(25 * kS + 100'000, s, &out_), 1);
  EXPECT_EQ(out_.events[0].strategy, 1);
  EXPECT_EQ(rc.stats().rejected_far, 0u);
  EXPECT_NEAR((out_.events[0].pass_before - (start + Vec2(25.0, 10.0))).norm(), 0.0, 1e-9);
  EXPECT_NEAR((s.p - Vec2(25, 0)).norm(), 0.0, 1e-9);  // the wearer stopped at the last step
}

TEST_F(Trust, TagsReadTogetherWhoseLobesCannotBothHoldTheWearerAreDropped) {
  {
    RfidCorrector rc(map_);
    PositionState s{Vec2(50, 0), diag2(100, 100)};
    rc.on_position(0, s);
    for (int64_t t = kS; t <= 2 * kS; t += 200'000) {
      rc.on_read(read_of("A0", t), s, &out_);
      rc.on_read(read_of("F0", t), s, &out_);
    }
    EXPECT_EQ(rc.on_time(4 * kS, s, &out_), 0);  // cannot tell which is wrong: neither trusted
    EXPECT_EQ(s.p, Vec2(50, 0));
    EXPECT_EQ(rc.stats().rejected_conflict, 2u);
    EXPECT_EQ(rc.reject(rc.n_rejects() - 1).reason, RejectReason::kConflictingLobes);
  }
  {
    RfidCorrector rc(map_);
    PositionState s{Vec2(50, 0), diag2(100, 100)};
    rc.on_position(0, s);
    for (int64_t t = kS; t <= 2 * kS; t += 200'000) {
      rc.on_read(read_of("A0", t), s, &out_);
      rc.on_read(read_of("C0", t), s, &out_);
      rc.on_read(read_of("F0", t), s, &out_);
    }
    ASSERT_EQ(rc.on_time(4 * kS, s, &out_), 1);  // the odd one out goes, the pair corrects
    EXPECT_EQ(rc.stats().rejected_conflict, 1u);
    EXPECT_EQ(rc.reject(rc.n_rejects() - 1).epc.view(), "F0");
    EXPECT_EQ(out_.events[0].n_tags, 2);
    EXPECT_EQ(out_.events[0].strategy, 3);
    EXPECT_NEAR((s.p - Vec2(0.75, 0)).norm(), 0.0, 1e-9);
  }
}

TEST_F(Trust, ALoneReadDoesNotCorrect) {
  RfidCorrector rc(map_);
  PositionState s{Vec2(10, 10), diag2(4, 4)};
  rc.on_position(0, s);
  rc.on_read(read_of("A0", kS), s, &out_);
  EXPECT_EQ(rc.on_time(5 * kS, s, &out_), 0);
  EXPECT_EQ(s.p, Vec2(10, 10));
  EXPECT_EQ(rc.stats().short_passes, 1u);
  rc.on_read(read_of("A0", 6 * kS), s, &out_);
  rc.on_read(read_of("A0", 6 * kS + 200'000), s, &out_);
  EXPECT_EQ(rc.on_time(8 * kS, s, &out_), 1);  // two reads do
}

TEST_F(Trust, OutOfOrderReadIsRejected) {
  RfidCorrector rc(map_);
  PositionState s;
  rc.on_read(read_of("A0", 2 * kS), s, &out_);
  rc.on_read(read_of("A0", kS), s, &out_);
  EXPECT_EQ(rc.stats().out_of_order, 1u);
  EXPECT_EQ(rc.stats().accepted_reads, 1u);
}

TEST_F(Trust, SeededStartMakesTheSpeedBoundActiveFromTheStart) {
  RfidCorrector rc(map_);
  PositionState s;
  rc.seed_fix(0, Vec2(0, 0), 0.5);
  rc.on_read(read_of("F0", kS), s, &out_);
  EXPECT_EQ(rc.stats().rejected_far, 1u);
}

// Tags one after another along a corridor with touching lobes: sequential single fixes, not a
// multi-tag fix, even though the group only closes when the last pass ends.
TEST(Passes, SequentialTagsGiveSeparateFixesInTimeOrder) {
  const TagMap map =
      make_map({make_tag("30", 5, 0, test::kOmni, 1.5), make_tag("31", 8, 0, test::kOmni, 1.5),
                make_tag("32", 11, 0, test::kOmni, 1.5)});
  SimConfig cfg;
  cfg.legs = {Leg{0.0, 16.0}};
  cfg.read_probability = 1.0;
  RfidCorrector rc(map);
  const auto res = simulate(cfg, map, rc);
  ASSERT_EQ(res.events.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(res.events[i].n_tags, 1);
    EXPECT_EQ(res.events[i].strategy, 2);  // no drift: the estimate is inside each lobe
    if (i > 0) {
      EXPECT_LT(res.events[i - 1].t_pass_us, res.events[i].t_pass_us);
    }
  }
}

// A wearer standing beside a tag for 30 s gets a fix every max_pass (10 s), never a drag.
TEST(Passes, StandingBesideATagCutsLongPasses) {
  const TagMap map = make_map({make_tag("40", 0, 0, test::kOmni, 2.0)});
  RfidCorrector rc(map);
  PositionState s{Vec2(5, 0), diag2(4, 4)};
  rc.on_position(0, s);
  RfidOutput out;
  int fixes = 0;
  for (int64_t t = kS; t <= 32 * kS; t += 200'000) fixes += rc.on_read(read_of("40", t), s, &out);
  fixes += rc.on_time(40 * kS, s, &out);
  EXPECT_EQ(fixes, 4);  // cuts at 11, 21, 31 s and the final pass [31, 32] s
  EXPECT_NEAR((s.p - Vec2(0, 0)).norm(), 0.0, 1e-9);
}

// GIVEN dead reckoning along 5 deg between two fixes on the x axis; THEN the HeadingFix is
// exactly -5 deg, and on_heading_applied rotates the stretch since B about B by the angle the
// navigator applied (here half of it, as a Kalman gain of 0.5 would).
TEST(Heading, FixAndAppliedRotationAreExact) {
  const TagMap map =
      make_map({make_tag("60", 0, 0, test::kOmni, 2.0), make_tag("61", 20, 0, test::kOmni, 2.0)});
  RfidCorrector rc(map);
  const Vec2 dir(std::cos(5.0 * kDegToRad), std::sin(5.0 * kDegToRad));
  PositionState s{Vec2::Zero(), 0.1 * Mat2::Identity()};
  RfidOutput out;
  HeadingFix fix;
  bool got = false;
  for (int64_t t = 0; t <= 26 * kS; t += 100'000) {
    const double ts = static_cast<double>(t) * 1e-6;
    s.p = ts * dir;  // 1 m/s, no fix has moved it (both are strategy 2)
    rc.on_position(t, s);
    if (t % 200'000 == 0 && ts >= 0.0 && ts <= 1.0) rc.on_read(read_of("60", t), s, &out);
    if (t % 200'000 == 0 && ts >= 19.0 && ts <= 21.0) rc.on_read(read_of("61", t), s, &out);
    if (rc.on_time(t, s, &out) > 0 && out.has_heading) {
      fix = out.heading;
      got = true;
      break;
    }
  }
  ASSERT_TRUE(got);
  EXPECT_EQ(rc.stats().per_strategy[2], 2u);
  EXPECT_NEAR(fix.delta_rad, -5.0 * kDegToRad, 1e-9);
  EXPECT_EQ(fix.t_from_us, 500'000);
  EXPECT_EQ(fix.t_to_us, 20 * kS);
  EXPECT_NEAR(fix.baseline_m, 20.0, 1e-9);
  // sigma 1 m at each tag across a 20 m baseline, plus the DR growth (none: P constant).
  EXPECT_NEAR(fix.var_rad2, 2.0 / 400.0, 1e-12);
  const Vec2 pivot = 20.0 * dir;  // the estimate at B's pass time (strategy 2 kept it)
  EXPECT_NEAR((fix.pivot - pivot).norm(), 0.0, 1e-9);
  const Vec2 before = s.p;
  const double applied = 0.5 * fix.delta_rad;
  rc.on_heading_applied(applied, s);
  const double c = std::cos(applied);
  const double sn = std::sin(applied);
  const Vec2 d = before - pivot;
  EXPECT_NEAR((s.p - (pivot + Vec2(c * d.x() - sn * d.y(), sn * d.x() + c * d.y()))).norm(), 0.0,
              1e-9);
}

// Tags whose passes keep chaining (each overlaps the next) still get processed: an ended pass
// waits at most max_pass for the rest of its group.
TEST(Passes, ChainedPassesDoNotWaitForever) {
  const TagMap map =
      make_map({make_tag("80", 0, 0, test::kOmni, 3.0), make_tag("81", 3, 0, test::kOmni, 3.0),
                make_tag("82", 6, 0, test::kOmni, 3.0), make_tag("83", 9, 0, test::kOmni, 3.0),
                make_tag("84", 12, 0, test::kOmni, 3.0), make_tag("85", 15, 0, test::kOmni, 3.0)});
  RfidCorrector rc(map);
  PositionState s{Vec2(0, 0), Mat2::Identity()};
  rc.on_position(0, s);
  RfidOutput out;
  // Tag k is read over [4k, 4k + 6] s: every pass overlaps the next one.
  const char* names[] = {"80", "81", "82", "83", "84", "85"};
  int64_t first_fix_us = -1;
  for (int64_t t = 0; t <= 40 * kS; t += 200'000) {
    for (int k = 0; k < 6; ++k) {
      if (t >= 4 * k * kS && t <= (4 * k + 6) * kS) rc.on_read(read_of(names[k], t), s, &out);
    }
    rc.on_time(t, s, &out);
    if (rc.stats().fixes > 0 && first_fix_us < 0) first_fix_us = t;
  }
  EXPECT_GE(rc.stats().fixes, 2u);
  // Tag 80's pass ended at 6 s; it is processed by 6 + 1 + 10 s at the latest.
  EXPECT_GT(first_fix_us, 0);
  EXPECT_LE(first_fix_us, 17 * kS + 200'000);
  EXPECT_EQ(rc.stats().no_slot, 0u);
}

TEST(Passes, PassOlderThanTheHistoryIsCountedAndUsesTheOldestEntry) {
  const TagMap map = make_map({make_tag("70", 0, 0, test::kOmni, 2.0)});
  RfidConfig cfg;
  cfg.history_size = 4;
  RfidCorrector rc(map, cfg);
  PositionState s{Vec2(5, 0), Mat2::Identity()};
  RfidOutput out;
  rc.on_read(read_of("70", 0), s, &out);
  rc.on_read(read_of("70", 200'000), s, &out);
  for (int k = 1; k <= 8; ++k) {
    s.p = Vec2(5.0 + 0.1 * k, 0);
    rc.on_position(k * 100'000, s);
  }
  ASSERT_EQ(rc.on_time(2 * kS, s, &out), 1);
  EXPECT_EQ(rc.stats().history_misses, 1u);
  EXPECT_NEAR((out.events[0].pass_before - Vec2(5.5, 0)).norm(), 0.0, 1e-9);  // oldest kept
  EXPECT_NEAR((s.p - Vec2(0.3, 0)).norm(), 0.0, 1e-9);  // the 0.3 m since then is kept
}

TEST(Passes, OutOfOrderPositionsAreIgnored) {
  const TagMap map = make_map({make_tag("70", 0, 0, test::kOmni, 2.0)});
  RfidCorrector rc(map);
  PositionState s{Vec2(5, 0), Mat2::Identity()};
  rc.on_position(kS, s);
  PositionState back{Vec2(50, 0), Mat2::Identity()};
  rc.on_position(kS / 2, back);  // ignored: the history stays sorted
  RfidOutput out;
  for (int64_t t = kS; t <= 2 * kS; t += 200'000) rc.on_read(read_of("70", t), s, &out);
  ASSERT_EQ(rc.on_time(4 * kS, s, &out), 1);
  EXPECT_NEAR((out.events[0].pass_before - Vec2(5, 0)).norm(), 0.0, 1e-12);
}

}  // namespace
}  // namespace hips::rfid
