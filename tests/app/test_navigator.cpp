// The navigator over synthetic input: allocation-free per sample, robust to bad samples.
#include <gtest/gtest.h>

#include "tests/support/alloc_counter.hpp"

#include <atomic>
#include <cstdlib>
#include <new>
#include <random>
#include <vector>

#include "firmware/app/navigator.hpp"
#include "tests/estimation/test_support.hpp"

// Counts every heap allocation of this test binary.

namespace hips::app {
namespace {

class Rows final : public TrackSink {
 public:
  explicit Rows(std::size_t reserve) { rows.reserve(reserve); }
  void on_row(const TrackRow& r) override {
    if (rows.size() < rows.capacity()) rows.push_back(r);
  }
  void on_attitude(int64_t, const Quat& q) override { last_q = q; }
  std::vector<TrackRow> rows;
  Quat last_q = Quat::Identity();
};

// A walker going straight along +x at 1.7 steps/s after 5 s standing, 100 Hz, mag at 50 Hz.
class Walk {
 public:
  explicit Walk(uint64_t seed) : rng_(seed) {}
  hal::InputEvent next() {
    hal::InputEvent e;
    const double t = static_cast<double>(i_) * 0.01;
    if (mag_turn_) {
      mag_turn_ = false;
      e.kind = hal::EventKind::kMag;
      e.mag.t_us = i_ * 10000 - 5000;
      e.mag.mag = Vec3(0.0, 24.0, -41.6) + 0.3 * Vec3(n(), n(), n());
      return e;
    }
    e.kind = hal::EventKind::kImu;
    e.imu.t_us = i_ * 10000;
    const double av = t > 5.0 ? 2.2 * std::cos(2.0 * kPi * 1.7 * (t - 5.0)) : 0.0;
    e.imu.acc = Vec3(0.02 * n(), 0.02 * n(), kGravity + av + 0.02 * n());
    e.imu.gyr = Vec3(0.003, -0.002, 0.004) + 0.002 * Vec3(n(), n(), n());
    e.imu.has_acc = e.imu.has_gyr = true;
    ++i_;
    if (i_ % 2 == 0) mag_turn_ = true;
    return e;
  }

 private:
  double n() { return dist_(rng_); }
  std::mt19937_64 rng_;
  std::normal_distribution<double> dist_{0.0, 1.0};
  long i_ = 0;
  bool mag_turn_ = false;
};

TEST(Navigator, AllocatesNothingPerSampleAfterStartUp) {
  Rows rows(100000);
  estimation::NavigatorSettings s;
  StartPose start;
  start.heading_rad = 0.0;
  Navigator nav(s, AttitudeKind::kEkf, Quat::Identity(), start, &rows);
  Walk w(1);
  for (int i = 0; i < 1000; ++i) nav.on_event(w.next());
  const long before = hips::test::heap_allocations();
  for (int i = 0; i < 60000; ++i) nav.on_event(w.next());  // 6.7 minutes of input
  EXPECT_EQ(hips::test::heap_allocations() - before, 0);
  nav.finish();
  EXPECT_GT(nav.stats().steps, 500);
  EXPECT_TRUE(nav.attitude().healthy());
}

TEST(Navigator, WalksStraightAndCountsSteps) {
  Rows rows(100000);
  estimation::NavigatorSettings s;
  StartPose start;
  start.heading_rad = 0.0;
  Navigator nav(s, AttitudeKind::kEkf, Quat::Identity(), start, &rows);
  Walk w(2);
  for (int i = 0; i < 6500 * 3 / 2; ++i)
    nav.on_event(w.next());  // 65 s: 5 s still, 60 s walking (+ mag)
  nav.finish();
  EXPECT_NEAR(static_cast<double>(nav.stats().steps), 1.7 * 60.0, 2.0);
  EXPECT_NEAR(nav.pdr().p().y(), 0.0, 0.05 * nav.pdr().p().x());
  ASSERT_FALSE(rows.rows.empty());
  EXPECT_EQ(rows.rows.front().event, TrackEvent::kStart);
  EXPECT_EQ(rows.rows.back().event, TrackEvent::kEnd);
  EXPECT_TRUE(nav.stats().initialized_from_still);
}

// A walker on a circle: 5 s standing, then steps at 1.7 Hz turning at a steady 20 deg/s (the
// contacts at the vertical acceleration's maxima), 100 Hz, no compass. The pelvis covers a step
// from the mid-stance before its contact to the one after; a step's heading is averaged over as
// much of that as its recognition has seen: from the mid-stance before its contact (half a step
// before it) to the recognition (its row). Averaged from the last recognition instead, the
// window opens in the last step's second half and every step in a turn lags (docs/design.md).
TEST(Navigator, AStepsHeadingIsAveragedFromTheMidStanceBeforeItsContact) {
  constexpr double kCadence = 1.7, kRate = 20.0 * kDegToRad, kSpeed = 1.2, kStart = 5.0;
  Rows rows(100000);
  estimation::NavigatorSettings s;
  StartPose start;
  start.heading_rad = 0.0;
  Navigator nav(s, AttitudeKind::kEkf, Quat::Identity(), start, &rows);
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n(0.0, 1.0);
  for (long i = 0; i < 3500; ++i) {  // 35 s: 30 s walking, 600 deg of turn
    const double t = static_cast<double>(i) * 0.01;
    const bool walking = t > kStart;
    const double av = walking ? 2.2 * std::cos(2.0 * kPi * kCadence * (t - kStart)) : 0.0;
    hal::InputEvent e;
    e.kind = hal::EventKind::kImu;
    e.imu.t_us = i * 10000;
    // Body frame: the bounce, the centripetal pull toward the circle's centre, the turn.
    e.imu.acc = Vec3(0.0, walking ? kSpeed * kRate : 0.0, kGravity + av) +
                0.02 * Vec3(n(rng), n(rng), n(rng));
    e.imu.gyr = Vec3(0.0, 0.0, walking ? kRate : 0.0) + 0.002 * Vec3(n(rng), n(rng), n(rng));
    e.imu.has_acc = e.imu.has_gyr = true;
    nav.on_event(e);
  }
  nav.finish();
  // Each step's direction against the heading (turning steadily) in the middle of its window.
  double sum_err = 0.0;
  int n_steps = 0;
  const TrackRow* prev = nullptr;
  for (const TrackRow& r : rows.rows) {
    if (r.event != TrackEvent::kStep) continue;
    const double t = static_cast<double>(r.t_us) * 1e-6;
    if (prev && prev->t_us != r.t_us && r.steps > 6 && t > kStart + 1.0) {
      const double contact = kStart + std::floor((t - kStart) * kCadence) / kCadence;
      const double middle = 0.5 * (contact - 0.5 / kCadence + t);
      const double dir = std::atan2(r.y - prev->y, r.x - prev->x);
      sum_err += wrap_pi(dir - kRate * (middle - kStart));
      ++n_steps;
    }
    prev = &r;
  }
  ASSERT_GT(n_steps, 40);
  const double mean_err_deg = sum_err / n_steps * kRadToDeg;
  std::printf("steady turn: %d steps, mean direction minus the heading mid-window %.2f deg\n",
              n_steps, mean_err_deg);
  // From the last recognition the window opens (T/2 - lag) early: its middle half that, 1.1 deg
  // here. What is left is the contact's estimate (the low-pass's delay) and the samples.
  EXPECT_LT(std::abs(mean_err_deg), 0.5);
}

// A bout's first steps are held until the gait gate confirms it, standing as far as the
// activity knows: each gets the heading at its own contact (the middle of a step: from
// mid-stance to mid-stance), not at its recognition, which comes after the contact, when the
// pelvis has swung on or the walker turned (here a yaw excursion of 20 deg after every contact,
// gone by the next mid-stance, and one of -20 deg before it: the contact must not be taken early).
TEST(Navigator, AHeldStepsHeadingIsTheOneAtItsContact) {
  constexpr double kCadence = 1.7, kStart = 5.0, kBump = 20.0 * kDegToRad;
  constexpr double kPeriod = 1.0 / kCadence, kRise = 0.12;
  Rows rows(100000);
  estimation::NavigatorSettings s;
  StartPose start;
  start.heading_rad = 0.0;
  Navigator nav(s, AttitudeKind::kEkf, Quat::Identity(), start, &rows);
  std::mt19937_64 rng(11);
  std::normal_distribution<double> n(0.0, 1.0);
  for (long i = 0; i < 1500; ++i) {  // 15 s: 10 s walking straight along +x
    const double t = static_cast<double>(i) * 0.01;
    const bool walking = t > kStart;
    const double av = walking ? 2.2 * std::cos(2.0 * kPi * kCadence * (t - kStart)) : 0.0;
    // Yaw rate: up kBump over kRise from 0.04 s after each contact, back down over the next kRise;
    // the mirror image, down and back up, ending 0.04 s before the next contact.
    const double phase = walking ? std::fmod(t - kStart, kPeriod) : -1.0;
    const double since = walking ? phase - 0.04 : -1.0,
                 until = walking ? kPeriod - phase - 0.04 : -1.0;
    const double rate = since >= 0.0 && since < kRise           ? kBump / kRise
                        : since >= kRise && since < 2.0 * kRise ? -kBump / kRise
                        : until >= 0.0 && until < kRise         ? kBump / kRise
                        : until >= kRise && until < 2.0 * kRise ? -kBump / kRise
                                                                : 0.0;
    hal::InputEvent e;
    e.kind = hal::EventKind::kImu;
    e.imu.t_us = i * 10000;
    e.imu.acc = Vec3(0.0, 0.0, kGravity + av) + 0.02 * Vec3(n(rng), n(rng), n(rng));
    e.imu.gyr = Vec3(0.0, 0.0, rate) + 0.002 * Vec3(n(rng), n(rng), n(rng));
    e.imu.has_acc = e.imu.has_gyr = true;
    nav.on_event(e);
  }
  nav.finish();
  std::vector<double> held_deg;
  double px = 0.0, py = 0.0;
  int64_t first_t = -1;
  for (const TrackRow& r : rows.rows) {
    if (r.event != TrackEvent::kStep) continue;
    if (first_t < 0) first_t = r.t_us;
    if (r.t_us == first_t) held_deg.push_back(std::atan2(r.y - py, r.x - px) * kRadToDeg);
    px = r.x;
    py = r.y;
  }
  ASSERT_GE(held_deg.size(), 2U);
  for (std::size_t k = 0; k < held_deg.size(); ++k) {
    std::printf("held step %zu: direction %.2f deg\n", k + 1, held_deg[k]);
    EXPECT_LT(std::abs(held_deg[k]), 3.0) << "held step " << k + 1;
  }
}

// A unit worn with its sensor x axis down (no mounting configured): the body x axis, whose
// heading is the walking direction, would be vertical. The navigator levels the body frame at
// the first sample; the straight walk stays straight, its steps and distance unchanged.
TEST(Navigator, SensorWornXDownIsLevelledAndStillWalksStraight) {
  const Mat3 R_bs = Eigen::AngleAxisd(0.5 * kPi, Vec3::UnitY()).toRotationMatrix();  // x_s -> -z_b
  auto to_sensor = [&](hal::InputEvent e) {
    if (e.kind == hal::EventKind::kImu) {
      e.imu.acc = R_bs.transpose() * e.imu.acc;
      e.imu.gyr = R_bs.transpose() * e.imu.gyr;
    } else if (e.kind == hal::EventKind::kMag) {
      e.mag.mag = R_bs.transpose() * e.mag.mag;
    }
    return e;
  };
  auto walk = [&](bool rotated, Navigator& nav) {
    Walk w(3);
    for (int i = 0; i < 6500 * 3 / 2; ++i) nav.on_event(rotated ? to_sensor(w.next()) : w.next());
    nav.finish();
  };
  Rows ra(100000), rb(100000);
  estimation::NavigatorSettings s;
  Navigator upright(s, AttitudeKind::kEkf, Quat::Identity(), StartPose{}, &ra);
  walk(false, upright);
  Navigator x_down(s, AttitudeKind::kEkf, Quat::Identity(), StartPose{}, &rb);
  walk(true, x_down);
  EXPECT_FALSE(upright.stats().mount_levelled);
  EXPECT_TRUE(x_down.stats().mount_levelled);
  EXPECT_EQ(x_down.stats().steps, upright.stats().steps);
  EXPECT_NEAR(x_down.stats().distance_m, upright.stats().distance_m,
              0.01 * upright.stats().distance_m);
  // Straight: the end lies a walk's length from the start (a vertical x axis scatters the
  // steps' directions and the end comes out far short of that).
  EXPECT_GT(x_down.pdr().p().norm(), 0.97 * x_down.stats().distance_m);
  EXPECT_GT(upright.pdr().p().norm(), 0.97 * upright.stats().distance_m);
}

// Faults on the input: each must be rejected and counted, and the estimate must recover.
TEST(Navigator, SurvivesBadSamples) {
  Rows rows(100000);
  estimation::NavigatorSettings s;
  StartPose start;
  start.heading_rad = 0.0;
  Navigator nav(s, AttitudeKind::kEkf, Quat::Identity(), start, &rows);
  Walk w(3);
  for (int i = 0; i < 3000; ++i) nav.on_event(w.next());
  hal::InputEvent e = w.next();
  while (e.kind != hal::EventKind::kImu) e = w.next();
  const int64_t t = e.imu.t_us;
  // NaN and infinity
  hal::InputEvent bad = e;
  bad.imu.acc.x() = std::nan("");
  bad.imu.gyr.z() = std::numeric_limits<double>::infinity();
  nav.on_event(bad);
  // time backwards and duplicated
  bad = e;
  bad.imu.t_us = t - 500000;
  nav.on_event(bad);
  nav.on_event(e);
  nav.on_event(e);
  // saturated axes and a stuck gyro
  bad = e;
  for (int k = 0; k < 50; ++k) {
    bad.imu.t_us = t + 10000 * (k + 1);
    bad.imu.acc = Vec3(156.9, -156.9, 156.9);
    bad.imu.gyr = Vec3(34.9, 34.9, 34.9);
    nav.on_event(bad);
  }
  // magnetometer reading zero
  hal::InputEvent m;
  m.kind = hal::EventKind::kMag;
  m.mag.t_us = t + 600000;
  m.mag.mag = Vec3::Zero();
  nav.on_event(m);
  // a jump forward by 3 minutes, then a flood at 10x the rate
  bad = e;
  bad.imu.t_us = t + 180000000;
  nav.on_event(bad);
  for (int k = 0; k < 1000; ++k) {
    bad.imu.t_us += 1000;
    nav.on_event(bad);
  }
  const auto& st = nav.stats();
  EXPECT_GE(st.imu_nonfinite, 1);
  EXPECT_GE(st.imu_time_rejected, 2);
  EXPECT_GE(st.imu_gaps, 1);
  EXPECT_TRUE(nav.attitude().healthy());
  EXPECT_NEAR(nav.q_ws().norm(), 1.0, 1e-9);
  EXPECT_TRUE(test::symmetric_positive_definite<2>(nav.pdr().P()));
  EXPECT_TRUE(nav.pdr().p().allFinite());
}

}  // namespace
}  // namespace hips::app
