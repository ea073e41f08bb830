// The four strategies of docs/math.md section 5, each in isolation, against hand-computed
// p and P. The estimate does not move between the reads, so the pass-time estimate is the
// current one and the expected values are the formulas' own.
#include <gtest/gtest.h>

#include <Eigen/Dense>

#include "tests/rfid/rfid_test_util.hpp"

namespace hips::rfid {
namespace {

using test::diag2;
using test::make_map;
using test::read_of;

constexpr int64_t kS = 1'000'000;

// Reads every tag of `epcs` at 5 Hz over [t0, t0 + 1 s], then lets 1.5 s pass.
int run_pass(RfidCorrector& c, PositionState& s, const std::vector<const char*>& epcs, int64_t t0,
             RfidOutput& out) {
  int n = 0;
  for (int64_t t = t0; t <= t0 + kS; t += 200'000) {
    for (const char* e : epcs) n += c.on_read(read_of(e, t), s, &out);
  }
  n += c.on_time(t0 + kS + 1'500'000, s, &out);
  return n;
}

class Strategies : public ::testing::Test {
 protected:
  // A: omni at (10,0), r = 2 (radius 2, sigma 1). B: omni at (0,0), r = 2, sigma 1.
  // C: omni at (2,0), r = 1, sigma 0.5. D: facing +y at (0,-3), r = 4 (centre (0,-1), radius 2,
  // sigma 2).
  TagMap map_ =
      make_map({make_tag("A1", 10, 0, test::kOmni, 2.0), make_tag("B1", 0, 0, test::kOmni, 2.0),
                make_tag("C1", 2, 0, test::kOmni, 1.0), make_tag("D1", 0, -3, 90, 4.0)});
};

TEST_F(Strategies, OneTagOutsideResetsToTheLobeCentre) {
  RfidCorrector c(map_);
  PositionState s{Vec2(0, 0), diag2(4, 4)};
  c.on_position(0, s);
  RfidOutput out;
  ASSERT_EQ(run_pass(c, s, {"A1"}, kS, out), 1);
  ASSERT_EQ(out.n_events, 1);
  EXPECT_EQ(out.events[0].strategy, 1);
  EXPECT_EQ(out.events[0].n_tags, 1);
  EXPECT_EQ(out.events[0].t_pass_us, kS + 500'000);  // midpoint of first and last read
  // p := T_i, P := sigma_i^2 I.
  EXPECT_NEAR((s.p - Vec2(10, 0)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((s.P - Mat2::Identity()).norm(), 0.0, 1e-12);
  EXPECT_EQ(c.stats().per_strategy[1], 1u);
}

// The navigator's strategy 1 (RfidConfig::single_tag_fuse): a Kalman update with the lobe centre,
// then onto the lobe's edge. Uncertain prediction: the design's reset; accurate prediction just
// outside the lobe: the edge, not the centre, and a covariance below both.
TEST_F(Strategies, OneTagOutsideFusedIsTheResetWhenUncertainAndTheEdgeWhenNot) {
  RfidConfig cfg;
  cfg.single_tag_fuse = true;
  {
    RfidCorrector c(map_, cfg);
    PositionState s{Vec2(0, 0), diag2(1e6, 1e6)};
    c.on_position(0, s);
    RfidOutput out;
    ASSERT_EQ(run_pass(c, s, {"A1"}, kS, out), 1);
    EXPECT_EQ(out.events[0].strategy, 1);
    EXPECT_NEAR((s.p - Vec2(10, 0)).norm(), 0.0, 1e-4);
    EXPECT_NEAR((s.P - Mat2::Identity()).norm(), 0.0, 1e-4);
  }
  {
    RfidCorrector c(map_, cfg);
    PositionState s{Vec2(7.5, 0), diag2(0.01, 0.01)};  // 2.5 m from the centre, radius 2
    c.on_position(0, s);
    RfidOutput out;
    ASSERT_EQ(run_pass(c, s, {"A1"}, kS, out), 1);
    EXPECT_EQ(out.events[0].strategy, 1);
    // K = 0.01/1.01: the update moves 0.025 m, still outside: onto the edge at x = 8.
    EXPECT_NEAR(s.p.x(), 8.0, 1e-9);
    EXPECT_NEAR(s.p.y(), 0.0, 1e-9);
    EXPECT_NEAR(s.P(0, 0), 0.01 * 1.0 / 1.01, 1e-9);
  }
}

TEST_F(Strategies, OneTagInsideKeepsPositionAndBoundsTheCovariance) {
  {
    RfidCorrector c(map_);
    PositionState s{Vec2(10.5, 0.5), diag2(4, 4)};  // tr P = 8 > 2 sigma^2 = 2
    c.on_position(0, s);
    RfidOutput out;
    ASSERT_EQ(run_pass(c, s, {"A1"}, kS, out), 1);
    EXPECT_EQ(out.events[0].strategy, 2);
    EXPECT_EQ(s.p, Vec2(10.5, 0.5));
    EXPECT_NEAR((s.P - Mat2::Identity()).norm(), 0.0, 1e-12);
  }
  {
    RfidCorrector c(map_);
    const Mat2 P = diag2(0.6, 0.4);  // tr P = 1 <= 2: kept
    PositionState s{Vec2(11.0, -1.0), P};
    c.on_position(0, s);
    RfidOutput out;
    ASSERT_EQ(run_pass(c, s, {"A1"}, kS, out), 1);
    EXPECT_EQ(out.events[0].strategy, 2);
    EXPECT_EQ(s.p, Vec2(11.0, -1.0));
    EXPECT_EQ(s.P, P);
  }
}

TEST_F(Strategies, SeveralTagsOutsideAllGoToTheMeanWithSpreadAndFloor) {
  RfidCorrector c(map_);
  PositionState s{Vec2(6, 5), diag2(9, 9)};
  c.on_position(0, s);
  RfidOutput out;
  ASSERT_EQ(run_pass(c, s, {"B1", "C1"}, kS, out), 1);
  ASSERT_EQ(out.n_events, 1);
  EXPECT_EQ(out.events[0].strategy, 3);
  EXPECT_EQ(out.events[0].n_tags, 2);
  // T-bar = ((0,0) + (2,0))/2 = (1,0); spread = 1/2 [(-1,0)(-1,0)' + (1,0)(1,0)'] = diag(1, 0);
  // floor min sigma^2 = 0.25 raises the zero eigenvalue: P = diag(1, 0.25).
  EXPECT_NEAR((s.p - Vec2(1, 0)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((s.P - diag2(1.0, 0.25)).norm(), 0.0, 1e-12);
}

TEST_F(Strategies, SeveralTagsInsideOneIsTheStackedKalmanUpdate) {
  RfidCorrector c(map_);
  PositionState s{Vec2(0.5, 0), Mat2::Identity()};  // inside B's lobe, outside C's
  c.on_position(0, s);
  RfidOutput out;
  ASSERT_EQ(run_pass(c, s, {"B1", "C1"}, kS, out), 1);
  EXPECT_EQ(out.events[0].strategy, 4);
  // By hand: P+ = (I + I/1 + I/0.25)^-1 = I/6; p+ = (p + T_B + 4 T_C)/6 = (8.5/6, 0).
  EXPECT_NEAR((s.p - Vec2(8.5 / 6.0, 0)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((s.P - Mat2::Identity() / 6.0).norm(), 0.0, 1e-12);
}

TEST_F(Strategies, StackedKalmanMatchesTheExplicitGainForm) {
  // Three tags, a correlated prior: compare with K = P H' (H P H' + R)^-1 on the 6x2 stack.
  RfidCorrector c(map_);
  Mat2 P;
  P << 2.0, 0.5, 0.5, 1.0;
  const Vec2 p(0.3, -0.4);  // inside B (radius 2) and D (centre (0,-1), radius 2), outside C
  PositionState s{p, P};
  c.on_position(0, s);
  RfidOutput out;
  ASSERT_EQ(run_pass(c, s, {"B1", "C1", "D1"}, kS, out), 1);
  EXPECT_EQ(out.events[0].strategy, 4);
  EXPECT_EQ(out.events[0].n_tags, 3);

  Eigen::MatrixXd H(6, 2);
  H << 1, 0, 0, 1, 1, 0, 0, 1, 1, 0, 0, 1;
  Eigen::VectorXd z(6);
  z << 0, 0, 2, 0, 0, -1;  // T_B, T_C, T_D (any order: R is block-diagonal)
  Eigen::MatrixXd R = Eigen::MatrixXd::Zero(6, 6);
  R.diagonal() << 1, 1, 0.25, 0.25, 4, 4;
  const Eigen::MatrixXd S = H * P * H.transpose() + R;
  const Eigen::MatrixXd K = P * H.transpose() * S.inverse();
  const Eigen::VectorXd p_exp = p + K * (z - H * p);
  const Eigen::MatrixXd P_exp = (Eigen::MatrixXd::Identity(2, 2) - K * H) * P;
  EXPECT_NEAR((s.p - p_exp).norm(), 0.0, 1e-12);
  EXPECT_NEAR((s.P - P_exp).norm(), 0.0, 1e-12);
}

TEST_F(Strategies, CovarianceKeepsTheGrowthSinceThePassTime) {
  // The navigator's P grows after the pass time: the fix's sigma^2 I plus that growth.
  RfidCorrector c(map_);
  PositionState s{Vec2(0, 0), diag2(4, 4)};
  c.on_position(0, s);
  RfidOutput out;
  for (int64_t t = kS; t <= 2 * kS; t += 200'000) c.on_read(read_of("A1", t), s, &out);
  s.P = diag2(4.3, 4.1);  // growth since the pass time (1.5 s): diag(0.3, 0.1)
  c.on_position(2 * kS, s);
  ASSERT_EQ(c.on_time(3 * kS + 100'000, s, &out), 1);
  // History: P = diag(4,4) at 0 and diag(4.3,4.1) at 2 s: at 1.5 s diag(4.225, 4.075).
  EXPECT_NEAR((s.P - diag2(1.075, 1.025)).norm(), 0.0, 1e-12);
}

}  // namespace
}  // namespace hips::rfid
