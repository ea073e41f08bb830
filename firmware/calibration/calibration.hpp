// The unit's calibration: what the firmware applies to raw sensor values, on the device and in
// playback alike (docs/calibration.md). Value type only; apply() is allocation-free.
#pragma once

#include "firmware/estimation/types.hpp"

namespace hips::calibration {

/// Accelerometer model: a_cal = T (a_raw - bias). T is lower triangular (scale and
/// non-orthogonality of the triad); the triad's overall rotation is not observable from static
/// poses and belongs to the mounting rotation of the unit's configuration.
struct AccelCalibration {
  bool valid = false;
  Vec3 bias = Vec3::Zero();        ///< m/s^2, raw sensor frame
  Mat3 matrix = Mat3::Identity();  ///< T, dimensionless
};

/// Gyroscope model: w_cal = (w_raw - bias) ./ (1 + scale_error), per axis.
struct GyroCalibration {
  bool bias_valid = false;
  bool scale_valid = false;
  Vec3 bias = Vec3::Zero();         ///< rad/s
  Vec3 scale_error = Vec3::Zero();  ///< S of docs/math.md section 7 (0 = ideal), dimensionless
};

/// Magnetometer model: m_cal = soft_iron (m_raw - hard_iron), soft_iron symmetric.
struct MagCalibration {
  bool valid = false;
  Vec3 hard_iron = Vec3::Zero();      ///< uT
  Mat3 soft_iron = Mat3::Identity();  ///< A, dimensionless
  double field_ut = 0.0;              ///< |m_cal| the fit produced (informational), uT
};

/// The walker: Weinberg constant and activity threshold (docs/math.md section 3).
struct WalkerCalibration {
  bool step_k_valid = false;
  bool activity_valid = false;
  double step_k = 0.0;              ///< m/(m/s^2)^(1/4)
  double activity_threshold = 0.0;  ///< variance of vertical acceleration, m^2/s^4
};

struct Calibration {
  int version = 1;  ///< file format version this was read from / will be written as
  AccelCalibration accel;
  GyroCalibration gyro;
  MagCalibration mag;
  WalkerCalibration walker;
};

/// Per-axis scale errors s_i and non-orthogonality angles (rad) of an accelerometer correction
/// T: the raw triad reads K M f with K = diag(1 + s) and M = T^-1 with unit rows normalised.
/// angles = (yx, zx, zy): the y axis leans towards x by yx; the z axis towards x by zx and
/// towards y by zy (docs/calibration.md).
struct AccelErrors {
  Vec3 scale_error = Vec3::Zero();
  Vec3 nonorthogonality_rad = Vec3::Zero();
};
AccelErrors accel_errors(const Mat3& T);

/// The correction T that undoes raw = K M f (inverse of accel_errors).
Mat3 accel_matrix_from_errors(const AccelErrors& e);

/// Applies the calibration to a raw sample in place (only the parts that are valid).
void apply(const Calibration& c, ImuSample& s);
void apply(const Calibration& c, MagSample& s);

}  // namespace hips::calibration
