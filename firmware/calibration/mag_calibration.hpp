// Magnetometer hard/soft-iron calibration by ellipsoid fit (RISING design section 5.4): an
// algebraic least-squares quadric fit gives the start, a Gauss-Newton on | |A (m - b)| - F |
// refines it.
#pragma once

#include <string>
#include <vector>

#include "firmware/calibration/calibration.hpp"

namespace hips::calibration {

struct MagFitParams {
  /// Local field magnitude in uT (e.g. from a world magnetic model). When 0 the field's scale
  /// is not observable from the turn: A is then normalised to det(A) = 1 and F estimated.
  double field_ut = 0.0;
  int min_samples = 200;
  double min_coverage = 0.5;            ///< fraction of the 72 equal-area direction bins hit
  double min_spread_eigenvalue = 0.05;  ///< smallest eigenvalue of E[u u^T] (1/3 when uniform)
  double max_residual_rms_ut = 2.0;
  double max_residual_fraction = 0.05;  ///< of F
};

struct MagFitResult {
  bool ok = false;
  std::string reason;
  MagCalibration mag;
  double residual_rms_ut = 0.0;            ///< rms of |A(m-b)| - F, uT
  double algebraic_residual_rms_ut = 0.0;  ///< same for the algebraic start
  double coverage = 0.0;  ///< fraction of direction bins hit (calibrated directions)
  Vec3 spread_eigenvalues = Vec3::Zero();  ///< of the calibrated direction covariance, ascending
  int iterations = 0;
  long samples = 0;
};

/// Direction coverage of a set of vectors about `center`: fraction of 72 equal-area bins
/// (6 bands in z x 12 sectors) hit, and the eigenvalues of E[u u^T] (ascending).
void direction_coverage(const std::vector<MagSample>& m, const Vec3& center, const Mat3& A,
                        double* coverage, Vec3* eigenvalues);

MagFitResult fit_magnetometer(const std::vector<MagSample>& samples, const MagFitParams& p = {});

}  // namespace hips::calibration
