// Simulated calibration recordings with KNOWN sensor errors (docs/formats.md section 1), for the
// tests of firmware/calibration and for trying the `hips calibrate-*` commands.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "firmware/calibration/calibration.hpp"
#include "firmware/estimation/types.hpp"

namespace hips::simcal {

/// The injected errors. Raw = K M f + b + noise for the accelerometer (K = diag(1 + scale),
/// M lower triangular with unit rows, calibration::accel_errors convention); raw gyro =
/// (1 + scale) .* w + b + noise; raw mag = S (h + noise_free) + hard_iron + noise with S the
/// inverse of the symmetric soft_iron correction.
struct Truth {
  Vec3 acc_bias{0.12, -0.08, 0.20};  ///< m/s^2
  Vec3 acc_scale_error{0.012, -0.008, 0.005};
  Vec3 acc_nonorth_rad{0.4 * kDegToRad, -0.3 * kDegToRad, 0.25 * kDegToRad};
  Vec3 gyr_bias{0.6 * kDegToRad, -0.4 * kDegToRad, 0.25 * kDegToRad};  ///< rad/s
  Vec3 gyr_scale_error{0.015, -0.010, 0.007};
  Vec3 hard_iron{12.0, -7.5, 20.0};  ///< uT
  Mat3 soft_iron = (Mat3() << 1.06, 0.03, -0.02, 0.03, 0.95, 0.015, -0.02, 0.015, 1.02)
                       .finished();  ///< correction A, symmetric
  double field_ut = 48.0;            ///< |h|
  double dip_deg = 60.0;             ///< field dip below horizontal
  double acc_noise = 0.015;          ///< m/s^2, per sample std
  double gyr_noise = 0.002;          ///< rad/s
  double mag_noise = 0.3;            ///< uT
  /// The calibration that exactly undoes these errors.
  calibration::Calibration ideal_calibration() const;
};

struct Options {
  double imu_rate_hz = 100.0;
  double mag_rate_hz = 50.0;
  uint64_t seed = 1;
  std::string bad;           ///< "", "too-few", "motion", "one-plane", "no-span"
  double rate_deg_s = 90.0;  ///< turntable
  double hold_s = 10.0;      ///< per pose / per turn
  int poses = 14;            ///< six-position: 6 axis poses + up to 8 corner poses
};

/// Scenarios: "six-position", "turntable", "mag-rotation", "walk".
/// Writes the recording to `path`. False with *err on a bad scenario/option or an I/O error.
bool write_recording(const std::string& scenario, const Truth& truth, const Options& opt,
                     const std::string& path, std::string* err);

/// The truth as TOML ([hips-calibration-truth] version = 1; docs/calibration.md).
std::string format_truth(const Truth& t, const std::string& scenario, const Options& opt);
bool write_truth(const std::string& path, const Truth& t, const std::string& scenario,
                 const Options& opt, std::string* err);

/// The deterministic part of the error model above applied to a clean sample (no noise is
/// added: write_recording adds the Truth's noise after this, and a simulated walk already has
/// its own). Only the parts present (has_acc / has_gyr) are changed; t_us is kept.
ImuSample corrupt(const Truth& t, const ImuSample& clean);
MagSample corrupt(const Truth& t, const MagSample& clean);

/// What rewrite_with_errors met.
struct CorruptStats {
  long imu = 0, mag = 0, other = 0;  ///< rows/events copied (other = tags and annotations)
  long rows_bad = 0;                 ///< damaged input rows the reader skipped
};

/// Rewrites the recording `in_path` to `out_path` with the errors of `t` applied to every IMU
/// and magnetometer sample (corrupt(), no extra noise); tag and annotation rows and the header
/// metadata are kept, and one metadata line `sensor-errors` is appended saying so. Damaged input
/// rows are skipped and counted (the reader reports them to `diag`, may be nullptr).
/// False with *err naming the file when the input cannot be read or the output written.
bool rewrite_with_errors(const Truth& t, const std::string& in_path, const std::string& out_path,
                         std::string* err, CorruptStats* stats = nullptr,
                         std::FILE* diag = nullptr);

/// Still/walk vertical-acceleration variances the `walk` scenario produces (m^2/s^4).
inline constexpr double kWalkVerticalAmplitude = 2.5;  ///< m/s^2, first harmonic

}  // namespace hips::simcal
