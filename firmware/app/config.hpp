// The shared sections of the unit's configuration file (TOML), read by `hips replay --config`
// and `hips run` through the one loader (config_file.hpp). Documented in docs/configuration.md.
// Unknown keys are errors (a typo must not silently fall back to a default on a life-safety
// device).
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "firmware/app/config_file.hpp"
#include "firmware/app/navigator.hpp"

namespace hips::app {

struct Config {
  estimation::NavigatorSettings nav;           ///< estimator settings (defaults from params.hpp)
  std::optional<double> step_k;                ///< [walker] step_k
  std::optional<double> activity_threshold;    ///< [walker] activity_threshold (m^2/s^4)
  AttitudeKind attitude = AttitudeKind::kEkf;  ///< [estimator] attitude = "ekf" | "complementary"
  Quat q_bs = Quat::Identity();  ///< [mount] rpy_deg = [roll, pitch, yaw] of sensor in body
  bool mount_set = false;
  std::optional<std::array<double, 3>> mount_rpy_deg;  ///< [mount] rpy_deg as written
  std::optional<double> declination_deg;               ///< [site] declination_deg
  std::string tags_path;         ///< [site] tags = "tags.csv" (relative to the config file)
  std::string calibration_path;  ///< [unit] calibration = "calib.toml"
  std::string pose_udp;          ///< [output] udp = "HOST:PORT" (checked), empty = off
  std::string source_path;       ///< the file this came from
};

/// The key tables of [walker] [estimator] [site] [unit] [mount] and [output] udp, storing into
/// `cfg` (which must outlive them).
std::vector<SectionSpec> config_sections(Config& cfg);

/// Loads the shared sections of `path` into `cfg` (starting from cfg's current values), skipping
/// the `skipped` sections (the device's, for a replay). False with *err naming the file, line and
/// key on any problem.
bool load_config(const std::string& path, Config& cfg, std::string* err,
                 const std::vector<std::string>& skipped = {});

/// The body-from-sensor rotation of a mounting given as roll, pitch, yaw (deg, ZYX).
Quat mount_from_rpy_deg(double roll, double pitch, double yaw);

}  // namespace hips::app
