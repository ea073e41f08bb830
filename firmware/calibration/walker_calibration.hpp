// The walker's activity threshold alpha (docs/math.md section 3): the variance of vertical
// acceleration over a window, while walking and while standing still, from one walk.
// The step constant K is the lead's `hips calibrate-step` (docs/formats.md section 5).
#pragma once

#include <string>
#include <vector>

#include "firmware/estimation/types.hpp"

namespace hips::calibration {

struct ActivityParams {
  double window_s = 1.0;   ///< the activity window (must match the estimator's)
  double min_ratio = 4.0;  ///< walking p10 / still p90 below this: refused (overlap)
  int min_windows = 2;     ///< of each class
};

struct ActivityResult {
  bool ok = false;
  std::string reason;
  double threshold = 0.0;  ///< m^2/s^4
  double still_p90 = 0.0;  ///< m^2/s^4, 90th percentile of the still windows
  double walk_p10 = 0.0;   ///< m^2/s^4, 10th percentile of the walking windows
  int still_windows = 0, walk_windows = 0;
};

/// Splits the windows of a walk (with still periods, e.g. at start and end) into two classes
/// on log-variance (largest between-class variance) and puts the threshold at the geometric
/// mean of the still p90 and walking p10.
ActivityResult fit_activity_threshold(const std::vector<ImuSample>& imu,
                                      const ActivityParams& p = {});

}  // namespace hips::calibration
