// The simulator's gait variety (hips-sim --gait-variety): without it every walk is the first
// gait's byte for byte; with it each walker's gait shape is drawn within the healthy-adult ranges
// (tools/sim/README.md, Gait variety) and the walks keep a correct truth: ideal sensors integrate
// to it, the waist stays a pendulum whose low points are the true contacts, asymmetric step
// times alternate left and right.
#include <gtest/gtest.h>

#include "tests/support/scratch.hpp"

#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "firmware/estimation/rotation.hpp"
#include "hal/playback/recording_reader.hpp"
#include "hal/playback/recording_writer.hpp"
#include "tests/sim/sim_test_support.hpp"
#include "tools/sim/scenarios.hpp"
#include "tools/sim/sim.hpp"
#include "tools/sim/walk.hpp"

namespace hips::sim {
namespace {

std::string temp_path(const std::string& name) {
  return hips::test::scratch_path("simgait_" + name);
}

TEST(SimGaitVariety, WithoutItTheWalksAreTheFirstGaitsByteForByte) {
  // FNV-1a hashes of the files of hips-sim 2196efa (before the variety): `office --seed 3
  // --duration-scale 0.15 --stand-upright` and `uturn --seed 5`.
  struct Case {
    Scenario scenario;
    uint64_t seed;
    double scale;
    uint64_t recording, truth, steps;
  };
  const Case cases[] = {
      {Scenario::kOffice, 3, 0.15, 0xa8f557f88a4027eeULL, 0x76b6953e0750e7abULL,
       0xcbcbd7d0e63b2363ULL},
      {Scenario::kUturn, 5, 1.0, 0xce8a503290be3116ULL, 0x220453a0673dfd4cULL,
       0xa0a8c4048f77e4c3ULL},
  };
  for (const Case& c : cases) {
    ScenarioOptions opt;
    opt.scenario = c.scenario;
    opt.seed = c.seed;
    opt.duration_scale = c.scale;
    opt.stand_upright = true;
    const std::string dir = temp_path("default" + std::to_string(c.seed));
    ::mkdir(dir.c_str(), 0777);
    WalkResult r;
    std::string err;
    ASSERT_TRUE(write_walk(opt, dir, &r, &err)) << err;
    EXPECT_EQ(fnv1a(hips::test::slurp(dir + "/recording.csv")), c.recording) << c.seed;
    EXPECT_EQ(fnv1a(hips::test::slurp(dir + "/truth.csv")), c.truth) << c.seed;
    EXPECT_EQ(fnv1a(hips::test::slurp(dir + "/steps.csv")), c.steps) << c.seed;
  }
}

TEST(SimGaitVariety, ShapesSpanTheHealthyRanges) {
  struct Range {
    const char* name;
    double GaitShape::*field;
    double lo, hi;
  };
  const double d = kDegToRad, ph = kPi / 3.0;
  const Range ranges[] = {
      {"yaw", &GaitShape::yaw_rad, 3.0 * d, 10.0 * d},
      {"yaw phase", &GaitShape::yaw_phase, -ph, ph},
      {"roll", &GaitShape::roll_rad, 2.0 * d, 7.0 * d},
      {"roll phase", &GaitShape::roll_phase, -ph, ph},
      {"pitch", &GaitShape::pitch_rad, 1.0 * d, 4.0 * d},
      {"pitch phase", &GaitShape::pitch_phase, -ph, ph},
      {"surge", &GaitShape::surge_frac, 0.05, 0.15},
      {"surge phase", &GaitShape::surge_phase, -ph, ph},
      {"bounce2", &GaitShape::bounce2, 0.0, 0.3},
      {"bounce2 phase", &GaitShape::bounce2_phase, -kPi, 0.0},
      {"asym amp", &GaitShape::asym_amp, -0.10, 0.10},
      {"asym time", &GaitShape::asym_time, -0.05, 0.05},
      {"step time cv", &GaitShape::step_time_cv, 0.015, 0.05},
  };
  std::vector<GaitShape> shapes;
  for (uint64_t seed = 1; seed <= 300; ++seed) shapes.push_back(draw_gait_shape(seed));
  for (const Range& r : ranges) {
    double lo = 1e9, hi = -1e9;
    for (const GaitShape& g : shapes) {
      lo = std::min(lo, g.*r.field);
      hi = std::max(hi, g.*r.field);
    }
    const double span = r.hi - r.lo;
    EXPECT_GE(lo, r.lo) << r.name;
    EXPECT_LE(hi, r.hi) << r.name;
    EXPECT_LT(lo, r.lo + 0.05 * span) << r.name << ": the range's low end is drawn";
    EXPECT_GT(hi, r.hi - 0.05 * span) << r.name << ": the range's high end is drawn";
  }
  EXPECT_NE(draw_gait_shape(1).yaw_rad, draw_gait_shape(2).yaw_rad);
}

// A walker of `seed` with its own gait (no heel strikes: their bump would blur the waist's low
// point), standing upright, on the straight 30 m at `speed`.
struct VarietyWalk {
  Walk walk;
  WalkerProfile walker;
};
VarietyWalk straight_walk(uint64_t seed, double speed) {
  const ScenarioOptions opt = straight(seed, speed);
  ScenarioSetup setup;
  std::string err;
  EXPECT_TRUE(build_scenario(opt, &setup, &err)) << err;
  VarietyWalk w;
  w.walker = draw_walker(seed);
  w.walker.gait = draw_gait_shape(seed);
  w.walker.heel_strike_gain = 0.0;
  w.walker.stand_upright = true;
  Rng steps(seed, kStreamSteps);
  EXPECT_TRUE(w.walk.build(setup.plan, w.walker, steps, &err)) << err;
  return w;
}

// The first seed from `from` whose drawn shape satisfies pred.
template <typename Pred>
uint64_t seed_where(uint64_t from, Pred pred) {
  uint64_t s = from;
  while (!pred(draw_gait_shape(s))) ++s;
  return s;
}

// The cruise's contacts (4 steps off each end: the ramps).
std::vector<double> cruise_contacts(const Walk& w) {
  const std::vector<double>& c = w.contact_times();
  return std::vector<double>(c.begin() + 4, c.end() - 4);
}

TEST(SimGaitVariety, TheWaistIsAPendulumWhoseLowPointsAreTheContacts) {
  // Each step the waist rises to one top (mid-stance) and lowers to one low point, at the
  // contact or within the double support after it (a second harmonic's phase); right steps drop
  // (1 + asym_amp) / (1 - asym_amp) as deep as left ones; the contacts are the truth's steps.
  for (uint64_t seed = 1; seed <= 12; ++seed) {
    const VarietyWalk vw = straight_walk(seed, 1.3);
    const Walk& w = vw.walk;
    const GaitShape& g = vw.walker.gait;
    const std::vector<double> c = cruise_contacts(w);
    ASSERT_GT(c.size(), 20u);
    const double dt = 0.002;
    int tops = 0, lows = 0;
    double drop[2] = {0.0, 0.0};  // summed over right (even gait phase) and left steps
    int n[2] = {0, 0};
    for (std::size_t i = 1; i + 1 < c.size(); ++i) {
      double z_prev = w.pose(c[i - 1]).p.z(), z = w.pose(c[i - 1] + dt).p.z();
      for (double t = c[i - 1] + 2.0 * dt; t < c[i]; t += dt) {
        const double z_next = w.pose(t).p.z();
        tops += (z > z_prev && z >= z_next) ? 1 : 0;
        z_prev = z;
        z = z_next;
      }
      // the lowest point from mid-way before contact i to mid-way after it
      const double t0 = 0.5 * (c[i - 1] + c[i]), t1 = 0.5 * (c[i] + c[i + 1]);
      double t_low = t0, z_low = 1e9;
      for (double t = t0; t < t1; t += 0.5 * dt) {
        const double zt = w.pose(t).p.z();
        if (zt < z_low) {
          z_low = zt;
          t_low = t;
        }
      }
      const double step = c[i + 1] - c[i];
      EXPECT_GT(t_low - c[i], -0.02 * step) << "seed " << seed << " contact " << i;
      EXPECT_LT(t_low - c[i], 0.12 * step) << "seed " << seed << " contact " << i;
      lows += 1;
      // contact i of the cruise is contact i + 4 of the walk, at gait phase i + 5
      const std::size_t side = (i + 5) % 2;
      drop[side] += vw.walker.leg_length_m - w.pose(c[i]).p.z();
      n[side] += 1;
    }
    EXPECT_EQ(tops, lows) << "seed " << seed << ": one top per step";
    const double ratio = (drop[0] / n[0]) / (drop[1] / n[1]);
    EXPECT_NEAR(ratio, (1.0 + g.asym_amp) / (1.0 - g.asym_amp), 0.03) << "seed " << seed;
  }
}

TEST(SimGaitVariety, AsymmetricStepTimesAlternateLeftAndRight) {
  for (const double sign : {1.0, -1.0}) {
    const uint64_t seed = seed_where(
        1, [&](const GaitShape& g) { return sign * g.asym_time > 0.03 && g.step_time_cv < 0.03; });
    const VarietyWalk vw = straight_walk(seed, 1.0);
    const std::vector<double>& c = vw.walk.contact_times();
    ASSERT_GT(c.size(), 30u);
    // Contact k (0-based) is at gait phase k + 1: odd for even k, a left step.
    double left = 0.0, right = 0.0;
    int n_left = 0, n_right = 0, alternations = 0, pairs = 0;
    for (std::size_t k = 5; k + 4 < c.size(); ++k) {
      const double step = c[k] - c[k - 1];
      (k % 2 == 0 ? left : right) += step;
      (k % 2 == 0 ? n_left : n_right) += 1;
      const double before = c[k - 1] - c[k - 2];
      alternations += ((step - before) * (k % 2 == 0 ? 1.0 : -1.0) * sign > 0.0) ? 1 : 0;
      ++pairs;
    }
    left /= n_left;
    right /= n_right;
    const double a = vw.walker.gait.asym_time;
    EXPECT_NEAR((left - right) / (left + right), a, 0.01) << "seed " << seed;
    EXPECT_GE(alternations, pairs - 2) << "seed " << seed << ": long and short steps alternate";
    // the truth counts them all: the path's length in steps of s = c sqrt(v)
    EXPECT_NEAR(static_cast<double>(vw.walk.total_steps()), 30.0 / vw.walk.step_length_at(1.0),
                2.0);
  }
}

TEST(SimGaitVariety, StepTimeVariabilityIsTheWalkers) {
  for (const uint64_t seed : {seed_where(1,
                                         [](const GaitShape& g) {
                                           return g.step_time_cv < 0.02 &&
                                                  std::fabs(g.asym_time) < 0.005;
                                         }),
                              seed_where(1, [](const GaitShape& g) {
                                return g.step_time_cv > 0.045 && std::fabs(g.asym_time) < 0.005;
                              })}) {
    const VarietyWalk vw = straight_walk(seed, 0.8);
    const std::vector<double> c = cruise_contacts(vw.walk);
    std::vector<double> dt;
    for (std::size_t i = 1; i < c.size(); ++i) dt.push_back(c[i] - c[i - 1]);
    double mean = 0.0, var = 0.0;
    for (double x : dt) mean += x;
    mean /= static_cast<double>(dt.size());
    for (double x : dt) var += (x - mean) * (x - mean);
    const double cv = std::sqrt(var / static_cast<double>(dt.size())) / mean;
    const double want = vw.walker.gait.step_time_cv;
    EXPECT_GT(cv, 0.5 * want) << "seed " << seed;
    EXPECT_LT(cv, 1.6 * want) << "seed " << seed;
  }
}

TEST(SimGaitVariety, PelvisRotationsHaveTheWalkersAmplitudes) {
  for (uint64_t seed = 1; seed <= 6; ++seed) {
    const VarietyWalk vw = straight_walk(seed, 1.1);
    const Walk& w = vw.walk;
    const GaitShape& g = vw.walker.gait;
    const std::vector<double> c = cruise_contacts(w);
    double lo[3] = {1e9, 1e9, 1e9}, hi[3] = {-1e9, -1e9, -1e9};
    double gain = 0.0;
    for (double t = c.front(); t < c.back(); t += 0.002) {
      const Walk::Pose p = w.pose(t);
      // the pelvis from the walker's forward direction: z-y-x angles
      const Eigen::Matrix3d m =
          (Quat(Eigen::AngleAxisd(-p.heading, Vec3::UnitZ())) * p.q_wb).toRotationMatrix();
      const double ang[3] = {std::atan2(m(1, 0), m(0, 0)), -std::asin(m(2, 0)),
                             std::atan2(m(2, 1), m(2, 2))};
      for (int k = 0; k < 3; ++k) {
        lo[k] = std::min(lo[k], ang[k]);
        hi[k] = std::max(hi[k], ang[k]);
      }
      gain = std::max(gain, w.base(t).v / w.speed());
    }
    const double want[3] = {g.yaw_rad, g.pitch_rad, g.roll_rad};
    for (int k = 0; k < 3; ++k)
      EXPECT_NEAR(0.5 * (hi[k] - lo[k]), want[k] * gain, 0.1 * want[k])
          << "seed " << seed << " angle " << k;
  }
}

TEST(SimGaitVariety, IdealSensorsIntegrateToTheTruth) {
  // The new pose terms are differentiated like the old ones: gyro, accelerometer and truth stay
  // one motion, for walkers with the largest double hump, asymmetry and variability.
  const uint64_t seeds[] = {
      seed_where(1, [](const GaitShape& g) { return g.bounce2 > 0.27; }),
      seed_where(1, [](const GaitShape& g) { return std::fabs(g.asym_time) > 0.045; }),
      seed_where(1, [](const GaitShape& g) { return g.step_time_cv > 0.047; }),
  };
  for (const uint64_t seed : seeds) {
    ScenarioOptions opt;
    opt.scenario = Scenario::kStraight30m;
    opt.seed = seed;
    opt.speed_mps = 1.4;
    opt.gait_variety = true;
    opt.stand_upright = true;
    opt.use_given_errors = true;
    opt.errors = SensorErrors::ideal();
    const std::string path = temp_path("strapdown" + std::to_string(seed) + ".csv");
    hal::RecordingWriter wr;
    std::string err;
    ASSERT_TRUE(wr.open(path, recording_metadata(opt), &err)) << err;
    const WalkResult r = simulate(opt, wr);
    wr.close();
    ASSERT_TRUE(r.ok) << r.error;
    EXPECT_EQ(r.walker.gait.bounce2, draw_gait_shape(seed).bounce2);
    hal::RecordingReader rd(path, nullptr);
    ASSERT_TRUE(rd.ok()) << rd.error();
    const double T = 1.0 / opt.errors.imu_rate_hz;
    Strapdown sd{r.truth.front().q_ws, Vec3::Zero(), r.truth.front().p};
    double max_dev = 0.0;
    std::size_t j = 0;
    hal::InputEvent e;
    while (rd.next(e)) {
      if (e.kind != hal::EventKind::kImu) continue;
      sd.step(e.imu, T);
      const int64_t t_end = e.imu.t_us + static_cast<int64_t>(std::llround(0.5 * T * 1e6));
      while (j + 1 < r.truth.size() && r.truth[j + 1].t_us <= t_end) ++j;
      if (std::llabs(r.truth[j].t_us - t_end) < 200)
        max_dev = std::max(max_dev, (sd.p - r.truth[j].p).norm());
    }
    EXPECT_LT(max_dev, 0.01) << "seed " << seed;
    EXPECT_LT(sd.v.norm(), 0.002) << "seed " << seed;
    EXPECT_LT(estimation::quat_log(sd.q.conjugate() * r.truth.back().q_ws).norm() * kRadToDeg, 0.05)
        << "seed " << seed;
    EXPECT_EQ(static_cast<long>(r.step_t_us.size()), r.true_steps);
  }
}

}  // namespace
}  // namespace hips::sim
