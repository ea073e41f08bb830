#include "firmware/calibration/commands.hpp"

#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include "base/command_line.hpp"
#include "base/ranges.hpp"
#include "firmware/calibration/calibration_file.hpp"
#include "firmware/calibration/imu_calibration.hpp"
#include "firmware/calibration/mag_calibration.hpp"
#include "firmware/calibration/static_segments.hpp"
#include "firmware/calibration/walker_calibration.hpp"

namespace hips::calibration {
namespace {

struct Args {
  std::string recording;
  std::string out;
  std::optional<double> value;  // the command's one numeric option
};

/// The recording, -o and the command's one number option `opt` (in `range`, maybe `required`);
/// an exit code when the command ends here (help, usage error).
std::optional<int> parse_args(int argc, char** argv, const char* description, const char* opt,
                              const base::Range& range, const char* opt_help, bool required,
                              Args& a) {
  base::CommandLine cl(argc > 0 ? argv[0] : "calibrate", description);
  cl.input("RECORDING", a.recording, "the recording, docs/formats.md section 1");
  cl.output("-o", a.out, "the calibration file (TOML), merged into when it exists");
  CLI::Option* number = cl.number(opt, a.value, range, opt_help);
  if (required) number->required();
  if (const std::optional<int> done = cl.parse(argc, argv)) return done;
  a.recording = base::input_path(a.recording);
  if (a.out == "-") a.out.clear();
  return std::nullopt;
}

// The ranges of the commands' numbers: what the fitting models hold for.
constexpr base::Range kGravity{"local gravity", 9.7, 9.9, true, "m/s^2", "g on Earth's surface"};
constexpr base::Range kTurntableRate{
    "turntable rate", 0.0, 2000.0, true, "deg/s", "the gyroscope's full scale"};
constexpr base::Range kFieldUt{"local field", 10.0, 100.0,
                               true,          "uT", "the Earth's field is 25-65 uT"};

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
  Args a;
  if (const std::optional<int> done =
          parse_args(argc, argv,
                     "Accelerometer bias, scale and non-orthogonality and gyroscope bias from a "
                     "recording of static poses.",
                     "--gravity", kGravity, "the local gravity", false, a))
    return *done;
  AccelFitParams fp;
  if (a.value) fp.gravity = *a.value;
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
                r.nonorthogonality_estimated ? ""
                                             : " (fewer than 9 orientations: "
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
  Args a;
  if (const std::optional<int> done =
          parse_args(argc, argv, "Gyroscope scale from a turntable recording (both directions).",
                     "--rate", kTurntableRate, "the turntable's rate", true, a))
    return *done;
  Calibration c;
  std::string err;
  if (!load_existing(a.out, &c, &err)) return refuse(name, err);
  SegmentReport segs;
  if (!find_segments(a.recording, turntable_segment_params(), &segs, &err))
    return refuse(name, err);
  GyroScaleParams gp;
  gp.rate_rad_s = *a.value * kDegToRad;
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
  Args a;
  if (const std::optional<int> done =
          parse_args(argc, argv,
                     "Magnetometer hard and soft iron from a recording turned in every "
                     "direction.",
                     "--field", kFieldUt, "the local field's magnitude", false, a))
    return *done;
  MagFitParams mp;
  if (a.value) mp.field_ut = *a.value;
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
  Args a;
  if (const std::optional<int> done =
          parse_args(argc, argv,
                     "The walker's activity threshold (and --step-k K) from a walk "
                     "with still periods, into a calibration file.",
                     "--step-k", base::ranges::kStepK, "the walker's step constant K", false, a))
    return *done;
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
  if (a.value) {
    c.walker.step_k = *a.value;
    c.walker.step_k_valid = true;
  }
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "windows still %d walking %d; still p90 %.4g, walking p10 %.4g m^2/s^4\n"
                "activity threshold %.4g m^2/s^4\n",
                r.still_windows, r.walk_windows, r.still_p90, r.walk_p10, r.threshold);
  return save(name, a, c, buf);
}

}  // namespace hips::calibration
