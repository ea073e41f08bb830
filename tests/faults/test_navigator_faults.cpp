// Sensor and time faults fed straight into the navigator (app::Navigator, as the device loop
// drives it): whatever the input does, the run completes, the attitude quaternion stays a unit
// quaternion, the position and the track stay finite, and the estimator reports itself healthy
// once good data return.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <vector>

#include "firmware/app/navigator.hpp"
#include "tests/faults/fault_util.hpp"

namespace hips::faults {
namespace {

using Events = std::vector<hal::InputEvent>;
using Mutator = std::function<void(Events&)>;

struct RunResult {
  CheckingSink sink;
  app::NavigatorStats stats;
  Quat q = Quat::Identity();
  Vec2 p = Vec2::Zero();
  Mat2 P = Mat2::Zero();
  bool healthy = false;
  double heading = 0.0;
};

void run(const Events& evs, RunResult& out, app::AttitudeKind kind = app::AttitudeKind::kEkf) {
  estimation::NavigatorSettings s;
  app::Navigator nav(s, kind, Quat::Identity(), app::StartPose{}, &out.sink);
  for (const auto& e : evs) nav.on_event(e);
  nav.finish();
  out.stats = nav.stats();
  out.q = nav.q_ws();
  out.p = nav.pdr().p();
  out.P = nav.pdr().P();
  out.healthy = nav.attitude().healthy();
  out.heading = nav.heading_rad();
}

// Indexes of the IMU events whose time is within [a_s, b_s) of the walk's start.
template <typename F>
void for_imu_between(Events& evs, double a_s, double b_s, F f) {
  const int64_t t0 = evs.front().t_us();
  for (auto& e : evs) {
    const double s = static_cast<double>(e.t_us() - t0) * 1e-6;
    if (e.kind == hal::EventKind::kImu && s >= a_s && s < b_s) f(e);
  }
}

void expect_sane(const RunResult& r, const char* what, bool expect_healthy = true) {
  SCOPED_TRACE(what);
  EXPECT_NEAR(r.q.norm(), 1.0, 1e-9) << "final quaternion not unit";
  EXPECT_TRUE(r.q.coeffs().allFinite());
  EXPECT_TRUE(r.p.allFinite()) << "position " << r.p.transpose();
  EXPECT_TRUE(r.P.allFinite());
  EXPECT_TRUE(std::isfinite(r.heading));
  EXPECT_EQ(r.sink.nonfinite, 0) << "non-finite track rows";
  EXPECT_EQ(r.sink.non_unit, 0) << "non-unit attitude outputs";
  EXPECT_EQ(r.sink.backwards, 0) << "track rows out of time order";
  EXPECT_EQ(r.sink.starts, 1);
  EXPECT_EQ(r.sink.ends, 1);
  if (expect_healthy) {
    EXPECT_TRUE(r.healthy) << "attitude estimator unhealthy at the end";
  }
}

// 14 s: the faults below sit between 1 s and 13 s; each case runs twice (both filters).
SynthWalk walk20() {
  SynthWalk w;
  w.seconds = 14.0;
  w.tags = false;
  return w;
}

TEST(NavigatorFaults, CleanWalkIsTheReference) {
  RunResult r;
  run(synth_events(walk20()), r);
  expect_sane(r, "clean");
  EXPECT_GT(r.stats.steps, 12);
  EXPECT_EQ(r.stats.imu_nonfinite, 0);
}

struct Case {
  const char* name;
  Mutator mutate;
  bool healthy_at_end;
};

class NavigatorFault : public ::testing::TestWithParam<int> {};

const double kNan = std::numeric_limits<double>::quiet_NaN();
const double kInf = std::numeric_limits<double>::infinity();

const std::vector<Case>& cases() {
  static const std::vector<Case> c = {
      {"nan_acc_and_gyr_rows",
       [](Events& e) {
         int i = 0;
         for_imu_between(e, 1.0, 12.0, [&](hal::InputEvent& x) {
           if (++i % 7 == 0) x.imu.acc.y() = kNan;
           if (i % 11 == 0) x.imu.gyr.z() = kInf;
           if (i % 13 == 0) x.imu.acc = Vec3::Constant(-kInf);
         });
       },
       true},
      {"nan_magnetometer",
       [](Events& e) {
         for (auto& x : e)
           if (x.kind == hal::EventKind::kMag && x.mag.t_us % 3 == 0) x.mag.mag.x() = kNan;
       },
       true},
      {"saturated_axes_1s",
       [](Events& e) {
         // +-16 g and +-2000 dps full scale: a fall or a blow against a wall.
         for_imu_between(e, 8.0, 9.0, [](hal::InputEvent& x) {
           x.imu.acc = Vec3(16 * kGravity, -16 * kGravity, 16 * kGravity);
           x.imu.gyr = Vec3(2000 * kDegToRad, -2000 * kDegToRad, 2000 * kDegToRad);
         });
       },
       true},
      {"stuck_gyro_5s",
       [](Events& e) {
         Vec3 stuck = Vec3::Zero();
         bool have = false;
         for_imu_between(e, 6.0, 11.0, [&](hal::InputEvent& x) {
           if (!have) stuck = x.imu.gyr, have = true;
           x.imu.gyr = stuck;
         });
       },
       true},
      {"stuck_accelerometer_5s",
       [](Events& e) {
         Vec3 stuck = Vec3::Zero();
         bool have = false;
         for_imu_between(e, 6.0, 11.0, [&](hal::InputEvent& x) {
           if (!have) stuck = x.imu.acc, have = true;
           x.imu.acc = stuck;
         });
       },
       true},
      {"magnetometer_reads_zero",
       [](Events& e) {
         for (auto& x : e)
           if (x.kind == hal::EventKind::kMag) x.mag.mag = Vec3::Zero();
       },
       true},
      {"magnetometer_zero_from_start_then_recovers",
       [](Events& e) {
         const int64_t t0 = e.front().t_us();
         for (auto& x : e)
           if (x.kind == hal::EventKind::kMag && x.mag.t_us - t0 < 10'000'000)
             x.mag.mag = Vec3::Zero();
       },
       true},
      {"magnetic_disturbance_steel_door",
       [](Events& e) {
         const int64_t t0 = e.front().t_us();
         for (auto& x : e)
           if (x.kind == hal::EventKind::kMag && x.mag.t_us - t0 > 9'000'000 &&
               x.mag.t_us - t0 < 13'000'000)
             x.mag.mag += Vec3(180.0, -90.0, 40.0);
       },
       true},
      {"time_steps_backwards",
       [](Events& e) {
         // From 9 s on, every timestamp is 0.5 s earlier: one step back of the clock.
         const int64_t t0 = e.front().t_us();
         for (auto& x : e) {
           if (x.t_us() - t0 < 9'000'000) continue;
           x.imu.t_us -= 500'000;
           x.mag.t_us -= 500'000;
         }
       },
       true},
      {"time_jumps_forward_minutes",
       [](Events& e) {
         const int64_t t0 = e.front().t_us();
         for (auto& x : e) {
           if (x.t_us() - t0 < 9'000'000) continue;
           x.imu.t_us += 180'000'000;
           x.mag.t_us += 180'000'000;
         }
       },
       true},
      {"duplicated_timestamps",
       [](Events& e) {
         Events out;
         for (const auto& x : e) {
           out.push_back(x);
           if (x.kind == hal::EventKind::kImu) out.push_back(x);  // every sample twice
         }
         e.swap(out);
       },
       true},
      {"same_timestamp_for_a_second",
       [](Events& e) {
         int64_t frozen = 0;
         bool have = false;
         for_imu_between(e, 7.0, 8.0, [&](hal::InputEvent& x) {
           if (!have) frozen = x.imu.t_us, have = true;
           x.imu.t_us = frozen;
         });
       },
       true},
      {"flood_at_10x_rate",
       [](Events& e) {
         // 4 s of IMU samples at 1 kHz (each sample repeated 10 times, 1 ms apart).
         Events out;
         const int64_t t0 = e.front().t_us();
         for (const auto& x : e) {
           const int64_t s = x.t_us() - t0;
           if (x.kind == hal::EventKind::kImu && s >= 5'000'000 && s < 9'000'000) {
             for (int k = 0; k < 10; ++k) {
               hal::InputEvent y = x;
               y.imu.t_us = x.imu.t_us + 1000 * k;
               out.push_back(y);
             }
           } else {
             out.push_back(x);
           }
         }
         e.swap(out);
       },
       true},
      {"silent_imu_for_3s",
       [](Events& e) {
         Events out;
         const int64_t t0 = e.front().t_us();
         for (const auto& x : e) {
           const int64_t s = x.t_us() - t0;
           if (x.kind == hal::EventKind::kImu && s >= 8'000'000 && s < 11'000'000) continue;
           out.push_back(x);
         }
         e.swap(out);
       },
       true},
      {"accelerometer_only_no_gyro",
       [](Events& e) {
         for (auto& x : e)
           if (x.kind == hal::EventKind::kImu) x.imu.has_gyr = false;
       },
       false},
  };
  return c;
}

TEST_P(NavigatorFault, CompletesWithAUnitQuaternionAndAFinitePosition) {
  const Case& c = cases()[static_cast<std::size_t>(GetParam())];
  for (app::AttitudeKind kind : {app::AttitudeKind::kEkf, app::AttitudeKind::kComplementary}) {
    SCOPED_TRACE(kind == app::AttitudeKind::kEkf ? "ekf" : "complementary");
    Events evs = synth_events(walk20());
    c.mutate(evs);
    RunResult r;
    run(evs, r, kind);
    expect_sane(r, c.name, c.healthy_at_end);
    EXPECT_GT(r.stats.imu, 0);
  }
}

INSTANTIATE_TEST_SUITE_P(Faults, NavigatorFault,
                         ::testing::Range(0, static_cast<int>(cases().size())),
                         [](const ::testing::TestParamInfo<int>& i) {
                           return std::string(cases()[static_cast<std::size_t>(i.param)].name);
                         });

// The counters say what happened: NaN samples and time faults are counted, not silently fused.
TEST(NavigatorFaults, FaultsAreCounted) {
  Events evs = synth_events(walk20());
  int i = 0;
  for_imu_between(evs, 3.0, 5.0, [&](hal::InputEvent& x) {
    if (++i % 10 == 0) x.imu.acc.x() = kNan;
  });
  RunResult nan_run;
  run(evs, nan_run);
  EXPECT_GT(nan_run.stats.imu_nonfinite, 0);

  Events back = synth_events(walk20());
  const int64_t t0 = back.front().t_us();
  for (auto& x : back)
    if (x.t_us() - t0 >= 9'000'000) x.imu.t_us -= 500'000, x.mag.t_us -= 500'000;
  RunResult back_run;
  run(back, back_run);
  EXPECT_GT(back_run.stats.imu_time_rejected, 0);

  Events gap = synth_events(walk20());
  for (auto& x : gap)
    if (x.t_us() - t0 >= 9'000'000) x.imu.t_us += 180'000'000, x.mag.t_us += 180'000'000;
  RunResult gap_run;
  run(gap, gap_run);
  EXPECT_GE(gap_run.stats.imu_gaps, 1);
}

// Without an accelerometer there is no gravity to align to: the navigator accepts no sample and
// writes no track (docs/formats.md section 1.2 lets a recording lack gyr or mag, never acc). No
// crash, nothing non-finite.
TEST(NavigatorFaults, GyroOnlyInputIsRefusedWithoutACrash) {
  Events evs = synth_events(walk20());
  for (auto& x : evs)
    if (x.kind == hal::EventKind::kImu) x.imu.has_acc = false;
  RunResult r;
  run(evs, r);
  EXPECT_EQ(r.stats.imu, 0);
  EXPECT_EQ(r.sink.nonfinite, 0);
  EXPECT_TRUE(r.p.allFinite());
}

// Finite but absurd samples (|acc|, |gyr| ~1e300, a corrupted bus transfer decoded as double)
// pass an isfinite() check and would overflow in the filters, leaving the attitude quaternion NaN
// for the rest of the run: the navigator gates samples beyond the sensors' full scale as it gates
// non-finite ones.
TEST(NavigatorFaults, HugeFiniteSamplesKeepTheQuaternionUnit) {
  for (app::AttitudeKind kind : {app::AttitudeKind::kEkf, app::AttitudeKind::kComplementary}) {
    Events evs = synth_events(walk20());
    int i = 0;
    for_imu_between(evs, 4.0, 6.0, [&](hal::InputEvent& x) {
      if (++i % 5 == 0) x.imu.acc = Vec3(1e300, -1e300, 1e300);
      if (i % 9 == 0) x.imu.gyr = Vec3(-1e300, 1e300, 1e300);
    });
    RunResult r;
    run(evs, r, kind);
    expect_sane(r, "huge_finite_values");
  }
}

}  // namespace
}  // namespace hips::faults
