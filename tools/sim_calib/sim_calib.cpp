#include "tools/sim_calib/sim_calib.hpp"

#include <Eigen/LU>
#include <cstdio>
#include <random>

#include "firmware/estimation/rotation.hpp"
#include "hal/playback/recording_reader.hpp"
#include "hal/playback/recording_writer.hpp"

namespace hips::simcal {
namespace {

const Vec3 kUp(0.0, 0.0, 1.0);

// Emits raw samples of a rigid motion at the IMU and magnetometer rates.
class Generator {
 public:
  Generator(const Truth& t, const Options& o, hal::RecordingWriter* w)
      : t_(t), o_(o), w_(w), rng_(o.seed) {
    const double dip = t.dip_deg * kDegToRad;
    h_w_ = t.field_ut * Vec3(0.0, std::cos(dip), -std::sin(dip));
    dt_us_ = static_cast<int64_t>(1e6 / o.imu_rate_hz + 0.5);
    dt_mag_us_ = static_cast<int64_t>(1e6 / o.mag_rate_hz + 0.5);
    t_us_ = 1000000;
    next_mag_us_ = t_us_;
  }

  double dt() const { return 1e-6 * static_cast<double>(dt_us_); }
  const Quat& q() const { return q_; }
  void set_q(const Quat& q) { q_ = q.normalized(); }

  // One IMU tick at the current attitude with body rate w_s and linear acceleration a_w.
  void tick(const Vec3& w_s, const Vec3& a_w = Vec3::Zero()) {
    const Mat3 R = q_.toRotationMatrix();
    while (next_mag_us_ <= t_us_) {
      MagSample m;
      m.t_us = next_mag_us_;
      m.mag = R.transpose() * h_w_;
      m = corrupt(t_, m);
      m.mag += noise(t_.mag_noise);
      if (!w_->write_mag(m)) ok_ = false;
      next_mag_us_ += dt_mag_us_;
    }
    ImuSample s;
    s.t_us = t_us_;
    s.has_acc = s.has_gyr = true;
    s.acc = R.transpose() * (kGravity * kUp + a_w);
    s.gyr = w_s;
    s = corrupt(t_, s);
    // Noise drawn in the same order as before the error model moved to corrupt() (acc, gyr).
    s.acc += noise(t_.acc_noise);
    s.gyr += noise(t_.gyr_noise);
    if (!w_->write_imu(s)) ok_ = false;
    t_us_ += dt_us_;
  }

  // Moves to the next attitude over one tick, reporting the mean body rate of that tick.
  void step_to(const Quat& next, const Vec3& a_w = Vec3::Zero()) {
    const Vec3 w_s = estimation::quat_log(q_.conjugate() * next) / dt();
    q_ = next.normalized();
    tick(w_s, a_w);
  }

  void hold(double seconds) {
    const long n = ticks(seconds);
    for (long i = 0; i < n; ++i) tick(Vec3::Zero());
  }

  // Handling between poses: a smooth (raised-cosine) slerp with a little hand shake.
  void move_to(const Quat& target, double seconds) {
    const Quat q0 = q_;
    const long n = ticks(seconds);
    for (long i = 1; i <= n; ++i) {
      const double u = static_cast<double>(i) / static_cast<double>(n);
      const double s = 0.5 * (1.0 - std::cos(kPi * u));
      const double shake = 0.02 * std::sin(kPi * u);
      const Quat qs = q0.slerp(s, target) *
                      estimation::quat_exp(
                          shake * Vec3(std::sin(17.0 * u), std::cos(23.0 * u), std::sin(29.0 * u)));
      step_to(i == n ? target : qs);
    }
  }

  // Turns about the world vertical at a rate ramping linearly from r0 to r1 (rad/s).
  void turn(double r0, double r1, double seconds) {
    const long n = ticks(seconds);
    for (long i = 0; i < n; ++i) {
      const double u = (static_cast<double>(i) + 0.5) / static_cast<double>(n);
      const double r = r0 + (r1 - r0) * u;
      const Quat next = estimation::quat_exp(kUp * (r * dt())) * q_;
      step_to(next);
    }
  }

  long ticks(double seconds) const { return static_cast<long>(seconds * o_.imu_rate_hz + 0.5); }
  double uniform(double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng_); }
  bool ok() const { return ok_ && !w_->failed(); }

 private:
  Vec3 noise(double sigma) {
    std::normal_distribution<double> n(0.0, sigma);
    return Vec3(n(rng_), n(rng_), n(rng_));
  }
  const Truth& t_;
  const Options& o_;
  hal::RecordingWriter* w_;
  std::mt19937_64 rng_;
  Vec3 h_w_;
  Quat q_ = Quat::Identity();
  int64_t t_us_ = 0, dt_us_ = 10000, dt_mag_us_ = 20000, next_mag_us_ = 0;
  bool ok_ = true;
};

// An attitude with sensor direction `d_s` pointing up, a yaw and a small level error.
Quat pose_up(const Vec3& d_s, double yaw, const Vec3& tilt) {
  const Quat up = estimation::rotation_between(d_s, kUp);
  return (estimation::quat_exp(tilt) * estimation::quat_exp(kUp * yaw) * up).normalized();
}

void six_position(Generator& g, const Options& o) {
  std::vector<Vec3> dirs = {Vec3(0, 0, 1),  Vec3(0, 0, -1), Vec3(1, 0, 0),
                            Vec3(-1, 0, 0), Vec3(0, 1, 0),  Vec3(0, -1, 0)};
  for (int sx = 1; sx >= -1; sx -= 2)
    for (int sy = 1; sy >= -1; sy -= 2)
      for (int sz = 1; sz >= -1; sz -= 2) dirs.emplace_back(sx, sy, sz);
  int n = std::min(std::max(o.poses, 1), static_cast<int>(dirs.size()));
  if (o.bad == "too-few") n = 5;
  if (o.bad == "no-span") {
    // All poses near z up: tilts of up to 25 deg about assorted horizontal axes.
    dirs.clear();
    for (int k = 0; k < 8; ++k) {
      const double a = 2.0 * kPi * k / 8.0, tilt = (10.0 + 2.0 * k) * kDegToRad;
      dirs.push_back(
          Vec3(std::sin(tilt) * std::cos(a), std::sin(tilt) * std::sin(a), std::cos(tilt)));
    }
    n = 8;
  }
  for (int k = 0; k < n; ++k) {
    const Vec3 tilt(g.uniform(-0.02, 0.02), g.uniform(-0.02, 0.02), 0.0);
    const Quat target = pose_up(dirs[static_cast<std::size_t>(k)], g.uniform(-kPi, kPi), tilt);
    if (k == 0)
      g.set_q(target);
    else
      g.move_to(target, 3.0);
    if (o.bad == "motion" && k == 3) {
      // The hand never let go: a slow 2 deg wobble at 0.25 Hz through the whole pose.
      const Quat base = g.q();
      const long m = g.ticks(o.hold_s);
      for (long i = 1; i <= m; ++i) {
        const double t = static_cast<double>(i) * g.dt();
        const double ang = 2.0 * kDegToRad * std::sin(2.0 * kPi * 0.25 * t);
        g.step_to(estimation::quat_exp(Vec3(ang, 0.6 * ang, 0.0)) * base);
      }
    } else {
      g.hold(o.hold_s);
    }
  }
}

void turntable(Generator& g, const Options& o) {
  const double w = o.rate_deg_s * kDegToRad;
  for (int axis = 0; axis < 3; ++axis) {
    Vec3 d = Vec3::Zero();
    d(axis) = 1.0;
    const Quat target = pose_up(d, g.uniform(-kPi, kPi), Vec3(0.003, -0.002, 0.0));
    if (axis == 0)
      g.set_q(target);
    else
      g.move_to(target, 3.0);
    g.hold(3.0);
    g.turn(0.0, w, 1.0);
    g.turn(w, w, o.hold_s);
    g.turn(w, 0.0, 1.0);
    g.hold(2.0);
    if (!(o.bad == "too-few" && axis == 2)) {
      g.turn(0.0, -w, 1.0);
      g.turn(-w, -w, o.hold_s);
      g.turn(-w, 0.0, 1.0);
      g.hold(2.0);
    }
  }
}

void mag_rotation(Generator& g, const Options& o) {
  g.set_q(pose_up(Vec3(0, 0, 1), 0.3, Vec3::Zero()));
  g.hold(2.0);
  if (o.bad == "one-plane") {
    // Turned flat on a table, about the vertical only.
    g.turn(0.0, 0.6, 2.0);
    g.turn(0.6, 0.6, 60.0);
    g.turn(0.6, 0.0, 2.0);
  } else {
    // Tumbling through all orientations: body rates of incommensurate frequencies.
    const long n = g.ticks(90.0);
    for (long i = 0; i < n; ++i) {
      const double t = static_cast<double>(i) * g.dt();
      const Vec3 w_s(0.9 * std::sin(0.21 * t) + 0.25, 0.8 * std::sin(0.13 * t + 1.0),
                     0.7 * std::sin(0.17 * t + 2.0) + 0.15);
      g.step_to(g.q() * estimation::quat_exp(w_s * g.dt()));
    }
  }
  g.hold(2.0);
}

void walk(Generator& g) {
  g.set_q(pose_up(Vec3(0, 0, 1), 0.0, Vec3::Zero()));
  g.hold(5.0);
  const double f = 1.8;  // steps per second
  const long n = g.ticks(30.0);
  for (long i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) * g.dt();
    const double ph = 2.0 * kPi * f * t;
    const Vec3 a_w(1.2 * std::sin(ph + 0.4), 0.3 * std::sin(0.5 * ph),
                   kWalkVerticalAmplitude * std::sin(ph) + 0.8 * std::sin(2.0 * ph + 1.0));
    g.tick(Vec3::Zero(), a_w);
  }
  g.hold(5.0);
}

std::string num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  std::string s = buf;
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}
std::string vec(const Vec3& v) {
  return "[" + num(v(0)) + ", " + num(v(1)) + ", " + num(v(2)) + "]";
}
std::string mat(const Mat3& m) {
  return "[" + vec(m.row(0).transpose()) + ", " + vec(m.row(1).transpose()) + ", " +
         vec(m.row(2).transpose()) + "]";
}

}  // namespace

ImuSample corrupt(const Truth& t, const ImuSample& clean) {
  ImuSample s = clean;
  if (s.has_acc) {
    // raw = K M f + b: K M is the inverse of the correction T (calibration.hpp).
    const Mat3 km = calibration::accel_matrix_from_errors(
                        calibration::AccelErrors{t.acc_scale_error, t.acc_nonorth_rad})
                        .inverse();
    s.acc = km * clean.acc + t.acc_bias;
  }
  if (s.has_gyr) s.gyr = (Vec3::Ones() + t.gyr_scale_error).cwiseProduct(clean.gyr) + t.gyr_bias;
  return s;
}

MagSample corrupt(const Truth& t, const MagSample& clean) {
  MagSample m = clean;
  // raw = S h + hard_iron with S = A^-1, A the symmetric soft-iron correction.
  m.mag = t.soft_iron.inverse() * clean.mag + t.hard_iron;
  return m;
}

bool rewrite_with_errors(const Truth& t, const std::string& in_path, const std::string& out_path,
                         std::string* err, CorruptStats* stats, std::FILE* diag) {
  CorruptStats local;
  CorruptStats& st = stats ? *stats : local;
  st = CorruptStats{};
  if (in_path == out_path) {
    if (err) *err = out_path + ": cannot rewrite a recording in place";
    return false;
  }
  hal::RecordingReader in(in_path, diag);
  if (!in.ok()) {
    if (err) *err = in.error();
    return false;
  }
  std::vector<std::pair<std::string, std::string>> meta = in.metadata();
  meta.emplace_back("sensor-errors", "injected by hips-sim-calib (uncalibrated unit)");
  hal::RecordingWriter w;
  if (!w.open(out_path, meta, err)) return false;
  hal::InputEvent e;
  bool ok = true;
  while (ok && in.next(e)) {
    switch (e.kind) {
      case hal::EventKind::kImu:
        ok = w.write_imu(corrupt(t, e.imu));
        ++st.imu;
        break;
      case hal::EventKind::kMag:
        ok = w.write_mag(corrupt(t, e.mag));
        ++st.mag;
        break;
      case hal::EventKind::kTag:
        ok = w.write_tag(e.tag);
        ++st.other;
        break;
      case hal::EventKind::kAnnotation:
        ok = w.write_note(e.note);
        ++st.other;
        break;
    }
  }
  st.rows_bad = in.stats().rows_bad;
  ok = ok && w.flush(false);
  w.close();
  if (!ok) {
    if (err) *err = out_path + ": write failed";
    return false;
  }
  return true;
}

calibration::Calibration Truth::ideal_calibration() const {
  calibration::Calibration c;
  c.accel.valid = true;
  c.accel.bias = acc_bias;
  c.accel.matrix = calibration::accel_matrix_from_errors(
      calibration::AccelErrors{acc_scale_error, acc_nonorth_rad});
  c.gyro.bias_valid = c.gyro.scale_valid = true;
  c.gyro.bias = gyr_bias;
  c.gyro.scale_error = gyr_scale_error;
  c.mag.valid = true;
  c.mag.hard_iron = hard_iron;
  c.mag.soft_iron = soft_iron;
  c.mag.field_ut = field_ut;
  return c;
}

bool write_recording(const std::string& scenario, const Truth& truth, const Options& opt,
                     const std::string& path, std::string* err) {
  const bool known = scenario == "six-position" || scenario == "turntable" ||
                     scenario == "mag-rotation" || scenario == "walk";
  if (!known) {
    if (err) *err = "unknown scenario '" + scenario + "'";
    return false;
  }
  const bool bad_ok = opt.bad.empty() ||
                      (scenario == "six-position" &&
                       (opt.bad == "too-few" || opt.bad == "motion" || opt.bad == "no-span")) ||
                      (scenario == "turntable" && opt.bad == "too-few") ||
                      (scenario == "mag-rotation" && opt.bad == "one-plane");
  if (!bad_ok) {
    if (err) *err = "--bad " + opt.bad + " does not apply to " + scenario;
    return false;
  }
  if (!(opt.imu_rate_hz >= 20.0 && opt.imu_rate_hz <= 2000.0) ||
      !(opt.mag_rate_hz >= 5.0 && opt.mag_rate_hz <= 1000.0) || !(opt.rate_deg_s > 0.0) ||
      !(opt.hold_s > 0.0)) {
    if (err) *err = "rates and hold time must be positive (IMU 20..2000 Hz, mag 5..1000 Hz)";
    return false;
  }
  hal::RecordingWriter w;
  std::vector<std::pair<std::string, std::string>> meta = {
      {"device", "hips-sim-calib " + scenario + (opt.bad.empty() ? "" : " --bad " + opt.bad)},
      {"mount", "calibration jig (raw sensor frame)"},
      {"sim-seed", std::to_string(opt.seed)}};
  if (!w.open(path, meta, err)) return false;
  Generator g(truth, opt, &w);
  if (scenario == "six-position") six_position(g, opt);
  if (scenario == "turntable") turntable(g, opt);
  if (scenario == "mag-rotation") mag_rotation(g, opt);
  if (scenario == "walk") walk(g);
  const bool ok = g.ok() && w.flush(false);
  w.close();
  if (!ok && err) *err = path + ": write failed";
  return ok;
}

std::string format_truth(const Truth& t, const std::string& scenario, const Options& opt) {
  const calibration::Calibration c = t.ideal_calibration();
  std::string s = "# Errors injected by hips-sim-calib (docs/calibration.md, truth file)\n";
  s += "[hips-calibration-truth]\nversion = 1\nscenario = \"" + scenario + "\"\n";
  s += "bad = \"" + opt.bad + "\"\nseed = " + std::to_string(opt.seed) + "\n";
  s += "\n[accelerometer]\nbias = " + vec(t.acc_bias) +
       "\nscale_error = " + vec(t.acc_scale_error) +
       "\nnonorthogonality_deg = " + vec(t.acc_nonorth_rad * kRadToDeg) +
       "\nmatrix = " + mat(c.accel.matrix) + "\nnoise = " + num(t.acc_noise) + "\n";
  s += "\n[gyroscope]\nbias = " + vec(t.gyr_bias) + "\nscale_error = " + vec(t.gyr_scale_error) +
       "\nnoise = " + num(t.gyr_noise) + "\n";
  if (scenario == "turntable") s += "rate_deg_s = " + num(opt.rate_deg_s) + "\n";
  s += "\n[magnetometer]\nhard_iron = " + vec(t.hard_iron) + "\nsoft_iron = " + mat(t.soft_iron) +
       "\nfield_ut = " + num(t.field_ut) + "\ndip_deg = " + num(t.dip_deg) +
       "\nnoise = " + num(t.mag_noise) + "\n";
  return s;
}

bool write_truth(const std::string& path, const Truth& t, const std::string& scenario,
                 const Options& opt, std::string* err) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) {
    if (err) *err = path + ": cannot create";
    return false;
  }
  const std::string s = format_truth(t, scenario, opt);
  const bool ok = std::fwrite(s.data(), 1, s.size(), f) == s.size();
  if (std::fclose(f) != 0 || !ok) {
    if (err) *err = path + ": write failed";
    return false;
  }
  return true;
}

}  // namespace hips::simcal
