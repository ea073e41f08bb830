// The unit's configuration file (TOML), shared by `hips replay --config` and `hips run`.
// Documented in docs/configuration.md. Unknown keys are errors (a typo must not silently
// fall back to a default on a life-safety device).
#pragma once

#include <optional>
#include <string>

#include "firmware/app/navigator.hpp"

namespace hips::app {

struct Config {
  est::NavigatorSettings nav;       ///< estimator settings (defaults from params.hpp)
  std::optional<double> step_k;     ///< [walker] step_k
  std::optional<double> activity_threshold;  ///< [walker] activity_threshold (m^2/s^4)
  AttitudeKind attitude = AttitudeKind::kEkf;  ///< [estimator] attitude = "ekf" | "complementary"
  Quat q_bs = Quat::Identity();     ///< [mount] rpy_deg = [roll, pitch, yaw] of sensor in body
  bool mount_set = false;
  std::optional<double> declination_deg;  ///< [site] declination_deg
  std::string tags_path;            ///< [site] tags = "tags.csv" (relative to the config file)
  std::string calibration_path;     ///< [unit] calibration = "calib.toml"
  std::string source_path;          ///< the file this came from
};

/// Loads `path` into `cfg` (starting from cfg's current values). False with *err naming the
/// file, line and key on any problem.
bool load_config(const std::string& path, Config& cfg, std::string* err);

/// The body-from-sensor rotation of a mounting given as roll, pitch, yaw (deg, ZYX).
Quat mount_from_rpy_deg(double roll, double pitch, double yaw);

}  // namespace hips::app
