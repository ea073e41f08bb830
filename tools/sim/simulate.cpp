#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "tools/sim/mag_field.hpp"
#include "tools/sim/rng.hpp"
#include "tools/sim/scenarios.hpp"
#include "tools/sim/sim.hpp"
#include "tools/sim/walk.hpp"

namespace hips::sim {
namespace {

// The recording's clock origin: the walk's t = 0 is logged as 1 s, so that jittered timestamps of
// the first samples stay positive.
constexpr int64_t kOriginUs = 1000000;
// Central differences for velocity, acceleration and body rate (the brief's h = 1 ms).
constexpr double kDiffH = 1e-3;
constexpr double kAccSat = 16.0 * kGravity;     // +-16 g
constexpr double kGyrSat = 2000.0 * kDegToRad;  // +-2000 dps
constexpr double kReaderRateHz = 5.0;
constexpr double kReadProbability = 0.7;
constexpr double kTruthRateHz = 10.0;

Quat mount_rotation(const Vec3& tilt) {
  return Quat(Eigen::AngleAxisd(tilt.z(), Vec3::UnitZ())) *
         Quat(Eigen::AngleAxisd(tilt.y(), Vec3::UnitY())) *
         Quat(Eigen::AngleAxisd(tilt.x(), Vec3::UnitX()));
}

double saturate(double v, double lim) { return std::clamp(v, -lim, lim); }
// The chips' output resolution (0 = none).
double quantize(double v, double lsb) { return lsb > 0.0 ? lsb * std::round(v / lsb) : v; }

Vec3 uniform_vec(Rng& r, double half) {
  const double a = r.uniform(-half, half);
  const double b = r.uniform(-half, half);
  const double c = r.uniform(-half, half);
  return Vec3(a, b, c);
}

// A row waiting to be merged into the recording in time order.
struct Row {
  int64_t t_us;
  int kind;  // 0 imu, 1 mag, 2 tag, 3 evt (the order of equal timestamps)
  Vec3 a, b;
  int index;  // tag index / checkpoint index
  double rssi;
};

int64_t logged_us(double t_true_s, double jitter_us, Rng& r) {
  const double j = jitter_us > 0.0 ? r.uniform(-jitter_us, jitter_us) : 0.0;
  return kOriginUs + static_cast<int64_t>(std::llround(t_true_s * 1e6 + j));
}

struct Prepared {
  ScenarioSetup setup;
  Walk walk;
  WalkerProfile walker;
  SensorErrors errors;
};

bool prepare(const ScenarioOptions& opt, Prepared* p, std::string* err) {
  if (!build_scenario(opt, &p->setup, err)) return false;
  p->walker = opt.use_given_walker ? opt.walker : draw_walker(opt.seed);
  if (opt.walker_k > 0.0)
    p->walker.step_coeff = walker_k_step_coeff(opt.walker_k, p->walker.leg_length_m);
  if (opt.heel_strike_gain >= 0.0) p->walker.heel_strike_gain = opt.heel_strike_gain;
  if (opt.gait_variety) p->walker.gait = draw_gait_shape(opt.gait_seed ? opt.gait_seed : opt.seed);
  // The 10 m walk test starts and ends standing: always from and to mid-stance.
  if (opt.stand_upright || opt.scenario == Scenario::kUturn) p->walker.stand_upright = true;
  p->errors = opt.use_given_errors ? opt.errors : draw_sensor_errors(opt.seed);
  const SensorErrors& e = p->errors;
  if (!(e.imu_rate_hz >= 10.0 && e.imu_rate_hz <= 2000.0) ||
      !(e.mag_rate_hz >= 1.0 && e.mag_rate_hz <= 1000.0)) {
    if (err) *err = "sensor rates out of range (imu 10..2000 Hz, mag 1..1000 Hz)";
    return false;
  }
  if (!(e.timestamp_jitter_us >= 0.0 && e.timestamp_jitter_us < 0.4e6 / e.imu_rate_hz)) {
    if (err) *err = "timestamp jitter must be below 40 % of the IMU period";
    return false;
  }
  Rng steps(opt.seed, kStreamSteps);
  return p->walk.build(p->setup.plan, p->walker, steps, err);
}

int64_t walk_us(double t) { return kOriginUs + static_cast<int64_t>(std::llround(t * 1e6)); }

void fill_uturn_truth(const UTurnPlan& u, const Walk& walk, UTurnTruth* out) {
  out->on = true;
  out->style = u.turn_steps > 0.0 ? "pivot" : "arc";
  out->turn_deg = u.turn_rad * kRadToDeg;
  out->turn_path_m = u.turn_len_m;
  out->leg_m = u.leg_m;
  out->turn_speed_mps = walk.turn_speed();
  out->turn_cadence_hz = walk.turn_cadence();
  const std::vector<Stop>& stops = walk.stops();
  out->walk0_us = walk_us(stops.front().t1);
  out->walk1_us = walk_us(stops.back().t0);
  out->turn0_us = walk_us(walk.turn_t0());
  out->turn1_us = walk_us(walk.turn_t1());
  out->steps_in_turn = walk.steps_at(walk.turn_t1()) - walk.steps_at(walk.turn_t0());
}

}  // namespace

SensorErrors SensorErrors::ideal() {
  SensorErrors e;
  e.gyro_bias_rw = 0.0;
  e.gyro_noise = 0.0;
  e.acc_noise = 0.0;
  e.mag_noise_ut = 0.0;
  e.timestamp_jitter_us = 0.0;
  e.drop_probability = 0.0;
  e.acc_lsb = 0.0;
  e.gyro_lsb = 0.0;
  e.mag_lsb_ut = 0.0;
  return e;
}

double walker_k_step_coeff(double k, double leg_length_m) {
  return k * std::pow(kPi * kPi / (2.0 * leg_length_m), 0.25);
}

SensorErrors draw_sensor_errors(uint64_t seed) {
  Rng r(seed, kStreamErrors);
  SensorErrors e;
  e.gyro_bias_rps = uniform_vec(r, 0.4 * kDegToRad);
  e.gyro_scale = uniform_vec(r, 1e-3);
  e.acc_bias = uniform_vec(r, 0.03);
  e.acc_scale = uniform_vec(r, 1e-3);
  const double roll = r.uniform(-4.0, 4.0) * kDegToRad;
  const double pitch = r.uniform(-4.0, 4.0) * kDegToRad;
  e.mount_tilt_rad = Vec3(roll, pitch, 0.0);
  e.mag_hard_iron_ut = uniform_vec(r, 1.0);
  // MEMS internal oscillators: the output data rate is off by up to ~1 % (the host timestamps
  // tell the truth; the nominal rate does not).
  e.imu_odr_error = r.uniform(-0.01, 0.01);
  e.mag_odr_error = r.uniform(-0.01, 0.01);
  return e;
}

WalkerProfile draw_walker(uint64_t seed) {
  Rng r(seed, kStreamWalker);
  WalkerProfile w;
  w.leg_length_m = r.uniform(0.88, 1.0);
  w.step_coeff = 0.72 * r.uniform(0.9, 1.1);
  w.heel_strike_gain = r.uniform(0.8, 1.2);
  return w;
}

GaitShape draw_gait_shape(uint64_t seed) {
  // The healthy-adult ranges of tools/sim/README.md (Gait variety), uniform within each.
  Rng r(seed, kStreamGait);
  const double phase_spread = kPi / 3.0;  // a walker's phases within +-60 deg of the defaults'
  auto signed_uniform = [&](double lo, double hi) {
    const double m = r.uniform(lo, hi);
    return r.bernoulli(0.5) ? m : -m;
  };
  GaitShape g;
  g.yaw_rad = r.uniform(3.0, 10.0) * kDegToRad;
  g.yaw_phase = r.uniform(-phase_spread, phase_spread);
  g.roll_rad = r.uniform(2.0, 7.0) * kDegToRad;
  g.roll_phase = r.uniform(-phase_spread, phase_spread);
  g.pitch_rad = r.uniform(1.0, 4.0) * kDegToRad;
  g.pitch_phase = r.uniform(-phase_spread, phase_spread);
  g.surge_frac = r.uniform(0.05, 0.15);
  g.surge_phase = r.uniform(-phase_spread, phase_spread);
  g.bounce2 = r.uniform(0.0, 0.3);
  g.bounce2_phase = r.uniform(-kPi, 0.0);  // the low point at or after contact (walk.cpp)
  g.asym_amp = signed_uniform(0.0, 0.10);
  g.asym_time = signed_uniform(0.0, 0.05);
  g.step_time_cv = r.uniform(0.015, 0.05);
  return g;
}

bool TagSite::in_lobe(double px, double py) const {
  const double half = 0.5 * range_m;
  if (std::isnan(facing_deg)) return std::hypot(px - x, py - y) <= range_m;
  const double f = facing_deg * kDegToRad;
  const double cx = x + half * std::cos(f), cy = y + half * std::sin(f);
  return std::hypot(px - cx, py - cy) <= half;
}

const char* scenario_name(Scenario s) {
  switch (s) {
    case Scenario::kRingCorridor: return "ring";
    case Scenario::kOffice: return "office";
    case Scenario::kSteelBuilding: return "steel";
    case Scenario::kStraight30m: return "straight";
    case Scenario::kCustom: return "custom";
    case Scenario::kWork: return "work";
    case Scenario::kUturn: return "uturn";
    case Scenario::kWalkWork: return "walk-work";
  }
  return "?";
}

bool parse_scenario(const std::string& name, Scenario* out) {
  if (name == "ring")
    *out = Scenario::kRingCorridor;
  else if (name == "office")
    *out = Scenario::kOffice;
  else if (name == "steel")
    *out = Scenario::kSteelBuilding;
  else if (name == "straight")
    *out = Scenario::kStraight30m;
  else if (name == "work")
    *out = Scenario::kWork;
  else if (name == "uturn")
    *out = Scenario::kUturn;
  else if (name == "walk-work")
    *out = Scenario::kWalkWork;
  else
    return false;
  return true;
}

bool parse_turn_style(const std::string& name, TurnStyle* out) {
  if (name == "drawn")
    *out = TurnStyle::kDrawn;
  else if (name == "pivot")
    *out = TurnStyle::kPivot;
  else if (name == "arc")
    *out = TurnStyle::kArc;
  else
    return false;
  return true;
}

bool parse_tag_set(const std::string& name, TagSet* out) {
  if (name == "none")
    *out = TagSet::kNone;
  else if (name == "all")
    *out = TagSet::kAll;
  else if (name == "all-but-one")
    *out = TagSet::kAllButOne;
  else if (name == "corners")
    *out = TagSet::kCorners;
  else if (name == "corridor")
    *out = TagSet::kCorridor;
  else
    return false;
  return true;
}

std::vector<std::pair<std::string, std::string>> recording_metadata(const ScenarioOptions& opt) {
  std::vector<std::pair<std::string, std::string>> meta;
  Prepared p;
  std::string err;
  const bool ok = prepare(opt, &p, &err);
  meta.emplace_back("device", std::string("hips-sim 1 (simulated LSM6DSOX + LIS3MDL), scenario ") +
                                  scenario_name(opt.scenario));
  meta.emplace_back("mount", "waist, sensor x forward, z up when standing");
  meta.emplace_back("sim-seed", std::to_string(opt.seed));
  if (!ok) return meta;
  Vec2 p0;
  double h0 = 0.0;
  p.walk.path().eval(0.0, &p0, &h0);
  char buf[160];
  std::snprintf(buf, sizeof buf, "%.3f,%.3f,%.2f", p0.x(), p0.y(), wrap_pi(h0) * kRadToDeg);
  meta.emplace_back("start", buf);
  meta.emplace_back("sim-scenario", p.setup.description);
  std::snprintf(buf, sizeof buf, "speed %.3f m/s, step length %.3f m, leg %.3f m", p.walk.speed(),
                p.walk.step_length_at(p.walk.speed()), p.walker.leg_length_m);
  meta.emplace_back("sim-walker", buf);
  std::snprintf(buf, sizeof buf, "imu %.1f Hz, mag %.1f Hz%s", p.errors.imu_rate_hz,
                p.errors.mag_rate_hz, opt.with_mag ? "" : " (mag omitted)");
  meta.emplace_back("sim-rates", buf);
  return meta;
}

WalkResult simulate(const ScenarioOptions& opt, hal::RecordingWriter& out) {
  WalkResult res;
  Prepared p;
  if (!prepare(opt, &p, &res.error)) return res;
  const Walk& walk = p.walk;
  const SensorErrors& e = p.errors;
  const MagField& field = p.setup.field;
  const Quat q_mount = mount_rotation(opt.mount_error_rpy_rad) * mount_rotation(e.mount_tilt_rad);
  const double T = walk.duration();

  res.walker = p.walker;
  res.errors = e;
  res.tags = p.setup.tags;
  res.path_length_m = walk.path_length();
  res.duration_s = T;
  res.true_steps = walk.total_steps();
  for (const Chore& c : walk.chores())
    res.chores.push_back({chore_name(c.kind),
                          kOriginUs + static_cast<int64_t>(std::llround(c.t0 * 1e6)),
                          kOriginUs + static_cast<int64_t>(std::llround((c.t0 + c.dur) * 1e6))});
  res.step_t_us.reserve(walk.contact_times().size());
  for (double tc : walk.contact_times())
    res.step_t_us.push_back(kOriginUs + static_cast<int64_t>(std::llround(tc * 1e6)));
  res.t0_us = kOriginUs;
  if (p.setup.plan.uturn.on) fill_uturn_truth(p.setup.plan.uturn, walk, &res.uturn);
  res.speed_mps = walk.speed();
  res.step_length_m = walk.step_length_at(walk.speed());
  res.earth_field_ut = field.earth();
  {
    Vec2 p0;
    double h0 = 0.0;
    walk.path().eval(0.0, &p0, &h0);
    res.start_x = p0.x();
    res.start_y = p0.y();
    res.start_heading_deg = wrap_pi(h0) * kRadToDeg;
  }

  auto q_ws_at = [&](double t) { return (walk.pose(t).q_wb * q_mount).normalized(); };

  std::vector<Row> rows;
  rows.reserve(static_cast<std::size_t>(T * (e.imu_rate_hz + e.mag_rate_hz + 10.0)) + 16);

  // ---- IMU ----
  {
    Rng noise(opt.seed, kStreamImuNoise);
    Rng timing(opt.seed, kStreamImuTiming);
    const double rate = e.imu_rate_hz * (1.0 + e.imu_odr_error);
    const double dt = 1.0 / rate;
    const double sg = e.gyro_noise * std::sqrt(rate);  // per-sample sigma
    const double sa = e.acc_noise * std::sqrt(rate);
    const double srw = e.gyro_bias_rw * std::sqrt(dt);
    // start_walking starts in full motion: keep the differences' window inside the walk.
    const double t_first = opt.start_walking ? 0.5 * dt + 2.0 * kDiffH : 0.0;
    Vec3 bias = e.gyro_bias_rps;
    const long n = static_cast<long>(std::floor((T - t_first) * rate));
    int64_t last_t = INT64_MIN;
    Walk::Pose edge_m, edge_p;
    for (long k = 0; k <= n; ++k) {
      const double t = t_first + static_cast<double>(k) * dt;
      // The chips low-pass and decimate internally; we model their output as the average over
      // one sample period T (a box filter): the mean specific force is the velocity change over
      // [t - T/2, t + T/2] divided by T, and the mean rate is the rotation over that window
      // divided by T. Velocities are central differences (h = 1 ms) of the closed-form position.
      // Besides being what a decimating sensor does, this keeps the heel-strike transients
      // (shorter than T) from aliasing into spurious velocity: the samples integrate to the
      // truth.
      // Window edges are shared by consecutive samples: evaluate each edge once.
      const double tb = t_first + (static_cast<double>(k) + 0.5) * dt;
      if (k == 0) {
        const double ta = t_first - 0.5 * dt;
        edge_m = walk.pose(ta - kDiffH);
        edge_p = walk.pose(ta + kDiffH);
      }
      const Walk::Pose a0 = edge_m, a1 = edge_p;
      const Walk::Pose b0 = walk.pose(tb - kDiffH), b1 = walk.pose(tb + kDiffH);
      edge_m = b0;
      edge_p = b1;
      const Vec3 va = (a1.p - a0.p) / (2.0 * kDiffH), vb = (b1.p - b0.p) / (2.0 * kDiffH);
      const Vec3 a_w = (vb - va) / dt;
      // Attitudes at the window ends (midpoint of each +-h pair) and at t (middle of the window).
      const Quat qa = (a0.q_wb * q_mount).slerp(0.5, a1.q_wb * q_mount);
      const Quat qb = (b0.q_wb * q_mount).slerp(0.5, b1.q_wb * q_mount);
      const Quat q0 = qa.slerp(0.5, qb);
      // Body rate in the sensor frame: q(t + T/2) = q(t - T/2) exp(omega T).
      Quat dq = qa.conjugate() * qb;
      if (dq.w() < 0.0) dq.coeffs() = -dq.coeffs();
      const double sn = dq.vec().norm();
      const Vec3 omega =
          sn > 1e-15 ? Vec3(dq.vec() * (2.0 * std::atan2(sn, dq.w()) / sn / dt)) : Vec3::Zero();
      const Vec3 f_s = q0.conjugate() * (a_w + Vec3(0.0, 0.0, kGravity));
      for (int i = 0; i < 3; ++i) bias[i] += noise.normal() * srw;  // one draw per statement
      Vec3 gm, am;
      for (int i = 0; i < 3; ++i) {
        gm[i] = quantize(
            saturate((1.0 + e.gyro_scale[i]) * omega[i] + bias[i] + sg * noise.normal(), kGyrSat),
            e.gyro_lsb);
        am[i] =
            quantize(saturate((1.0 + e.acc_scale[i]) * f_s[i] + e.acc_bias[i] + sa * noise.normal(),
                              kAccSat),
                     e.acc_lsb);
      }
      int64_t t_us = logged_us(t, e.timestamp_jitter_us, timing);
      const bool drop = e.drop_probability > 0.0 && timing.bernoulli(e.drop_probability);
      if (drop) {
        ++res.dropped_imu;
        continue;
      }
      t_us = std::max(t_us, last_t);
      last_t = t_us;
      rows.push_back({t_us, 0, am, gm, 0, 0.0});
    }
  }

  // ---- magnetometer ----
  if (opt.with_mag) {
    Rng noise(opt.seed, kStreamMagNoise);
    Rng timing(opt.seed, kStreamMagTiming);
    const double rate = e.mag_rate_hz * (1.0 + e.mag_odr_error);
    const double dt = 1.0 / rate;
    const long n = static_cast<long>(std::floor(T * rate));
    // The magnetometer is not synchronised with the IMU: its own phase within a period.
    const double phase = timing.uniform(0.0, dt);
    int64_t last_t = INT64_MIN;
    for (long k = 0; k < n; ++k) {
      const double t = phase + static_cast<double>(k) * dt;
      const Walk::Pose ps = walk.pose(t);
      const Quat q = ps.q_wb * q_mount;
      const Vec3 b_s = q.conjugate() * field.at(ps.p);
      Vec3 m;
      for (int i = 0; i < 3; ++i)
        m[i] = quantize(b_s[i] + e.mag_hard_iron_ut[i] + e.mag_noise_ut * noise.normal(),
                        e.mag_lsb_ut);
      int64_t t_us = logged_us(t, e.timestamp_jitter_us, timing);
      t_us = std::max(t_us, last_t);
      last_t = t_us;
      rows.push_back({t_us, 1, m, Vec3::Zero(), 0, 0.0});
    }
  }

  // ---- RFID reader: 5 Hz inventory rounds; each tag whose lobe holds the walker answers with
  // probability 0.7; RSSI by a log-distance law (-45 dBm at 0.5 m, -70 dBm at 2.5 m), +-3 dB.
  if (!res.tags.empty()) {
    Rng tr(opt.seed, kStreamTags);
    const double dt = 1.0 / kReaderRateHz;
    const double phase = tr.uniform(0.0, dt);
    const double n_exp = 25.0 / (10.0 * std::log10(2.5 / 0.5));
    for (long k = 0;; ++k) {
      const double t = phase + static_cast<double>(k) * dt;
      if (t > T) break;
      const Vec3 pos = walk.pose(t).p;
      const int64_t t_us = logged_us(t, 2000.0, tr);  // the reader's own latency jitter, +-2 ms
      for (std::size_t i = 0; i < res.tags.size(); ++i) {
        const TagSite& tag = res.tags[i];
        if (!tag.in_lobe(pos.x(), pos.y())) continue;
        if (!tr.bernoulli(kReadProbability)) continue;
        const double dist = std::max(0.1, std::hypot(pos.x() - tag.x, pos.y() - tag.y));
        const double rssi = -45.0 - 10.0 * n_exp * std::log10(dist / 0.5) + 1.5 * tr.normal();
        rows.push_back({t_us, 2, Vec3::Zero(), Vec3::Zero(), static_cast<int>(i), rssi});
      }
    }
  }

  // ---- checkpoints: the middle of each checkpoint stop (the start: its standstill) ----
  {
    int idx = 0;
    for (const Stop& s : walk.stops()) {
      if (!s.checkpoint) continue;
      const double t = 0.5 * (s.t0 + s.t1);
      const Walk::Pose ps = walk.pose(t);
      Checkpoint c;
      c.name = "cp" + std::to_string(idx);
      c.t_us = kOriginUs + static_cast<int64_t>(std::llround(t * 1e6));
      c.x = ps.p.x();
      c.y = ps.p.y();
      res.checkpoints.push_back(c);
      rows.push_back({c.t_us, 3, Vec3::Zero(), Vec3::Zero(), idx, 0.0});
      ++idx;
    }
    if (opt.start_walking) {
      // No initial standstill: the start itself is checkpoint "start" at the first sample.
      const Walk::Pose ps = walk.pose(0.0);
      Checkpoint c;
      c.name = "start";
      c.t_us = kOriginUs;
      c.x = ps.p.x();
      c.y = ps.p.y();
      res.checkpoints.insert(res.checkpoints.begin(), c);
    }
  }

  // ---- truth at 10 Hz ----
  {
    const long n = static_cast<long>(std::floor(T * kTruthRateHz));
    res.truth.reserve(static_cast<std::size_t>(n + 1));
    for (long k = 0; k <= n; ++k) {
      const double t = static_cast<double>(k) / kTruthRateHz;
      const Walk::Pose ps = walk.pose(t);
      TruthSample s;
      s.t_us = kOriginUs + static_cast<int64_t>(std::llround(t * 1e6));
      s.p = ps.p;
      s.q_ws = q_ws_at(t);
      s.heading_rad = wrap_pi(ps.heading);
      s.steps = walk.steps_at(t);
      res.truth.push_back(s);
    }
  }

  std::stable_sort(rows.begin(), rows.end(), [](const Row& a, const Row& b) {
    return a.t_us != b.t_us ? a.t_us < b.t_us : a.kind < b.kind;
  });
  for (const Row& r : rows) {
    switch (r.kind) {
      case 0: {
        ImuSample s;
        s.t_us = r.t_us;
        s.acc = r.a;
        s.gyr = r.b;
        s.has_acc = s.has_gyr = true;
        out.write_imu(s);
        ++res.imu_rows;
        break;
      }
      case 1: {
        MagSample m;
        m.t_us = r.t_us;
        m.mag = r.a;
        out.write_mag(m);
        ++res.mag_rows;
        break;
      }
      case 2: {
        TagRead tr;
        tr.t_us = r.t_us;
        tr.epc.assign(res.tags[static_cast<std::size_t>(r.index)].epc);
        tr.rssi_dbm = std::round(r.rssi * 10.0) / 10.0;
        tr.antenna = 1;
        out.write_tag(tr);
        ++res.tag_rows;
        break;
      }
      default: {
        Annotation a;
        a.t_us = r.t_us;
        a.set("checkpoint-" + std::to_string(r.index));
        out.write_note(a);
        break;
      }
    }
  }
  if (!out.flush(false) || out.failed()) {
    res.error = "recording: write failed";
    return res;
  }
  res.ok = true;
  return res;
}

bool write_checkpoints_csv(const std::string& path, const WalkResult& r, std::string* err) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) {
    if (err) *err = path + ": cannot create: " + std::strerror(errno);
    return false;
  }
  std::fprintf(f, "name,t_us,x,y\n");
  for (const auto& c : r.checkpoints)
    std::fprintf(f, "%s,%lld,%.3f,%.3f\n", c.name.c_str(), static_cast<long long>(c.t_us), c.x,
                 c.y);
  const bool ok = std::fflush(f) == 0 && !std::ferror(f);
  std::fclose(f);
  if (!ok && err) *err = path + ": write failed";
  return ok;
}

bool write_truth_csv(const std::string& path, const WalkResult& r, std::string* err) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) {
    if (err) *err = path + ": cannot create: " + std::strerror(errno);
    return false;
  }
  std::fprintf(f, "t_us,x,y,z,heading_deg,qw,qx,qy,qz,steps\n");
  for (const auto& s : r.truth) {
    Quat q = s.q_ws;
    if (q.w() < 0.0) q.coeffs() = -q.coeffs();  // one sign convention: qw >= 0
    std::fprintf(f, "%lld,%.4f,%.4f,%.4f,%.3f,%.6f,%.6f,%.6f,%.6f,%ld\n",
                 static_cast<long long>(s.t_us), s.p.x(), s.p.y(), s.p.z(),
                 s.heading_rad * kRadToDeg, q.w(), q.x(), q.y(), q.z(), s.steps);
  }
  const bool ok = std::fflush(f) == 0 && !std::ferror(f);
  std::fclose(f);
  if (!ok && err) *err = path + ": write failed";
  return ok;
}

// Writes `header` and the rows `body` prints into a new file; false with *err naming the file.
template <typename Body>
bool write_rows(const std::string& path, const char* header, Body body, std::string* err) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) {
    if (err) *err = path + ": cannot create: " + std::strerror(errno);
    return false;
  }
  std::fputs(header, f);
  body(f);
  const bool ok = std::fflush(f) == 0 && !std::ferror(f);
  std::fclose(f);
  if (!ok && err) *err = path + ": write failed";
  return ok;
}

bool write_steps_csv(const std::string& path, const WalkResult& r, std::string* err) {
  return write_rows(
      path, "step,t_us\n",
      [&](std::FILE* f) {
        for (std::size_t i = 0; i < r.step_t_us.size(); ++i)
          std::fprintf(f, "%zu,%lld\n", i + 1, static_cast<long long>(r.step_t_us[i]));
      },
      err);
}

bool write_chores_csv(const std::string& path, const WalkResult& r, std::string* err) {
  return write_rows(
      path, "chore,t0_us,t1_us\n",
      [&](std::FILE* f) {
        for (const ChoreSpan& c : r.chores)
          std::fprintf(f, "%s,%lld,%lld\n", c.kind.c_str(), static_cast<long long>(c.t0_us),
                       static_cast<long long>(c.t1_us));
      },
      err);
}

bool write_uturn_csv(const std::string& path, const WalkResult& r, std::string* err) {
  const UTurnTruth& u = r.uturn;
  return write_rows(
      path,
      "style,turn_deg,turn_path_m,leg_m,path_m,turn_speed_mps,turn_cadence_hz,walk0_us,walk1_us,"
      "turn0_us,turn1_us,steps,steps_in_turn\n",
      [&](std::FILE* f) {
        std::fprintf(f, "%s,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%lld,%lld,%lld,%lld,%ld,%ld\n",
                     u.style.c_str(), u.turn_deg, u.turn_path_m, u.leg_m, r.path_length_m,
                     u.turn_speed_mps, u.turn_cadence_hz, static_cast<long long>(u.walk0_us),
                     static_cast<long long>(u.walk1_us), static_cast<long long>(u.turn0_us),
                     static_cast<long long>(u.turn1_us), r.true_steps, u.steps_in_turn);
      },
      err);
}

bool write_tags_csv(const std::string& path, const std::vector<TagSite>& tags, std::string* err) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) {
    if (err) *err = path + ": cannot create: " + std::strerror(errno);
    return false;
  }
  std::fprintf(f, "epc,x,y,z,facing_deg,range_m,accuracy_m\n");
  for (const auto& t : tags) {
    char facing[32] = "";
    if (!std::isnan(t.facing_deg)) std::snprintf(facing, sizeof facing, "%.1f", t.facing_deg);
    char acc[32] = "";
    if (t.accuracy_m > 0.0) std::snprintf(acc, sizeof acc, "%.2f", t.accuracy_m);
    std::fprintf(f, "%s,%.3f,%.3f,%.3f,%s,%.2f,%s\n", t.epc.c_str(), t.x, t.y, t.z, facing,
                 t.range_m, acc);
  }
  const bool ok = std::fflush(f) == 0 && !std::ferror(f);
  std::fclose(f);
  if (!ok && err) *err = path + ": write failed";
  return ok;
}

bool write_walk(const ScenarioOptions& opt, const std::string& dir, WalkResult* result,
                std::string* err) {
  WalkResult local;
  WalkResult& r = result ? *result : local;
  hal::RecordingWriter w;
  const std::string rec = dir + "/recording.csv";
  if (!w.open(rec, recording_metadata(opt), err)) return false;
  r = simulate(opt, w);
  w.close();
  if (!r.ok) {
    if (err) *err = r.error;
    return false;
  }
  if (!write_checkpoints_csv(dir + "/checkpoints.csv", r, err)) return false;
  if (!write_truth_csv(dir + "/truth.csv", r, err)) return false;
  if (!write_steps_csv(dir + "/steps.csv", r, err)) return false;
  if (!r.tags.empty() && !write_tags_csv(dir + "/tags.csv", r.tags, err)) return false;
  if (!r.chores.empty() && !write_chores_csv(dir + "/chores.csv", r, err)) return false;
  if (r.uturn.on && !write_uturn_csv(dir + "/uturn.csv", r, err)) return false;
  return true;
}

}  // namespace hips::sim
