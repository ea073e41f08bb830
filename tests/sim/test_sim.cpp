// What the simulator claims is true: physics at rest and in walking, path and step truth, the
// magnetic scenarios, RFID lobes, determinism and the recording's format.
#include <gtest/gtest.h>

#include "tests/support/scratch.hpp"

#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "firmware/estimation/rotation.hpp"
#include "hal/playback/recording_reader.hpp"
#include "hal/playback/recording_writer.hpp"
#include "tests/sim/sim_test_support.hpp"
#include "tools/sim/sim.hpp"

namespace hips::sim {
namespace {

struct Events {
  std::vector<ImuSample> imu;
  std::vector<MagSample> mag;
  std::vector<TagRead> tags;
  std::vector<Annotation> notes;
  hal::RecordingStats stats;
};

std::string temp_path(const std::string& name) { return hips::test::scratch_path("sim_" + name); }

WalkResult run(const ScenarioOptions& opt, const std::string& path) {
  hal::RecordingWriter w;
  std::string err;
  EXPECT_TRUE(w.open(path, recording_metadata(opt), &err)) << err;
  WalkResult r = simulate(opt, w);
  w.close();
  EXPECT_TRUE(r.ok) << r.error;
  return r;
}

Events read_events(const std::string& path) {
  Events ev;
  hal::RecordingReader rd(path, nullptr);
  EXPECT_TRUE(rd.ok()) << rd.error();
  hal::InputEvent e;
  while (rd.next(e)) {
    switch (e.kind) {
      case hal::EventKind::kImu: ev.imu.push_back(e.imu); break;
      case hal::EventKind::kMag: ev.mag.push_back(e.mag); break;
      case hal::EventKind::kTag: ev.tags.push_back(e.tag); break;
      case hal::EventKind::kAnnotation: ev.notes.push_back(e.note); break;
    }
  }
  ev.stats = rd.stats();
  return ev;
}

// Truth interpolated at t_us (linear position, slerp attitude).
TruthSample truth_at(const std::vector<TruthSample>& tr, int64_t t_us) {
  if (t_us <= tr.front().t_us) return tr.front();
  if (t_us >= tr.back().t_us) return tr.back();
  std::size_t i = static_cast<std::size_t>((t_us - tr.front().t_us) / 100000);
  while (i + 1 < tr.size() && tr[i + 1].t_us <= t_us) ++i;
  while (i > 0 && tr[i].t_us > t_us) --i;
  const TruthSample& a = tr[i];
  const TruthSample& b = tr[i + 1];
  const double f = static_cast<double>(t_us - a.t_us) / static_cast<double>(b.t_us - a.t_us);
  TruthSample s = a;
  s.t_us = t_us;
  s.p = a.p + f * (b.p - a.p);
  s.q_ws = a.q_ws.slerp(f, b.q_ws);
  return s;
}

// RMS (deg) of the raw compass heading error: the measured field rotated into the world by the
// TRUE attitude should point to magnetic north (+y); its horizontal angle from +y is the error a
// compass would make.
std::vector<double> compass_errors_deg(const Events& ev, const WalkResult& r) {
  std::vector<double> out;
  for (const auto& m : ev.mag) {
    const TruthSample s = truth_at(r.truth, m.t_us);
    const Vec3 mw = s.q_ws * m.mag;
    out.push_back(std::fabs(std::atan2(mw.x(), mw.y())) * kRadToDeg);
  }
  return out;
}

double compass_error_rms_deg(const Events& ev, const WalkResult& r) {
  const auto e = compass_errors_deg(ev, r);
  double sum = 0.0;
  for (double x : e) sum += x * x;
  return e.empty() ? 0.0 : std::sqrt(sum / static_cast<double>(e.size()));
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1))];
}

TEST(SimRest, AccelerometerIsGravityAndGyroMeanIsTheDrawnBias) {
  const ScenarioOptions opt = straight(3, 1.0);
  const std::string path = temp_path("rest.csv");
  const WalkResult r = run(opt, path);
  const Events ev = read_events(path);
  const SensorErrors& e = r.errors;
  ASSERT_GT(e.gyro_bias_rps.norm(), 1e-4);  // a real bias was drawn
  // The first 4 s of the 5 s standstill.
  Vec3 acc_sum = Vec3::Zero(), gyr_sum = Vec3::Zero();
  long n = 0;
  for (const auto& s : ev.imu) {
    if (s.t_us > r.t0_us + 4000000) break;
    acc_sum += s.acc;
    gyr_sum += s.gyr;
    ++n;
  }
  ASSERT_GT(n, 350);
  const Vec3 acc_mean = acc_sum / static_cast<double>(n);
  const Vec3 gyr_mean = gyr_sum / static_cast<double>(n);
  // Noise of the mean: sigma/sqrt(n); bias random walk over 4 s: 2e-5*2.
  const double gyr_tol = 4.0 * e.gyro_noise * std::sqrt(e.imu_rate_hz / static_cast<double>(n)) +
                         4.0 * e.gyro_bias_rw * 2.0 + 2e-6;
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(gyr_mean[i], e.gyro_bias_rps[i], gyr_tol) << "axis " << i;
  // The accelerometer reads R^T [0,0,g] through its scale and bias.
  const Vec3 f_true = r.truth.front().q_ws.conjugate() * Vec3(0.0, 0.0, kGravity);
  const double acc_tol =
      4.0 * e.acc_noise * std::sqrt(e.imu_rate_hz / static_cast<double>(n)) + 1e-4;
  for (int i = 0; i < 3; ++i)
    EXPECT_NEAR(acc_mean[i], (1.0 + e.acc_scale[i]) * f_true[i] + e.acc_bias[i], acc_tol)
        << "axis " << i;
  // And the norm is g within what bias and scale allow.
  EXPECT_NEAR(acc_mean.norm(), kGravity,
              e.acc_bias.norm() + e.acc_scale.cwiseAbs().maxCoeff() * kGravity + 1e-3);
  // The unit is mounted tilted by a few degrees: the reading is not exactly along z.
  EXPECT_LT(std::acos(f_true.z() / kGravity) * kRadToDeg, 6.0);
}

TEST(SimRest, IdealSensorsAtRestReadExactlyGravity) {
  ScenarioOptions opt = straight(5, 1.0);
  opt.use_given_errors = true;
  opt.errors = SensorErrors::ideal();
  const std::string path = temp_path("rest_ideal.csv");
  const WalkResult r = run(opt, path);
  const Events ev = read_events(path);
  for (const auto& s : ev.imu) {
    if (s.t_us > r.t0_us + 4000000) break;
    EXPECT_NEAR(s.acc.norm(), kGravity, 2e-5);
    EXPECT_LT(s.gyr.norm(), 2e-6);
  }
}

TEST(SimStraight, PathLengthAndDisplacementAreTheCommandedLength) {
  const std::string path = temp_path("straight_len.csv");
  const WalkResult r = run(straight(7, 1.2), path);
  EXPECT_NEAR(r.path_length_m, 30.0, 1e-9);
  const TruthSample& a = r.truth.front();
  const TruthSample& b = r.truth.back();
  EXPECT_NEAR(std::hypot(b.p.x() - a.p.x(), b.p.y() - a.p.y()), 30.0, 1e-6);
  ASSERT_EQ(r.checkpoints.size(), 2u);
  EXPECT_NEAR(r.checkpoints[1].x - r.checkpoints[0].x, 30.0, 1e-3);
  // 5 s standstill, walk, 5 s standstill.
  for (const auto& s : r.truth) {
    if (s.t_us - r.t0_us < 5000000) {
      EXPECT_NEAR(s.p.x(), a.p.x(), 1e-9);
    }
    if (r.truth.back().t_us - s.t_us < 5000000) {
      EXPECT_NEAR(s.p.x(), b.p.x(), 1e-9);
    }
  }
  // The truth's 10 Hz path never goes backwards by more than the gait surge allows.
  EXPECT_GT(r.duration_s, 30.0 / 1.2 + 10.0);
}

TEST(SimStraight, TrueStepCountIsDistanceOverStepLengthWithinOne) {
  for (double v : {0.5, 0.8, 1.2, 1.5}) {
    const std::string path = temp_path("straight_steps.csv");
    const WalkResult r = run(straight(11, v), path);
    const double expected = 30.0 / r.step_length_m;
    EXPECT_NEAR(static_cast<double>(r.true_steps), expected, 1.0) << "v=" << v;
    EXPECT_EQ(r.truth.back().steps, r.true_steps);
    // s = step_coeff sqrt(v), cadence = v / s
    EXPECT_NEAR(r.step_length_m, r.walker.step_coeff * std::sqrt(v), 1e-12);
  }
}

TEST(SimGait, StepTimesVaryAFewPercentAndMatchTheTruthCount) {
  const WalkResult r = run(straight(14, 1.2), temp_path("steptimes.csv"));
  ASSERT_EQ(static_cast<long>(r.step_t_us.size()), r.true_steps);
  // Cruise steps (skip 4 at each end: the ramps).
  std::vector<double> dt;
  for (std::size_t i = 5; i + 4 < r.step_t_us.size(); ++i)
    dt.push_back(static_cast<double>(r.step_t_us[i] - r.step_t_us[i - 1]) * 1e-6);
  ASSERT_GT(dt.size(), 20u);
  double mean = 0.0, var = 0.0;
  for (double x : dt) mean += x;
  mean /= static_cast<double>(dt.size());
  for (double x : dt) var += (x - mean) * (x - mean);
  const double cv = std::sqrt(var / static_cast<double>(dt.size())) / mean;
  // cadence f = sqrt(v) / step_coeff
  EXPECT_NEAR(1.0 / mean, std::sqrt(1.2) / r.walker.step_coeff, 0.05);
  EXPECT_GT(cv, 0.005);
  EXPECT_LT(cv, 0.06);
  // The truth's step column counts the same contacts.
  for (const auto& s : r.truth) {
    long n = 0;
    for (int64_t t : r.step_t_us) n += (t <= s.t_us) ? 1 : 0;
    EXPECT_EQ(s.steps, n);
  }
}

// Per walk of an office route (truth moving between stops): the distance walked from setting
// off to the first contact, in cruise steps, and the highest the waist gets above its standing
// height (m).
struct SetOff {
  double min_first_step = 1e9, max_first_step = 0.0, max_rise_m = -1e9;
};
// A short office route (rooms, U-turns, turns on the spot: many walks) of a walker of Weinberg K.
ScenarioOptions office_walks(uint64_t seed, double speed_mps, double walker_k, bool stand_upright) {
  ScenarioOptions o;
  o.scenario = Scenario::kOffice;
  o.seed = seed;
  o.speed_mps = speed_mps;
  o.duration_scale = 0.3;
  o.walker_k = walker_k;
  o.stand_upright = stand_upright;
  return o;
}

SetOff set_off_figures(bool stand_upright) {
  const WalkResult r = run(office_walks(1000, 1.4, 0.48, stand_upright), temp_path("setoff.csv"));
  const double stand_z = r.truth.front().p.z();
  SetOff f;
  std::size_t next_contact = 0;
  for (std::size_t i = 1; i < r.truth.size(); ++i) {
    f.max_rise_m = std::max(f.max_rise_m, r.truth[i].p.z() - stand_z);
    const bool sets_off = (r.truth[i].p - r.truth[i - 1].p).head<2>().norm() > 1e-4 &&
                          (i < 2 || (r.truth[i - 1].p - r.truth[i - 2].p).head<2>().norm() <= 1e-4);
    if (!sets_off) continue;
    while (next_contact < r.step_t_us.size() && r.step_t_us[next_contact] < r.truth[i - 1].t_us)
      ++next_contact;
    if (next_contact == r.step_t_us.size()) break;
    const Vec3 d = truth_at(r.truth, r.step_t_us[next_contact]).p - r.truth[i - 1].p;
    const double steps = d.head<2>().norm() / r.step_length_m;
    f.min_first_step = std::min(f.min_first_step, steps);
    f.max_first_step = std::max(f.max_first_step, steps);
  }
  return f;
}

// Standing upright is the inverted pendulum's top: the legs are straight, the feet side by side.
// A walk sets off from there (mid-stance), so its first contact comes half a step's phase later,
// and the bounce lowers the waist from its standing height, never above it. Without it the gait
// phase runs on from where the last walk stopped (a "contact" after a centimetre on some walks,
// most of a step on others) and the waist rises above its standing height at every mid-stance.
TEST(SimGait, AStandingWalkerSetsOffFromMidStance) {
  const SetOff upright = set_off_figures(true);
  const SetOff carried = set_off_figures(false);
  std::printf(
      "first contact after %.2f-%.2f steps (phase carried over: %.2f-%.2f); waist at most "
      "%.1f mm above standing (%.1f)\n",
      upright.min_first_step, upright.max_first_step, carried.min_first_step,
      carried.max_first_step, 1e3 * upright.max_rise_m, 1e3 * carried.max_rise_m);
  // Half a step's phase, while speeding up: ~0.3 of a cruise step (never a centimetre, never
  // most of a step).
  EXPECT_GT(upright.min_first_step, 0.2);
  EXPECT_LT(upright.max_first_step, 0.6);
  EXPECT_LT(upright.max_rise_m, 0.002);  // the heel strike's millimetre at most
  // What the property rules out does happen without it.
  EXPECT_TRUE(carried.min_first_step < 0.2 || carried.max_first_step > 0.6);
  EXPECT_GT(carried.max_rise_m, 0.02);
}

// The deepest the waist lowers again, after a walk's last contact, on its way up to standing (m),
// over the walks of a slow walker's office route (no heel strike: its bump would fall back).
double lowest_after_last_contact(bool stand_upright) {
  ScenarioOptions o = office_walks(1183, 0.34, 0.54, stand_upright);
  o.heel_strike_gain = 0.0;
  const WalkResult r = run(o, temp_path("termination.csv"));
  double deepest = 0.0, highest = -1e9;
  std::size_t contact = 0;
  bool after_last = false;
  for (std::size_t i = 1; i < r.truth.size(); ++i) {
    const bool moving = (r.truth[i].p - r.truth[i - 1].p).head<2>().norm() > 1e-4;
    while (contact < r.step_t_us.size() && r.step_t_us[contact] <= r.truth[i].t_us) {
      ++contact;
      highest = -1e9;  // a contact: the waist's fall is caught, the search starts again
      after_last = true;
    }
    if (!after_last) continue;
    highest = std::max(highest, r.truth[i].p.z());
    // Only the stretch from the last contact to the stand counts: a contact follows the others.
    const bool contact_ahead =
        contact < r.step_t_us.size() && r.step_t_us[contact] < r.truth[i].t_us + 2000000 && moving;
    if (!contact_ahead) deepest = std::max(deepest, highest - r.truth[i].p.z());
    if (!moving) after_last = false;
  }
  return deepest;
}

// Standing is the pendulum's top, so a walk ends at a mid-stance as it sets off from one: past
// mid-stance, still going forward, the waist lowers onto the other leg, which must take the
// weight (a contact) before the walker stands up straight. The walker paces its bout to arrive
// with its feet side by side: after the last contact the waist only rises. Without it a walk
// stops at whatever phase it reaches: on some walks the waist lowers by a third of a step's
// bounce and stands up again without a contact (a step any detector sees and the truth lacks:
// 5 mm on this route). (With the phase carried over, the bounce is centred on the standing
// height: the waist comes down to it from every mid-stance; printed for comparison.)
TEST(SimGait, AStandingWalkerStopsAtMidStance) {
  const double upright = lowest_after_last_contact(true);
  const double carried = lowest_after_last_contact(false);
  std::printf(
      "after the last contact the waist lowers again by at most %.2f mm (phase carried "
      "over: %.2f mm)\n",
      1e3 * upright, 1e3 * carried);
  EXPECT_LT(upright, 0.0005);
}

TEST(SimStraight, StepCountIsMonotonicAndZeroWhileStanding) {
  const WalkResult r = run(straight(12, 1.0), temp_path("steps_mono.csv"));
  long prev = 0;
  for (const auto& s : r.truth) {
    EXPECT_GE(s.steps, prev);
    prev = s.steps;
    if (s.t_us - r.t0_us < 5000000) {
      EXPECT_EQ(s.steps, 0);
    }
  }
}

TEST(SimKinematics, GyroIntegratesToTheTruthHeadingChangeOfACorner) {
  ScenarioOptions opt;
  opt.scenario = Scenario::kCustom;
  opt.seed = 21;
  opt.speed_mps = 1.3;
  opt.use_given_errors = true;
  opt.errors = SensorErrors::ideal();
  opt.errors.mount_tilt_rad = Vec3(3.0 * kDegToRad, -2.0 * kDegToRad, 0.0);  // tilt is fine
  Waypoint a, b, c;
  b.x = 10.0;
  c.x = 10.0;
  c.y = 8.0;
  opt.custom = {a, b, c};
  const std::string path = temp_path("corner.csv");
  const WalkResult r = run(opt, path);
  const Events ev = read_events(path);
  ASSERT_GT(ev.imu.size(), 1000u);
  Quat q = r.truth.front().q_ws;
  for (std::size_t i = 1; i < ev.imu.size(); ++i) {
    const double dt = static_cast<double>(ev.imu[i].t_us - ev.imu[i - 1].t_us) * 1e-6;
    // midpoint rate over the interval
    q = q * estimation::quat_exp(0.5 * (ev.imu[i].gyr + ev.imu[i - 1].gyr) * dt);
  }
  const double h_truth_change = heading_of(r.truth.back().q_ws) - heading_of(r.truth.front().q_ws);
  EXPECT_NEAR(h_truth_change * kRadToDeg, 90.0, 0.01);  // at rest: no pelvis yaw
  const double h_gyro_change = wrap_pi(heading_of(q) - heading_of(r.truth.front().q_ws));
  EXPECT_NEAR(h_gyro_change * kRadToDeg, h_truth_change * kRadToDeg, 0.5);
  // the whole attitude, not just heading
  EXPECT_LT(estimation::quat_log(q.conjugate() * r.truth.back().q_ws).norm() * kRadToDeg, 0.5);
}

TEST(SimKinematics, StrapdownOfIdealSensorsLandsOnTheTruth) {
  // Ideal sensors: a strapdown integration (attitude from the gyro, gravity removed from the
  // rotated specific force) must land on the truth, which checks that gyro, accelerometer, gravity
  // and the truth are one consistent motion. Convention of the simulated chips: a sample at t is
  // the average over the sample period centred at t.
  ScenarioOptions opt = straight(23, 1.0);
  opt.use_given_errors = true;
  opt.errors = SensorErrors::ideal();
  opt.errors.mount_tilt_rad = Vec3(-2.0 * kDegToRad, 3.5 * kDegToRad, 0.0);
  const std::string path = temp_path("strapdown.csv");
  const WalkResult r = run(opt, path);
  const Events ev = read_events(path);
  const double T = 1.0 / opt.errors.imu_rate_hz;
  Strapdown sd{r.truth.front().q_ws, Vec3::Zero(), r.truth.front().p};
  const Quat& q = sd.q;  // attitude at the start of the current sample window
  const Vec3 &v = sd.v, &p = sd.p;
  double max_dev = 0.0;
  std::size_t j = 0;
  for (const auto& s : ev.imu) {
    sd.step(s, T);
    // compare with the truth at the end of this window
    const int64_t t_end = s.t_us + static_cast<int64_t>(std::llround(0.5 * T * 1e6));
    while (j + 1 < r.truth.size() && r.truth[j + 1].t_us <= t_end) ++j;
    if (std::llabs(r.truth[j].t_us - t_end) < 200)
      max_dev = std::max(max_dev, (p - r.truth[j].p).norm());
  }
  EXPECT_LT(max_dev, 0.01);  // 1 cm over a 30 m walk
  EXPECT_LT((p - r.truth.back().p).norm(), 0.01);
  EXPECT_LT(v.norm(), 0.002);
  EXPECT_LT(estimation::quat_log(q.conjugate() * r.truth.back().q_ws).norm() * kRadToDeg, 0.05);
}

TEST(SimKinematics, VerticalSpecificForceAveragesGOverGaitCycles) {
  ScenarioOptions opt = straight(31, 1.2);
  opt.use_given_errors = true;
  opt.errors = SensorErrors::ideal();
  const std::string path = temp_path("vertical.csv");
  const WalkResult r = run(opt, path);
  const Events ev = read_events(path);
  // From the 6th to the 26th contact (10 full gait cycles of two steps) in full walk.
  int64_t t_a = 0, t_b = 0;
  for (const auto& s : r.truth) {
    if (t_a == 0 && s.steps >= 6) t_a = s.t_us;
    if (t_b == 0 && s.steps >= 26) t_b = s.t_us;
  }
  ASSERT_GT(t_b, t_a);
  double sum = 0.0, lo = 1e9, hi = -1e9;
  long n = 0;
  for (const auto& s : ev.imu) {
    if (s.t_us < t_a || s.t_us >= t_b) continue;
    const double fz = (truth_at(r.truth, s.t_us).q_ws * s.acc).z();
    sum += fz;
    lo = std::min(lo, fz);
    hi = std::max(hi, fz);
    ++n;
  }
  ASSERT_GT(n, 500);
  EXPECT_NEAR(sum / static_cast<double>(n), kGravity, 0.08);
  // and it is a real gait signal: several m/s^2 peak to peak at 1.2 m/s
  EXPECT_GT(hi - lo, 4.0);
  EXPECT_LT(hi - lo, 20.0);
}

TEST(SimGait, StepFrequencyShowsInTheVerticalAcceleration) {
  // Count upward crossings of g + 1 m/s^2 in the vertical specific force over the cruise of a
  // 1.0 m/s walk: about one per step (the signal a step detector sees).
  ScenarioOptions opt = straight(41, 1.0);
  const std::string path = temp_path("cadence.csv");
  const WalkResult r = run(opt, path);
  const Events ev = read_events(path);
  const int64_t t_a = r.t0_us + 8000000,
                t_b = r.t0_us + static_cast<int64_t>((r.duration_s - 8.0) * 1e6);
  long crossings = 0;
  bool above = true;
  for (const auto& s : ev.imu) {
    if (s.t_us < t_a || s.t_us > t_b) continue;
    const double fz = (truth_at(r.truth, s.t_us).q_ws * s.acc).z();
    if (!above && fz > kGravity + 1.0) {
      ++crossings;
      above = true;
    } else if (above && fz < kGravity - 0.5) {
      above = false;
    }
  }
  const long steps = truth_at(r.truth, t_b).steps - truth_at(r.truth, t_a).steps;
  EXPECT_NEAR(static_cast<double>(crossings), static_cast<double>(steps), 2.0);
}

TEST(SimRecording, SameSeedSameBytesAndDifferentSeedDiffers) {
  ScenarioOptions opt;
  opt.scenario = Scenario::kOffice;
  opt.seed = 5;
  opt.duration_scale = 0.15;
  opt.tags = TagSet::kAll;
  const std::string d1 = temp_path("det1");
  const std::string d2 = temp_path("det2");
  ::mkdir(d1.c_str(), 0777);
  ::mkdir(d2.c_str(), 0777);
  std::string err;
  WalkResult r1, r2;
  ASSERT_TRUE(write_walk(opt, d1, &r1, &err)) << err;
  ASSERT_TRUE(write_walk(opt, d2, &r2, &err)) << err;
  for (const char* f :
       {"/recording.csv", "/checkpoints.csv", "/truth.csv", "/tags.csv", "/steps.csv"}) {
    const std::string a = hips::test::slurp(d1 + f), b = hips::test::slurp(d2 + f);
    EXPECT_FALSE(a.empty()) << f;
    EXPECT_TRUE(a == b) << f << " differs between two runs of one seed";
  }
  opt.seed = 6;
  ASSERT_TRUE(write_walk(opt, d2, &r2, &err)) << err;
  EXPECT_FALSE(hips::test::slurp(d1 + "/recording.csv") ==
               hips::test::slurp(d2 + "/recording.csv"));
}

TEST(SimRecording, TagsChangeNothingButTheTagRows) {
  ScenarioOptions opt;
  opt.scenario = Scenario::kRingCorridor;
  opt.seed = 9;
  opt.duration_scale = 0.25;
  const std::string p1 = temp_path("notags.csv"), p2 = temp_path("tags.csv");
  run(opt, p1);
  opt.tags = TagSet::kAll;
  const WalkResult r = run(opt, p2);
  EXPECT_GT(r.tag_rows, 10);
  auto strip = [](const std::string& text) {
    std::stringstream in(text), out;
    std::string line;
    while (std::getline(in, line))
      if (line.find(",tag,") == std::string::npos) out << line << '\n';
    return out.str();
  };
  EXPECT_TRUE(strip(hips::test::slurp(p1)) == strip(hips::test::slurp(p2)));
}

TEST(SimRecording, FormatTimestampsRatesAndMetadata) {
  ScenarioOptions opt;
  opt.scenario = Scenario::kRingCorridor;
  opt.seed = 2;
  opt.duration_scale = 0.2;
  opt.tags = TagSet::kCorners;
  const std::string path = temp_path("format.csv");
  const WalkResult r = run(opt, path);
  hal::RecordingReader rd(path, nullptr);
  ASSERT_TRUE(rd.ok());
  ASSERT_NE(rd.meta("sim-seed"), nullptr);
  EXPECT_EQ(*rd.meta("sim-seed"), "2");
  ASSERT_NE(rd.meta("start"), nullptr);
  double sx = 0, sy = 0, sh = 0;
  ASSERT_EQ(std::sscanf(rd.meta("start")->c_str(), "%lf,%lf,%lf", &sx, &sy, &sh), 3);
  EXPECT_NEAR(sx, r.start_x, 1e-3);
  EXPECT_NEAR(sy, r.start_y, 1e-3);
  EXPECT_NEAR(sh, r.start_heading_deg, 1e-2);
  ASSERT_NE(rd.meta("device"), nullptr);
  EXPECT_EQ(rd.meta("device")->rfind("hips-sim", 0), 0u);
  // Every row well formed and in order; acc and gyr always paired.
  const Events ev = read_events(path);
  EXPECT_EQ(ev.stats.rows_bad, 0);
  EXPECT_EQ(ev.stats.rows_backwards, 0);
  EXPECT_EQ(ev.stats.acc_rows, ev.stats.gyr_rows);
  EXPECT_EQ(ev.stats.imu_samples, r.imu_rows);
  int64_t prev = INT64_MIN;
  for (const auto& s : ev.imu) {
    EXPECT_TRUE(s.has_acc && s.has_gyr);
    EXPECT_GE(s.t_us, prev);
    prev = s.t_us;
  }
  // IMU ~104 Hz with drops ~0.2 %, mag 80 Hz.
  // (The chips' oscillators are off by up to 1 %: the drawn ODR errors.)
  EXPECT_LE(std::fabs(r.errors.imu_odr_error), 0.01);
  EXPECT_NE(r.errors.imu_odr_error, 0.0);
  const double imu_rate = 104.0 * (1.0 + r.errors.imu_odr_error);
  const double imu_hz = static_cast<double>(ev.imu.size()) / r.duration_s;
  EXPECT_NEAR(imu_hz, imu_rate * (1.0 - 0.002), 0.3);
  EXPECT_NEAR(static_cast<double>(ev.mag.size()) / r.duration_s,
              80.0 * (1.0 + r.errors.mag_odr_error), 0.1);
  // The logged IMU instants scatter around the true sampling grid by the jitter (300 us), not more.
  const double period_us = 1e6 / imu_rate;
  for (const auto& s : ev.imu) {
    const double k = std::round(static_cast<double>(s.t_us - r.t0_us) / period_us);
    EXPECT_LE(std::fabs(static_cast<double>(s.t_us - r.t0_us) - k * period_us), 301.0);
  }
  // One evt row per checkpoint.
  EXPECT_EQ(ev.notes.size(), r.checkpoints.size());
}

TEST(SimRfid, TagReadsHappenOnlyInsideLobesAndEveryTagIsRead) {
  ScenarioOptions opt;
  opt.scenario = Scenario::kRingCorridor;
  opt.seed = 4;
  opt.duration_scale = 0.35;  // at least one full lap
  opt.tags = TagSet::kAll;
  const std::string path = temp_path("rfid.csv");
  const WalkResult r = run(opt, path);
  ASSERT_EQ(r.tags.size(), 9u);
  const Events ev = read_events(path);
  ASSERT_GT(ev.tags.size(), 50u);
  std::vector<int> reads(r.tags.size(), 0);
  for (const auto& t : ev.tags) {
    std::size_t k = 0;
    while (k < r.tags.size() && r.tags[k].epc != t.epc.view()) ++k;
    ASSERT_LT(k, r.tags.size()) << "read of an unknown EPC " << t.epc.view();
    ++reads[k];
    const TruthSample s = truth_at(r.truth, t.t_us);
    // The reader's timestamp jitter (2 ms) moves the walker by < 5 mm; test a slightly
    // shrunk/grown lobe to stay exact: never read outside the lobe grown by 2 cm.
    TagSite grown = r.tags[k];
    const double f = grown.facing_deg * kDegToRad;
    const double cx = grown.x + 0.5 * grown.range_m * std::cos(f),
                 cy = grown.y + 0.5 * grown.range_m * std::sin(f);
    EXPECT_LE(std::hypot(s.p.x() - cx, s.p.y() - cy), 0.5 * grown.range_m + 0.02) << t.epc.view();
    ASSERT_TRUE(std::isfinite(t.rssi_dbm));
    EXPECT_LT(t.rssi_dbm, -30.0);
    EXPECT_GT(t.rssi_dbm, -85.0);
    EXPECT_EQ(t.antenna, 1);
  }
  for (std::size_t k = 0; k < reads.size(); ++k)
    EXPECT_GT(reads[k], 0) << "tag " << k + 1 << " never read";
}

TEST(SimRfid, TagSetsOfTheSeedsFigure6) {
  auto count = [](TagSet s) {
    ScenarioOptions opt;
    opt.scenario = Scenario::kRingCorridor;
    opt.duration_scale = 0.05;
    opt.tags = s;
    hal::RecordingWriter w;
    std::string err;
    EXPECT_TRUE(w.open(temp_path("sets.csv"), {}, &err));
    return simulate(opt, w).tags.size();
  };
  EXPECT_EQ(count(TagSet::kAll), 9u);
  EXPECT_EQ(count(TagSet::kAllButOne), 8u);
  EXPECT_EQ(count(TagSet::kCorners), 5u);
  EXPECT_EQ(count(TagSet::kCorridor), 4u);
  EXPECT_EQ(count(TagSet::kNone), 0u);
}

TEST(SimRfid, LobeGeometry) {
  TagSite t;
  t.x = 0.0;
  t.y = 0.0;
  t.facing_deg = 90.0;
  t.range_m = 2.5;
  EXPECT_TRUE(t.in_lobe(0.0, 1.25));
  EXPECT_TRUE(t.in_lobe(0.0, 2.49));
  EXPECT_FALSE(t.in_lobe(0.0, 2.51));
  EXPECT_FALSE(t.in_lobe(0.0, -0.1));  // behind the wall
  EXPECT_FALSE(t.in_lobe(1.0, 0.3));
  t.facing_deg = std::nan("");
  EXPECT_TRUE(t.in_lobe(0.0, -2.4));
  EXPECT_FALSE(t.in_lobe(2.0, 2.0));
}

TEST(SimMagnetic, SteelFieldIsDisturbedAndTheRingMostlyNot) {
  for (uint64_t seed : {1u, 2u, 3u}) {
    ScenarioOptions opt;
    opt.seed = seed;
    opt.scenario = Scenario::kSteelBuilding;
    opt.duration_scale = 0.3;
    const std::string ps = temp_path("steel.csv");
    const WalkResult rs = run(opt, ps);
    const Events es = read_events(ps);
    const double steel = compass_error_rms_deg(es, rs);
    opt.scenario = Scenario::kRingCorridor;
    opt.duration_scale = 0.3;
    const std::string pr = temp_path("ring.csv");
    const WalkResult rr = run(opt, pr);
    const Events er = read_events(pr);
    const double ring = compass_error_rms_deg(er, rr);
    // Steel: wrong by tens of degrees in most places.
    EXPECT_GT(steel, 10.0) << "seed " << seed;
    EXPECT_GT(percentile(compass_errors_deg(es, rs), 0.5), 10.0) << "seed " << seed;
    // Ring: mostly right (a few degrees), with local anomalies near some walls.
    EXPECT_LT(percentile(compass_errors_deg(er, rr), 0.5), 5.0) << "seed " << seed;
    EXPECT_LT(percentile(compass_errors_deg(er, rr), 0.9), 20.0) << "seed " << seed;
    EXPECT_GT(steel, 2.0 * ring) << "seed " << seed;
  }
}

TEST(SimMagnetic, UndisturbedFieldMatchesTheEarthModel) {
  ScenarioOptions opt = straight(8, 1.0);
  opt.mag_disturbances = false;
  const std::string path = temp_path("earth.csv");
  const WalkResult r = run(opt, path);
  const Events ev = read_events(path);
  const Vec3 e = r.earth_field_ut;
  EXPECT_NEAR(e.x(), 0.0, 1e-12);
  EXPECT_GT(e.norm(), 25.0);
  EXPECT_LT(e.norm(), 65.0);
  const double dip = std::atan2(-e.z(), e.y()) * kRadToDeg;
  EXPECT_GT(dip, 50.0);
  EXPECT_LT(dip, 70.0);
  // Only noise and the residual hard iron (~1 uT) remain: compass error of a few degrees.
  EXPECT_LT(compass_error_rms_deg(ev, r), 5.0);
}

TEST(SimScenarios, ShapesOfTheFourWalks) {
  hal::RecordingWriter w;
  std::string err;
  auto sim = [&](Scenario s, uint64_t seed) {
    ScenarioOptions opt;
    opt.scenario = s;
    opt.seed = seed;
    EXPECT_TRUE(w.open(temp_path("shape.csv"), {}, &err));
    WalkResult r = simulate(opt, w);
    w.close();
    return r;
  };
  auto moving_from = [](const WalkResult& r) {
    for (const auto& s : r.truth)
      if (std::hypot(s.p.x() - r.start_x, s.p.y() - r.start_y) > 0.05)
        return static_cast<double>(s.t_us - r.t0_us) * 1e-6;
    return 1e9;
  };
  const WalkResult ring = sim(Scenario::kRingCorridor, 1);
  EXPECT_GT(ring.path_length_m, 450.0);
  EXPECT_LT(ring.path_length_m, 600.0);
  EXPECT_NEAR(ring.speed_mps, 0.7, 1e-12);
  EXPECT_GE(moving_from(ring), 10.0);
  EXPECT_GE(ring.checkpoints.size(), 10u);
  const WalkResult office = sim(Scenario::kOffice, 1);
  EXPECT_GT(office.path_length_m, 280.0);
  EXPECT_LT(office.path_length_m, 560.0);
  EXPECT_GE(moving_from(office), 5.0);
  const WalkResult steel = sim(Scenario::kSteelBuilding, 1);
  EXPECT_GT(steel.path_length_m, 1000.0);
  EXPECT_NEAR(steel.speed_mps, 1.2, 1e-12);
  EXPECT_GE(moving_from(steel), 5.0);
  EXPECT_GE(steel.checkpoints.size(), 10u);
  // Checkpoints are where the walker stands: truth agrees at the checkpoint's time.
  for (const auto& c : steel.checkpoints) {
    const TruthSample s = truth_at(steel.truth, c.t_us);
    EXPECT_NEAR(s.p.x(), c.x, 1e-3);
    EXPECT_NEAR(s.p.y(), c.y, 1e-3);
  }
  const WalkResult st = sim(Scenario::kStraight30m, 1);
  EXPECT_NEAR(st.path_length_m, 30.0, 1e-9);
  EXPECT_GE(moving_from(st), 5.0);
}

TEST(SimScenarios, StartWalkingHasNoStandstill) {
  ScenarioOptions opt = straight(13, 1.0);
  opt.start_walking = true;
  const WalkResult r = run(opt, temp_path("startwalk.csv"));
  ASSERT_GT(r.truth.size(), 3u);
  const double v0 = (r.truth[2].p - r.truth[0].p).head<2>().norm() / 0.2;
  EXPECT_GT(v0, 0.8);
  EXPECT_EQ(r.checkpoints.front().t_us, r.t0_us);
}

TEST(SimScenarios, TurnOnTheSpotChangesHeadingWithoutSteps) {
  ScenarioOptions opt;
  opt.scenario = Scenario::kCustom;
  opt.seed = 3;
  Waypoint a, b, c;
  b.x = 6.0;
  b.stop_s = 6.0;
  b.spin_deg = 180.0;
  c.x = 1.0;
  opt.custom = {a, b, c};
  const WalkResult r = run(opt, temp_path("spin.csv"));
  // Find the spin: heading moves while position and steps stay.
  long steps_before = -1;
  double h_first = 0.0, h_last = 0.0;
  bool seen = false;
  for (std::size_t i = 1; i < r.truth.size(); ++i) {
    const auto& s0 = r.truth[i - 1];
    const auto& s1 = r.truth[i];
    const bool still = (s1.p - s0.p).head<2>().norm() < 1e-9;
    const double dh = std::fabs(wrap_pi(s1.heading_rad - s0.heading_rad));
    if (still && dh > 1e-6) {
      if (!seen) {
        steps_before = s0.steps;
        h_first = s0.heading_rad;
      }
      seen = true;
      EXPECT_EQ(s1.steps, steps_before);
      EXPECT_LT(dh * kRadToDeg, 0.1 * 100.0);  // < 100 deg/s
      h_last = s1.heading_rad;
    }
  }
  ASSERT_TRUE(seen);
  EXPECT_NEAR(std::fabs(wrap_pi(h_last - h_first)) * kRadToDeg, 180.0, 0.5);
}

TEST(SimErrors, BadInputIsRejectedWithAReason) {
  ScenarioOptions opt;
  opt.scenario = Scenario::kCustom;
  Waypoint a, b, c;
  b.x = 5.0;
  c.x = 1.0;  // reverses without a spin
  opt.custom = {a, b, c};
  hal::RecordingWriter w;
  std::string err;
  ASSERT_TRUE(w.open(temp_path("bad.csv"), {}, &err));
  WalkResult r = simulate(opt, w);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.find("waypoint 1"), std::string::npos) << r.error;
  opt.custom = {a, a};
  r = simulate(opt, w);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.find("coincide"), std::string::npos) << r.error;
  ScenarioOptions o2;
  o2.speed_mps = 7.0;
  r = simulate(o2, w);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.find("speed"), std::string::npos) << r.error;
  Scenario s;
  EXPECT_FALSE(parse_scenario("rink", &s));
  TagSet t;
  EXPECT_FALSE(parse_tag_set("some", &t));
  EXPECT_FALSE(write_walk(ScenarioOptions(), "/nonexistent-dir/x", nullptr, &err));
  EXPECT_NE(err.find("/nonexistent-dir/x"), std::string::npos) << err;
}

}  // namespace
}  // namespace hips::sim

namespace hips::sim {
namespace {

// ----- uturn: the 10 m walk test ------------------------------------------------------------
ScenarioOptions uturn(uint64_t seed, double speed, TurnStyle style) {
  ScenarioOptions o;
  o.scenario = Scenario::kUturn;
  o.seed = seed;
  o.speed_mps = speed;
  o.turn_style = style;
  o.heel_strike_gain = 0.0;  // its millimetre bump would blur the waist's lowering
  return o;
}

double truth_heading_at(const WalkResult& r, int64_t t_us) {
  for (const auto& s : r.truth)
    if (s.t_us >= t_us) return s.heading_rad;
  return r.truth.back().heading_rad;
}

// The truth of the walk test: the path is the two legs and the turn, the legs' headings differ
// by the turn's angle, the steps happen between setting off and standing, the turn's steps are
// shorter than the cruise's and the turn is within what a walker does (heading rate, steps).
TEST(SimUturn, TruthOfLegsTurnAndSteps) {
  int pivots = 0, arcs = 0;
  for (uint64_t seed = 40; seed < 52; ++seed) {
    const double speed = 0.3 + 0.15 * static_cast<double>(seed - 40);
    const TurnStyle style = seed % 2 ? TurnStyle::kPivot : TurnStyle::kArc;
    const WalkResult r = run(uturn(seed, speed, style), temp_path("uturn_truth.csv"));
    const UTurnTruth& u = r.uturn;
    ASSERT_TRUE(u.on);
    EXPECT_EQ(u.style, style == TurnStyle::kPivot ? "pivot" : "arc");
    EXPECT_NEAR(r.path_length_m, 2.0 * u.leg_m + u.turn_path_m, 1e-9);
    EXPECT_NEAR(u.leg_m, 10.0, 1e-12);
    EXPECT_GT(std::fabs(u.turn_deg), 169.9);
    EXPECT_LT(std::fabs(u.turn_deg), 190.1);
    // Leg headings: the path tangent in the middle of each leg, 0 out and the turn's angle back.
    const double h1 = truth_heading_at(r, (u.walk0_us + u.turn0_us) / 2);
    const double h2 = truth_heading_at(r, (u.turn1_us + u.walk1_us) / 2);
    EXPECT_NEAR(wrap_pi(h2 - h1 - u.turn_deg * kDegToRad) * kRadToDeg, 0.0, 1e-6);
    EXPECT_NEAR(h1, 0.0, 1e-9);
    // The heading changes only in the turn, smoothly from 0 at its ends.
    const double h_in = truth_heading_at(r, u.turn0_us), h_out = truth_heading_at(r, u.turn1_us);
    EXPECT_LT(std::fabs(h_in) * kRadToDeg, 2.0);
    EXPECT_LT(std::fabs(wrap_pi(h_out - u.turn_deg * kDegToRad)) * kRadToDeg, 2.0);
    const double turn_s = 1e-6 * static_cast<double>(u.turn1_us - u.turn0_us);
    EXPECT_LE(std::fabs(u.turn_deg) / turn_s, 120.0 + 1e-6);  // mean heading rate, deg/s
    // Steps: none standing, all between setting off and standing still, some in the turn.
    ASSERT_FALSE(r.step_t_us.empty());
    EXPECT_EQ(static_cast<long>(r.step_t_us.size()), r.true_steps);
    EXPECT_GT(r.step_t_us.front(), u.walk0_us);
    EXPECT_LT(r.step_t_us.back(), u.walk1_us);
    EXPECT_GE(u.steps_in_turn, style == TurnStyle::kPivot ? 1 : 2);
    EXPECT_LE(u.steps_in_turn, style == TurnStyle::kPivot ? 5 : 8);
    const double expected = u.turn_cadence_hz * turn_s;  // the phase advanced in the turn
    EXPECT_LE(std::fabs(static_cast<double>(u.steps_in_turn) - expected), 1.0 + 0.1 * expected);
    EXPECT_LT(u.turn_speed_mps / u.turn_cadence_hz, r.step_length_m);  // shorter turn steps
    EXPECT_LE(u.turn_speed_mps, r.speed_mps + 1e-9);
    // Out and back: the walker ends near the start line (the turn's width beside it).
    EXPECT_LT(std::fabs(r.truth.back().p.x()), 0.2 * u.leg_m);
    (style == TurnStyle::kPivot ? pivots : arcs) += 1;
    std::printf(
        "seed %llu %.2f m/s %s: %ld steps, %ld in a turn of %.1f deg over %.2f m in %.2f s\n",
        static_cast<unsigned long long>(seed), speed, u.style.c_str(), r.true_steps,
        u.steps_in_turn, u.turn_deg, u.turn_path_m, turn_s);
  }
  EXPECT_EQ(pivots, 6);
  EXPECT_EQ(arcs, 6);
}

// Ideal sensors through the whole test (set-off, the blends, the smooth turn, the stop): the
// gyro integrates to the truth's heading change and a strapdown lands on the truth, so the
// turn's path, speed and attitude are one consistent motion.
TEST(SimUturn, IdealSensorsIntegrateToTheTruthThroughTheTurn) {
  for (const TurnStyle style : {TurnStyle::kPivot, TurnStyle::kArc}) {
    ScenarioOptions opt = uturn(61, 1.3, style);
    opt.use_given_errors = true;
    opt.errors = SensorErrors::ideal();
    const std::string path = temp_path("uturn_strapdown.csv");
    const WalkResult r = run(opt, path);
    const Events ev = read_events(path);
    const double T = 1.0 / opt.errors.imu_rate_hz;
    Strapdown sd{r.truth.front().q_ws, Vec3::Zero(), r.truth.front().p};
    for (const auto& s : ev.imu) sd.step(s, T);
    EXPECT_LT(estimation::quat_log(sd.q.conjugate() * r.truth.back().q_ws).norm() * kRadToDeg,
              0.05);
    EXPECT_LT((sd.p - r.truth.back().p).norm(), 0.02);
    EXPECT_LT(sd.v.norm(), 0.003);
  }
}

// The walk test ends standing: after the last contact the waist only rises (the walker paces
// the way back to arrive at mid-stance), and the first contact comes after setting off from one.
TEST(SimUturn, SetsOffFromAndStopsAtMidStance) {
  for (uint64_t seed = 70; seed < 76; ++seed) {
    const WalkResult r =
        run(uturn(seed, 0.4 + 0.3 * static_cast<double>(seed - 70), TurnStyle::kDrawn),
            temp_path("uturn_stop.csv"));
    const int64_t last = r.step_t_us.back();
    double highest = -1e9, deepest = 0.0;
    for (const auto& s : r.truth) {
      if (s.t_us < last) continue;
      highest = std::max(highest, s.p.z());
      deepest = std::max(deepest, highest - s.p.z());
    }
    EXPECT_LT(deepest, 0.0005) << "seed " << seed;
    // Set off from mid-stance: the first contact half a step's phase later, while speeding up
    // (~0.3 of a cruise step walked).
    const double first = truth_at(r.truth, r.step_t_us.front()).p.x() / r.step_length_m;
    EXPECT_GT(first, 0.2) << "seed " << seed;
    EXPECT_LT(first, 0.6) << "seed " << seed;
    // Standing height is the top of the bounce: never above it while walking.
    const double stand_z = r.truth.front().p.z();
    for (const auto& s : r.truth) EXPECT_LE(s.p.z(), stand_z + 1e-9);
  }
}

ScenarioOptions walk_work(uint64_t seed, double speed, bool upright) {
  ScenarioOptions o;
  o.scenario = Scenario::kWalkWork;
  o.seed = seed;
  o.speed_mps = speed;
  o.duration_scale = 0.5;
  o.stand_upright = upright;
  return o;
}

// Work right after a walk: every chore begins 0-1.5 s after the last contact of a walk of a few
// steps, none happens inside it, and the walker walks on after it.
TEST(SimWalkWork, EachChoreBeginsWithinOneAndAHalfSecondsOfAWalksLastStep) {
  double earliest = 1e9, latest = -1e9;
  for (uint64_t seed = 1; seed <= 6; ++seed) {
    const bool upright = seed % 2 == 0;
    const WalkResult r =
        run(walk_work(seed, 0.5 + 0.2 * static_cast<double>(seed), upright), temp_path("ww.csv"));
    ASSERT_GE(r.chores.size(), 3u) << "seed " << seed;
    int64_t prev_end = 0;
    for (const ChoreSpan& c : r.chores) {
      const auto first_in = std::lower_bound(r.step_t_us.begin(), r.step_t_us.end(), c.t0_us);
      ASSERT_NE(first_in, r.step_t_us.begin()) << "seed " << seed << " " << c.kind;
      const int64_t last_step = *(first_in - 1);
      const double after_s = static_cast<double>(c.t0_us - last_step) * 1e-6;
      EXPECT_GE(after_s, 0.0) << "seed " << seed << " " << c.kind;
      EXPECT_LE(after_s, 1.5) << "seed " << seed << " " << c.kind;
      earliest = std::min(earliest, after_s);
      latest = std::max(latest, after_s);
      const auto walk_steps = std::count_if(r.step_t_us.begin(), r.step_t_us.end(),
                                            [&](int64_t t) { return t > prev_end && t < c.t0_us; });
      EXPECT_GE(walk_steps, 3) << "seed " << seed << ": a walk of 3 m at least before " << c.kind;
      ASSERT_NE(first_in, r.step_t_us.end()) << "seed " << seed << ": no walk after " << c.kind;
      EXPECT_GT(*first_in, c.t1_us) << "seed " << seed << ": a true step inside " << c.kind;
      EXPECT_LT(*first_in - c.t1_us, 3000000) << "seed " << seed << ": walks on after " << c.kind;
      prev_end = c.t1_us;
    }
  }
  EXPECT_LT(earliest, 0.3);  // the range is drawn: some begin as the last step lands
  EXPECT_GT(latest, 1.2);
}

// The chore continues the walk's motion (the pelvis still settling from the last step when it
// begins): gyro, accelerometer and truth stay one motion through the walks and chores.
TEST(SimWalkWork, IdealSensorsIntegrateToTheTruth) {
  for (const bool upright : {true, false}) {
    ScenarioOptions opt = walk_work(7, 1.1, upright);
    opt.gait_variety = true;
    opt.use_given_errors = true;
    opt.errors = SensorErrors::ideal();
    const std::string path = temp_path("ww_strapdown.csv");
    const WalkResult r = run(opt, path);
    const Events ev = read_events(path);
    const double T = 1.0 / opt.errors.imu_rate_hz;
    Strapdown sd{r.truth.front().q_ws, Vec3::Zero(), r.truth.front().p};
    // From the truth interpolated at the end of each sample's period. No jump where a chore
    // begins (the walker often still at 0.3-0.8 m/s, in its last half step): the deviation grows
    // smoothly, the strapdown's own drift over ~170 s and ~100 m (2.6 cm; a straight 100 m,
    // 7 mm in 100 s).
    double max_dev = 0.0;
    for (const auto& s : ev.imu) {
      sd.step(s, T);
      const int64_t t_end = s.t_us + static_cast<int64_t>(std::llround(0.5 * T * 1e6));
      max_dev = std::max(max_dev, (sd.p - truth_at(r.truth, t_end).p).norm());
    }
    EXPECT_LT(max_dev, 0.03) << "upright " << upright;
    EXPECT_LT(sd.v.norm(), 0.003) << "upright " << upright;
    EXPECT_LT(estimation::quat_log(sd.q.conjugate() * r.truth.back().q_ws).norm() * kRadToDeg, 0.1)
        << "upright " << upright;
  }
}

// The new scenario changes no other: the work scenario's files are hips-sim a23cc8b's (`work
// --seed 4 --duration-scale 0.2 --stand-upright`), and a walk-work run is the same bytes twice.
TEST(SimWalkWork, OtherScenariosKeepTheirBytesAndTheSeedGivesTheSame) {
  ScenarioOptions work;
  work.scenario = Scenario::kWork;
  work.seed = 4;
  work.duration_scale = 0.2;
  work.stand_upright = true;
  const std::string dir = temp_path("work4");
  ::mkdir(dir.c_str(), 0777);
  std::string err;
  ASSERT_TRUE(write_walk(work, dir, nullptr, &err)) << err;
  EXPECT_EQ(fnv1a(hips::test::slurp(dir + "/recording.csv")), 0xd5133ab8da722d78ULL);
  EXPECT_EQ(fnv1a(hips::test::slurp(dir + "/truth.csv")), 0xb09e5d20308e6a82ULL);
  EXPECT_EQ(fnv1a(hips::test::slurp(dir + "/steps.csv")), 0xe2f7f2b7565e30dbULL);
  EXPECT_EQ(fnv1a(hips::test::slurp(dir + "/chores.csv")), 0xa167aca45bc80f8fULL);
  const std::string a = temp_path("ww_a.csv"), b = temp_path("ww_b.csv");
  run(walk_work(9, 0.9, true), a);
  run(walk_work(9, 0.9, true), b);
  EXPECT_EQ(hips::test::slurp(a), hips::test::slurp(b));
  run(walk_work(10, 0.9, true), b);
  EXPECT_NE(hips::test::slurp(a), hips::test::slurp(b));
}

TEST(SimBundled, IsWhatTheGeneratorMakes) {
  // data/bundled/README.md: hips-sim office --seed 1 --tags all --duration-scale 0.4
  const std::string bundled = std::string(HIPS_SOURCE_DIR) + "/data/bundled";
  if (hips::test::slurp(bundled + "/recording.csv").empty()) GTEST_SKIP() << "no " << bundled;
  ScenarioOptions opt;
  opt.scenario = Scenario::kOffice;
  opt.seed = 1;
  opt.tags = TagSet::kAll;
  opt.duration_scale = 0.4;
  const std::string dir = temp_path("bundled");
  ::mkdir(dir.c_str(), 0777);
  WalkResult r;
  std::string err;
  ASSERT_TRUE(write_walk(opt, dir, &r, &err)) << err;
  for (const char* f :
       {"/recording.csv", "/checkpoints.csv", "/truth.csv", "/tags.csv", "/steps.csv"}) {
    const std::string want = hips::test::slurp(bundled + f);
    EXPECT_FALSE(want.empty()) << f;
    EXPECT_TRUE(want == hips::test::slurp(dir + f))
        << "data/bundled" << f << " is stale: regenerate it (data/bundled/README.md)";
  }
  EXPECT_LT(hips::test::slurp(bundled + "/recording.csv").size(), 6u * 1024u * 1024u);
  EXPECT_GT(r.duration_s, 150.0);
  EXPECT_LT(r.duration_s, 240.0);
  EXPECT_GT(r.tag_rows, 20);
}

}  // namespace
}  // namespace hips::sim
