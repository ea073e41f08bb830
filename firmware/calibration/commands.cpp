#include "firmware/calibration/commands.hpp"

#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "firmware/calibration/calibration_file.hpp"
#include "firmware/calibration/imu_calibration.hpp"
#include "firmware/calibration/mag_calibration.hpp"
#include "firmware/calibration/static_segments.hpp"
#include "firmware/calibration/walker_calibration.hpp"

namespace hips::calib {
namespace {

struct Args {
  std::string recording;
  std::string out;
  double value = 0.0;   // the command's one numeric option
  bool have_value = false;
  bool help = false;
};

// Parses RECORDING [-o FILE] [<opt> NUMBER]; false on a usage error (message printed).
bool parse_args(int argc, char** argv, const char* opt, const char* usage, Args* a) {
  const char* name = argc > 0 ? argv[0] : "calibrate";
  for (int i = 1; i < argc; ++i) {
    const std::string s = argv[i];
    if (s == "-h" || s == "--help") {
      a->help = true;
      std::printf("usage: hips %s %s\n", name, usage);
      return true;
    }
    if (s == "-o" || (opt && s == opt)) {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "hips %s: %s needs a value\nusage: hips %s %s\n", name, s.c_str(),
                     name, usage);
        return false;
      }
      const std::string v = argv[++i];
      if (s == "-o") {
        a->out = v;
      } else {
        char* end = nullptr;
        a->value = std::strtod(v.c_str(), &end);
        if (end == v.c_str() || *end != '\0' || !std::isfinite(a->value)) {
          std::fprintf(stderr, "hips %s: %s: not a number: '%s'\nusage: hips %s %s\n", name,
                       s.c_str(), v.c_str(), name, usage);
          return false;
        }
        a->have_value = true;
      }
    } else if (!s.empty() && s[0] == '-') {
      std::fprintf(stderr, "hips %s: unknown option '%s'\nusage: hips %s %s\n", name, s.c_str(),
                   name, usage);
      return false;
    } else if (a->recording.empty()) {
      a->recording = s;
    } else {
      std::fprintf(stderr, "hips %s: unexpected argument '%s'\nusage: hips %s %s\n", name,
                   s.c_str(), name, usage);
      return false;
    }
  }
  if (a->recording.empty()) {
    std::fprintf(stderr, "hips %s: missing RECORDING\nusage: hips %s %s\n", name, name, usage);
    return false;
  }
  return true;
}

// Loads the file to merge into (a missing file is an empty calibration).
bool load_existing(const std::string& path, Calibration* c, std::string* err) {
  *c = Calibration{};
  if (path.empty()) return true;
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) return true;
  std::fclose(f);
  return read_calibration(path, c, err);
}

int refuse(const char* name, const std::string& why) {
  std::fprintf(stderr, "hips %s: refused: %s\n", name, why.c_str());
  return 1;
}

int save(const char* name, const Args& a, const Calibration& c, const std::string& summary) {
  const std::string note = std::string("written by hips ") + name + " from " + a.recording;
  if (a.out.empty()) {
    std::fputs(format_calibration(c, note).c_str(), stdout);
    std::fputs(summary.c_str(), stderr);
    return 0;
  }
  std::string err;
  if (!write_calibration(a.out, c, &err, note)) return refuse(name, err);
  std::fputs(summary.c_str(), stdout);
  std::printf("wrote %s\n", a.out.c_str());
  return 0;
}

std::string segment_lines(const SegmentReport& r) {
  std::string s;
  char buf[320];
  for (const auto& g : r.accepted) {
    std::snprintf(buf, sizeof buf,
                  "  static %8.2f..%8.2f s  acc %9.5f %9.5f %9.5f  gyr(deg/s) %8.4f %8.4f %8.4f  "
                  "std acc %.4f gyr %.4f\n",
                  1e-6 * static_cast<double>(g.t0_us), 1e-6 * static_cast<double>(g.t1_us),
                  g.acc_mean(0), g.acc_mean(1), g.acc_mean(2), g.gyr_mean(0) * kRadToDeg,
                  g.gyr_mean(1) * kRadToDeg, g.gyr_mean(2) * kRadToDeg, g.acc_std.maxCoeff(),
                  g.gyr_std.maxCoeff() * kRadToDeg);
    s += buf;
  }
  for (const auto& g : r.rejected) {
    std::snprintf(buf, sizeof buf, "  rejected %8.2f..%8.2f s: %s\n",
                  1e-6 * static_cast<double>(g.seg.t0_us), 1e-6 * static_cast<double>(g.seg.t1_us),
                  g.why.c_str());
    s += buf;
  }
  return s;
}

}  // namespace

int cmd_calibrate_imu(int argc, char** argv) {
  const char* name = "calibrate-imu";
  const char* usage = "RECORDING [-o CALIB.toml] [--gravity M_S2]";
  Args a;
  if (!parse_args(argc, argv, "--gravity", usage, &a)) return 2;
  if (a.help) return 0;
  AccelFitParams fp;
  if (a.have_value) {
    if (!(a.value > 9.7 && a.value < 9.9)) return refuse(name, "--gravity must lie in 9.7..9.9");
    fp.gravity = a.value;
  }
  Calibration c;
  std::string err;
  if (!load_existing(a.out, &c, &err)) return refuse(name, err);
  SegmentReport segs;
  if (!find_segments(a.recording, SegmentParams{}, &segs, &err)) return refuse(name, err);
  const AccelFitResult r = fit_accelerometer(segs, fp);
  if (!r.ok) {
    std::fputs(segment_lines(segs).c_str(), stderr);
    return refuse(name, a.recording + ": " + r.reason);
  }
  c.accel = r.accel;
  if (r.gyro.bias_valid) {
    c.gyro.bias = r.gyro.bias;
    c.gyro.bias_valid = true;
  }
  std::string s = segment_lines(segs);
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "orientations %zu, residual %.5f m/s^2 rms, %d iterations%s\n"
                "accel bias (m/s^2) %.5f %.5f %.5f\n"
                "accel scale error (%%) %.4f %.4f %.4f\n"
                "accel non-orthogonality yx zx zy (deg) %.4f %.4f %.4f\n"
                "gyro bias (deg/s) %.4f %.4f %.4f\n",
                r.orientations.size(), r.residual_rms, r.iterations,
                r.nonorthogonality_estimated ? "" : " (fewer than 9 orientations: "
                                                    "non-orthogonality not estimated)",
                r.accel.bias(0), r.accel.bias(1), r.accel.bias(2), 100 * r.errors.scale_error(0),
                100 * r.errors.scale_error(1), 100 * r.errors.scale_error(2),
                r.errors.nonorthogonality_rad(0) * kRadToDeg,
                r.errors.nonorthogonality_rad(1) * kRadToDeg,
                r.errors.nonorthogonality_rad(2) * kRadToDeg, c.gyro.bias(0) * kRadToDeg,
                c.gyro.bias(1) * kRadToDeg, c.gyro.bias(2) * kRadToDeg);
  s += buf;
  return save(name, a, c, s);
}

int cmd_calibrate_gyro_scale(int argc, char** argv) {
  const char* name = "calibrate-gyro-scale";
  const char* usage = "RECORDING --rate DEG_S [-o CALIB.toml]";
  Args a;
  if (!parse_args(argc, argv, "--rate", usage, &a)) return 2;
  if (a.help) return 0;
  if (!a.have_value || !(a.value > 0.0)) {
    std::fprintf(stderr, "hips %s: --rate DEG_S (> 0) is required\nusage: hips %s %s\n", name, name,
                 usage);
    return 2;
  }
  Calibration c;
  std::string err;
  if (!load_existing(a.out, &c, &err)) return refuse(name, err);
  SegmentReport segs;
  if (!find_segments(a.recording, turntable_segment_params(), &segs, &err))
    return refuse(name, err);
  GyroScaleParams gp;
  gp.rate_rad_s = a.value * kDegToRad;
  const GyroScaleResult r = fit_gyro_scale(segs, gp);
  if (!r.ok) return refuse(name, a.recording + ": " + r.reason);
  c.gyro.scale_error = r.scale_error;
  c.gyro.scale_valid = true;
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "segments %d\nw_cl (deg/s) %.4f %.4f %.4f\nw_ccl (deg/s) %.4f %.4f %.4f\n"
                "gyro scale error (%%) %.4f %.4f %.4f\n",
                r.segments_used, r.w_cl(0) * kRadToDeg, r.w_cl(1) * kRadToDeg,
                r.w_cl(2) * kRadToDeg, r.w_ccl(0) * kRadToDeg, r.w_ccl(1) * kRadToDeg,
                r.w_ccl(2) * kRadToDeg, 100 * r.scale_error(0), 100 * r.scale_error(1),
                100 * r.scale_error(2));
  return save(name, a, c, buf);
}

int cmd_calibrate_mag(int argc, char** argv) {
  const char* name = "calibrate-mag";
  const char* usage = "RECORDING [--field UT] [-o CALIB.toml]";
  Args a;
  if (!parse_args(argc, argv, "--field", usage, &a)) return 2;
  if (a.help) return 0;
  MagFitParams mp;
  if (a.have_value) {
    if (!(a.value > 10.0 && a.value < 100.0)) return refuse(name, "--field must lie in 10..100 uT");
    mp.field_ut = a.value;
  }
  Calibration c;
  std::string err;
  if (!load_existing(a.out, &c, &err)) return refuse(name, err);
  SegmentReport segs;
  std::vector<MagSample> mag;
  if (!find_segments(a.recording, SegmentParams{}, &segs, &err, &mag)) return refuse(name, err);
  const MagFitResult r = fit_magnetometer(mag, mp);
  if (!r.ok) return refuse(name, a.recording + ": " + r.reason);
  c.mag = r.mag;
  char buf[512];
  const Mat3& A = r.mag.soft_iron;
  std::snprintf(buf, sizeof buf,
                "samples %ld, residual %.3f uT rms (algebraic start %.3f), coverage %.0f%%, "
                "direction spread %.3f %.3f %.3f\nhard iron (uT) %.3f %.3f %.3f\n"
                "soft iron [[%.5f %.5f %.5f] [%.5f %.5f %.5f] [%.5f %.5f %.5f]]\nfield %.3f uT\n",
                r.samples, r.residual_rms_ut, r.algebraic_residual_rms_ut, 100 * r.coverage,
                r.spread_eigenvalues(0), r.spread_eigenvalues(1), r.spread_eigenvalues(2),
                r.mag.hard_iron(0), r.mag.hard_iron(1), r.mag.hard_iron(2), A(0, 0), A(0, 1),
                A(0, 2), A(1, 0), A(1, 1), A(1, 2), A(2, 0), A(2, 1), A(2, 2), r.mag.field_ut);
  return save(name, a, c, buf);
}

int cmd_calibrate_walker(int argc, char** argv) {
  const char* name = "calibrate-walker";
  const char* usage = "RECORDING [--step-k K] [-o CALIB.toml]";
  Args a;
  if (!parse_args(argc, argv, "--step-k", usage, &a)) return 2;
  if (a.help) return 0;
  if (a.have_value && !(a.value > 0.0)) return refuse(name, "--step-k must be positive");
  Calibration c;
  std::string err;
  if (!load_existing(a.out, &c, &err)) return refuse(name, err);
  SegmentReport segs;
  std::vector<ImuSample> imu;
  if (!find_segments(a.recording, SegmentParams{}, &segs, &err, nullptr, &imu))
    return refuse(name, err);
  const ActivityResult r = fit_activity_threshold(imu);
  if (!r.ok) return refuse(name, a.recording + ": " + r.reason);
  c.walker.activity_threshold = r.threshold;
  c.walker.activity_valid = true;
  if (a.have_value) {
    c.walker.step_k = a.value;
    c.walker.step_k_valid = true;
  }
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "windows still %d walking %d; still p90 %.4g, walking p10 %.4g m^2/s^4\n"
                "activity threshold %.4g m^2/s^4\n",
                r.still_windows, r.walk_windows, r.still_p90, r.walk_p10, r.threshold);
  return save(name, a, c, buf);
}

}  // namespace hips::calib
