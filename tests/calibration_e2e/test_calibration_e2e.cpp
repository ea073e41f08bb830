// Issue "Calibration": replaying a simulated walk made with uncalibrated sensors, with the
// calibration file found from that unit's calibration recordings, gives a mean checkpoint error
// within 10 % of the same walk made with perfect sensors.
//
// Per walk (ring corridor, office, steel building; fixed seeds 7001-7003):
//   E0    the walk with perfect sensors, replayed without a calibration file;
//   E_raw the SAME recording with a simcal::Truth's errors injected (rewrite_with_errors), replayed
//         without calibration: must be clearly worse, which shows the comparison can fail;
//   E_cal the corrupted recording replayed with the calibration file that calibrate-imu,
//         calibrate-gyro-scale and calibrate-mag wrote from simulated recordings of the same unit.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "firmware/calibration/calibration_file.hpp"
#include "firmware/calibration/commands.hpp"
#include "firmware/cli/replay_session.hpp"
#include "tools/sim/sim.hpp"
#include "tools/sim_calib/sim_calib.hpp"

namespace hips {
namespace {

std::string fresh_dir(const std::string& name) {
  const std::filesystem::path d =
      std::filesystem::path(HIPS_BINARY_DIR) / "calibration-e2e-tmp" / name;
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d.string();
}

class Rows final : public app::TrackSink {
 public:
  void on_row(const app::TrackRow& r) override { rows.push_back(r); }
  std::vector<app::TrackRow> rows;
};

// Mean distance between the track's last row at or before each checkpoint and the checkpoint.
double mean_checkpoint_error(const std::vector<app::TrackRow>& rows,
                             const std::vector<sim::Checkpoint>& cps, int* scored) {
  double sum = 0.0;
  int n = 0;
  std::size_t i = 0;
  const app::TrackRow* last = nullptr;
  for (const auto& cp : cps) {  // checkpoints and rows are both in time order
    while (i < rows.size() && rows[i].t_us <= cp.t_us) last = &rows[i++];
    if (!last) continue;
    sum += std::hypot(last->x - cp.x, last->y - cp.y);
    ++n;
  }
  *scored = n;
  return n > 0 ? sum / n : std::nan("");
}

// Replays `recording` from the walk's true start pose with step constant k.
double replay_error(const std::string& recording, const sim::WalkResult& walk, double k,
                    const std::string& calibration) {
  cli::ReplayOptions o;
  o.recording = recording;
  o.start_p = Vec2(walk.start_x, walk.start_y);
  o.start_heading_deg = walk.start_heading_deg;
  o.step_k = k;
  o.calibration_path = calibration;
  o.diag = nullptr;
  Rows rows;
  cli::ReplayResult rr;
  std::string err;
  const int rc = cli::run_replay(o, &rows, &rr, &err);
  EXPECT_EQ(rc, cli::kExitOk) << recording << ": " << err;
  int n = 0;
  const double e = mean_checkpoint_error(rows.rows, walk.checkpoints, &n);
  EXPECT_EQ(n, static_cast<int>(walk.checkpoints.size())) << recording;
  return e;
}

// Runs one `hips calibrate-*` command the way the dispatcher does (argv[0] = subcommand).
int run_command(int (*cmd)(int, char**), std::vector<std::string> args) {
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  return cmd(static_cast<int>(args.size()), argv.data());
}

// The unit under test: the Truth defaults (large uncalibrated errors: acc bias 0.08-0.2 m/s^2,
// scale 0.5-1.2 %, non-orthogonality 0.25-0.4 deg, gyro bias 0.25-0.6 deg/s, gyro scale
// 0.7-1.5 %, hard iron 7.5-20 uT, soft iron ~5 %).
simcal::Truth unit_truth() { return simcal::Truth{}; }

// The unit's calibration file, made as a user would: three recordings on the bench, three
// commands merging into one file.
std::string calibrate_unit(const simcal::Truth& truth, const std::string& dir) {
  const std::string cal = dir + "/unit.toml";
  std::string err;
  simcal::Options opt;
  opt.seed = 501;
  const std::string six = dir + "/six-position.csv", tt = dir + "/turntable.csv",
                    rot = dir + "/mag-rotation.csv";
  EXPECT_TRUE(simcal::write_recording("six-position", truth, opt, six, &err)) << err;
  opt.seed = 502;
  opt.rate_deg_s = 90.0;
  EXPECT_TRUE(simcal::write_recording("turntable", truth, opt, tt, &err)) << err;
  opt.seed = 503;
  EXPECT_TRUE(simcal::write_recording("mag-rotation", truth, opt, rot, &err)) << err;
  EXPECT_EQ(run_command(calibration::cmd_calibrate_imu, {"calibrate-imu", six, "-o", cal}), 0);
  EXPECT_EQ(run_command(calibration::cmd_calibrate_gyro_scale,
                        {"calibrate-gyro-scale", tt, "--rate", "90", "-o", cal}),
            0);
  EXPECT_EQ(run_command(calibration::cmd_calibrate_mag, {"calibrate-mag", rot, "-o", cal}), 0);
  return cal;
}

struct Figures {
  double e0 = 0.0, e_raw = 0.0, e_cal = 0.0, e_truth = 0.0, k = 0.0, path_m = 0.0;
};

Figures run_case(sim::Scenario scenario, uint64_t seed, const std::string& name) {
  Figures f;
  const std::string dir = fresh_dir(name);
  const std::string straight = dir + "/straight", walk_dir = dir + "/walk", bench = dir + "/bench";
  for (const auto& d : {straight, walk_dir, bench}) std::filesystem::create_directories(d);

  // "Perfect sensors": the simulator's SensorErrors defaults taken as given, i.e. no bias, no
  // scale error, no hard iron, no mount tilt, but the realistic white noise, bias random walk,
  // quantisation, timestamp jitter and dropped samples of the LSM6DSOX/LIS3MDL class. (ideal()
  // would also remove the noise, a walk no real unit makes.)
  sim::ScenarioOptions o;
  o.scenario = scenario;
  o.seed = seed;
  o.use_given_errors = true;
  o.errors = sim::SensorErrors{};
  sim::WalkResult walk;
  std::string err;
  EXPECT_TRUE(sim::write_walk(o, walk_dir, &walk, &err)) << err;

  // K: ONE value for all three replays, from a straight 30 m walk of the same walker (same seed)
  // at the same speed with perfect sensors. K is the walker's, not the unit's: calibrating it
  // per sensor set would let K absorb the accelerometer's scale error and bias and hide part of
  // what the sensor calibration must fix, and the three replays would then differ in two things.
  sim::ScenarioOptions so = o;
  so.scenario = sim::Scenario::kStraight30m;
  so.speed_mps = walk.speed_mps;
  sim::WalkResult sw;
  EXPECT_TRUE(sim::write_walk(so, straight, &sw, &err)) << err;
  {
    cli::ReplayOptions co;
    co.recording = straight + "/recording.csv";
    co.step_k = 1.0;
    co.diag = nullptr;
    cli::ReplayResult cr;
    EXPECT_EQ(cli::run_replay(co, nullptr, &cr, &err), cli::kExitOk) << err;
    EXPECT_GT(cr.weinberg_sum, 0.0);
    f.k = sw.path_length_m / cr.weinberg_sum;
  }
  f.path_m = walk.path_length_m;

  const simcal::Truth truth = unit_truth();
  const std::string clean = walk_dir + "/recording.csv", raw = walk_dir + "/uncalibrated.csv";
  simcal::CorruptStats cs;
  EXPECT_TRUE(simcal::rewrite_with_errors(truth, clean, raw, &err, &cs)) << err;
  EXPECT_EQ(cs.imu, walk.imu_rows);
  EXPECT_EQ(cs.mag, walk.mag_rows);
  const std::string cal = calibrate_unit(truth, bench);
  // Diagnostic only: the exact inverse of the injected errors, to tell a weak fit from a
  // calibration the replay applies wrongly.
  const std::string exact = bench + "/exact.toml";
  EXPECT_TRUE(calibration::write_calibration(exact, truth.ideal_calibration(), &err)) << err;

  f.e0 = replay_error(clean, walk, f.k, "");
  f.e_raw = replay_error(raw, walk, f.k, "");
  f.e_cal = replay_error(raw, walk, f.k, cal);
  f.e_truth = replay_error(raw, walk, f.k, exact);
  if (std::getenv("HIPS_E2E_BREAKDOWN")) {
    // Diagnostic: E_raw with one sensor's errors at a time (what the navigator absorbs).
    const char* names[3] = {"accelerometer", "gyroscope", "magnetometer"};
    for (int which = 0; which < 3; ++which) {
      simcal::Truth only = truth;
      if (which != 0) {
        only.acc_bias.setZero();
        only.acc_scale_error.setZero();
        only.acc_nonorth_rad.setZero();
      }
      if (which != 1) {
        only.gyr_bias.setZero();
        only.gyr_scale_error.setZero();
      }
      if (which != 2) {
        only.hard_iron.setZero();
        only.soft_iron.setIdentity();
      }
      const std::string part = walk_dir + "/only.csv";
      EXPECT_TRUE(simcal::rewrite_with_errors(only, clean, part, &err)) << err;
      std::printf("[calibration-e2e]   %s: E_raw with %s errors only %.3f m\n", name.c_str(),
                  names[which], replay_error(part, walk, f.k, ""));
    }
  }
  std::printf(
      "[calibration-e2e] %s seed %llu: path %.1f m, K %.4f, %zu checkpoints\n"
      "[calibration-e2e]   E0 %.3f m (perfect sensors)  E_raw %.3f m (uncalibrated)  "
      "E_cal %.3f m (calibrated, %+.1f %% vs E0)  E_exact %.3f m (exact inverse)\n",
      name.c_str(), static_cast<unsigned long long>(seed), f.path_m, f.k, walk.checkpoints.size(),
      f.e0, f.e_raw, f.e_cal, 100.0 * (f.e_cal / f.e0 - 1.0), f.e_truth);
  std::fflush(stdout);
  return f;
}

// `raw_factor`: how much worse than E0 the uncalibrated replay must at least be; 0 where the
// navigator absorbs the injected errors (then only the calibrated walk's bound is asserted).
void check(const Figures& f, double raw_factor) {
  ASSERT_TRUE(std::isfinite(f.e0) && std::isfinite(f.e_raw) && std::isfinite(f.e_cal));
  // The criterion, 10 % of E0. The absolute 0.05 m only matters when E0 < 0.5 m: the
  // calibration from noisy bench recordings leaves residuals (mg, 0.01 deg/s, 0.1 uT) and a
  // residual can move one step detection by a sample, a few cm of track that are not a fault of
  // the calibration but would exceed 10 % of a decimetre-level E0.
  const double bound = std::max(1.10 * f.e0, f.e0 + 0.05);
  EXPECT_LE(f.e_cal, bound) << "the calibrated walk is more than 10 % worse than perfect sensors";
  if (raw_factor <= 0.0) return;
  // The injected errors must matter, or the comparison proves nothing: the uncalibrated replay
  // has to fail the very criterion the calibrated one must pass. The navigator absorbs much of
  // the raw error where the compass and the standstills are good (each sensor's errors alone
  // barely move the ring's E, HIPS_E2E_BREAKDOWN=1 prints it), so on the ring that is all we
  // ask; the steel building, where the compass cannot hold the heading and the gyro's errors
  // show, must be clearly worse (raw_factor).
  EXPECT_GT(f.e_raw, bound) << "the uncalibrated walk passes too: the test cannot fail";
  EXPECT_GT(f.e_raw, raw_factor * f.e0) << "the uncalibrated walk is not clearly worse";
}

TEST(CalibrationE2e, RingCorridorWithUnitCalibrationMatchesPerfectSensors) {
  check(run_case(sim::Scenario::kRingCorridor, 7001, "ring"), 1.0);
}

// Since the compass's offset from a given heading's frame is learnt at the start (ad17bf6), the
// office walk absorbs the injected errors: all of them 1.25 m, each sensor's alone 1.56, 0.75,
// 1.05 m (HIPS_E2E_BREAKDOWN=1) against 1.41 m with perfect sensors, so they move it by chance,
// not one way. The ring and the steel building show that the errors matter.
TEST(CalibrationE2e, OfficeWithUnitCalibrationMatchesPerfectSensors) {
  check(run_case(sim::Scenario::kOffice, 7002, "office"), 0.0);
}

TEST(CalibrationE2e, SteelBuildingWithUnitCalibrationMatchesPerfectSensors) {
  check(run_case(sim::Scenario::kSteelBuilding, 7003, "steel"), 2.0);
}

// rewrite_with_errors applies exactly corrupt(), and calibration::apply of the Truth's exact
// calibration undoes it: one error model shared by the bench recordings and the walk.
TEST(CalibrationE2e, RewriteAppliesTheTruthModelAndTheExactCalibrationUndoesIt) {
  const std::string dir = fresh_dir("model");
  sim::ScenarioOptions o;
  o.scenario = sim::Scenario::kStraight30m;
  o.seed = 7003;
  sim::WalkResult walk;
  std::string err;
  ASSERT_TRUE(sim::write_walk(o, dir, &walk, &err)) << err;
  const simcal::Truth truth;
  const std::string raw = dir + "/uncalibrated.csv";
  ASSERT_TRUE(simcal::rewrite_with_errors(truth, dir + "/recording.csv", raw, &err)) << err;
  EXPECT_FALSE(simcal::rewrite_with_errors(truth, raw, raw, &err));
  EXPECT_FALSE(simcal::rewrite_with_errors(truth, dir + "/missing.csv", dir + "/x.csv", &err));
  EXPECT_NE(err.find("missing.csv"), std::string::npos) << err;

  hal::RecordingReader a(dir + "/recording.csv", nullptr), b(raw, nullptr);
  ASSERT_TRUE(a.ok() && b.ok());
  for (const auto& kv : a.metadata()) {
    const std::string* v = b.meta(kv.first);
    ASSERT_NE(v, nullptr) << kv.first;
    EXPECT_EQ(*v, kv.second);
  }
  ASSERT_NE(b.meta("sensor-errors"), nullptr);
  const calibration::Calibration exact = truth.ideal_calibration();
  hal::InputEvent ea, eb;
  long n = 0;
  double worst_acc = 0.0, worst_gyr = 0.0, worst_mag = 0.0, min_shift = 1e9;
  while (a.next(ea)) {
    ASSERT_TRUE(b.next(eb));
    ASSERT_EQ(static_cast<int>(ea.kind), static_cast<int>(eb.kind));
    ASSERT_EQ(ea.t_us(), eb.t_us());
    if (ea.kind == hal::EventKind::kImu) {
      const ImuSample want = simcal::corrupt(truth, ea.imu);
      min_shift = std::min(min_shift, (eb.imu.acc - ea.imu.acc).norm());
      EXPECT_LE((eb.imu.acc - want.acc).cwiseAbs().maxCoeff(), 0.6e-5);  // file: 1e-5 m/s^2
      EXPECT_LE((eb.imu.gyr - want.gyr).cwiseAbs().maxCoeff(), 0.6e-6);  // file: 1e-6 rad/s
      ImuSample back = eb.imu;
      calibration::apply(exact, back);
      worst_acc = std::max(worst_acc, (back.acc - ea.imu.acc).norm());
      worst_gyr = std::max(worst_gyr, (back.gyr - ea.imu.gyr).norm());
    } else if (ea.kind == hal::EventKind::kMag) {
      MagSample back = eb.mag;
      calibration::apply(exact, back);
      worst_mag = std::max(worst_mag, (back.mag - ea.mag.mag).norm());
    }
    ++n;
  }
  EXPECT_FALSE(b.next(eb));
  EXPECT_GT(n, 1000);
  EXPECT_GT(min_shift, 0.05);  // every acc sample moved (bias ~0.25 m/s^2)
  EXPECT_LT(worst_acc, 1e-4);
  EXPECT_LT(worst_gyr, 1e-5);
  EXPECT_LT(worst_mag, 1e-2);
}

}  // namespace
}  // namespace hips
