// Accelerometer six-position calibration with non-orthogonality, gyro bias from the static
// poses, gyro scale from a turntable (RISING design section 5.4 as corrected by docs/math.md
// section 7).
#pragma once

#include <string>
#include <vector>

#include "firmware/calibration/calibration.hpp"
#include "firmware/calibration/static_segments.hpp"

namespace hips::calibration {

struct AccelFitParams {
  double gravity = kGravity;  ///< K of the six-position formula, m/s^2
  int min_orientations = 6;
  int full_model_orientations = 9;    ///< below this, non-orthogonality is not estimated
  double same_orientation_deg = 8.0;  ///< segments closer than this are one orientation
  double span_min_cos = 0.5;          ///< each axis must have pointed up and down this far
  double max_residual_rms = 0.05;     ///< m/s^2 over the orientations
  double gyro_mean_spread_max = 0.2 * kDegToRad;  ///< rad/s: a segment's gyro mean vs the rest
  bool refuse_on_moving_segment = true;
};

/// One distinct orientation (one or more static segments merged).
struct Orientation {
  Vec3 acc_mean = Vec3::Zero();
  long n = 0;
  int64_t t0_us = 0;
};

struct AccelFitResult {
  bool ok = false;
  std::string reason;  ///< why it was refused (one line)
  AccelCalibration accel;
  AccelErrors errors;  ///< scale errors and non-orthogonality of accel.matrix
  bool nonorthogonality_estimated = false;
  Vec3 classic_bias = Vec3::Zero();  ///< the six-position closed form (the initial guess)
  Vec3 classic_scale_error = Vec3::Zero();
  double residual_rms = 0.0;  ///< m/s^2, | |T(a-b)| - g | over the orientations
  int iterations = 0;
  std::vector<Orientation> orientations;
  GyroCalibration gyro;        ///< bias from the static segments (bias_valid)
  double gyro_bias_std = 0.0;  ///< rad/s, standard error of the mean (per axis max)
};

/// Fits bias, scale and non-orthogonality from the static segments of a six-position
/// recording. Refuses (ok = false, reason) on: fewer usable orientations than needed, poses that
/// do not span the axes, a pose with motion, a residual too large, a rank-deficient fit.
AccelFitResult fit_accelerometer(const SegmentReport& segs, const AccelFitParams& p = {});

struct GyroScaleParams {
  double rate_rad_s = 0.0;                 ///< the turntable's known rate (required)
  double min_rate_fraction = 0.5;          ///< a segment turns at least this fraction of the rate
  double max_cross_axis = 0.2;             ///< off-axis / on-axis rate of a rotation segment
  double max_scale_error = 0.05;           ///< |S| beyond this: the rate does not match
  double max_asymmetry = 1.0 * kDegToRad;  ///< rad/s: |w_cl + w_ccl| / 2 beyond this: refused
  double max_repeat_spread = 0.005;        ///< relative spread of repeated segments of one sense
};

struct GyroScaleResult {
  bool ok = false;
  std::string reason;
  Vec3 scale_error = Vec3::Zero();      ///< S per axis
  Vec3 w_cl = Vec3::Zero();             ///< mean reading turning the positive way, rad/s
  Vec3 w_ccl = Vec3::Zero();            ///< mean reading turning the negative way, rad/s
  Vec3 bias_from_turns = Vec3::Zero();  ///< (w_cl + w_ccl) / 2, rad/s
  int segments_used = 0;
};

/// Turntable: segments at a steady, large rate about each axis, both senses.
/// S = (w_cl - w_ccl) / (2 w) - 1 where w_cl is the sense that reads positive on that axis.
GyroScaleResult fit_gyro_scale(const SegmentReport& segs, const GyroScaleParams& p);

/// The segment parameters used for turntable recordings: the accelerometer may see a constant
/// centripetal term and a slightly tilted table, so only the gyro judges steadiness.
SegmentParams turntable_segment_params();

}  // namespace hips::calibration
