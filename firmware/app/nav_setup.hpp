// The one assembly of the navigator's pipeline, for `hips run` and `hips replay` alike: from the
// loaded configuration (config_file.hpp) the calibration, the navigator settings, the tag map,
// the RFID link and the start pose, so that the two cannot drift apart: a mission replays to the
// unit's own track only if both build it the same way. The sinks are the command's (the unit's
// logs and pose outputs, the replay's track file). Precedence (docs/formats.md section 5.2):
// command line > configuration > calibration file > recording metadata > default.
#pragma once

#include <cstdio>
#include <optional>
#include <string>

#include "firmware/app/config.hpp"
#include "firmware/app/rfid_link.hpp"
#include "firmware/calibration/calibration.hpp"
#include "firmware/rfid/rfid_corrector.hpp"
#include "firmware/rfid/tag_map.hpp"

namespace hips::app {

/// What a recording (or the command line) adds to the configuration; unset when absent.
struct NavOverrides {
  std::optional<double> step_k_cli;        ///< --step-k
  std::optional<double> step_k_meta;       ///< the recording's step-k
  std::optional<double> declination_meta;  ///< the recording's declination-deg
  std::optional<Quat> mount_meta;          ///< the recording's mount-rpy-deg
  std::optional<AttitudeKind> attitude;    ///< --attitude
  bool no_mag = false;                     ///< --no-mag
};

struct NavChoice {
  estimation::NavigatorSettings settings;
  AttitudeKind kind = AttitudeKind::kEkf;
  Quat q_bs = Quat::Identity();
  const char* step_k_source =
      "default";  ///< "--step-k", "config", "calibration", "recording", "default"
  double declination_deg = 0.0;
};

NavChoice choose_navigator(const Config& cfg, const calibration::Calibration& calibration,
                           const NavOverrides& o = NavOverrides{});

/// The RFID correction as the unit runs it (and so its replay): one tag read with the
/// prediction outside its lobe is fused with the lobe's uncertainty rather than the design's
/// reset (firmware/rfid/README.md).
inline rfid::RfidConfig unit_rfid_config() {
  rfid::RfidConfig rc;
  rc.single_tag_fuse = true;
  return rc;
}

/// How the navigator is built: what the unit's loop (device::DeviceLoop) and the replay construct
/// it from.
struct NavSetup {
  estimation::NavigatorSettings settings;
  AttitudeKind kind = AttitudeKind::kEkf;
  Quat q_bs = Quat::Identity();
  StartPose start;
  PositionCorrector* corrector = nullptr;
  std::optional<calibration::Calibration> calibration;  ///< applied by the navigator when set
};

/// What a command adds to the configuration.
struct PipelineRequest {
  std::string calibration_path;  ///< replaces the configuration's when set (--calibration)
  std::string tags_path;         ///< replaces the configuration's when set (--tags)
  NavOverrides overrides;
  std::FILE* warnings = stderr;  ///< where the tag map's warnings go (nullptr: nowhere)
  const char* warning_prefix = "";
};

/// The navigator's inputs, built from one configuration. Neither copied nor moved: the link
/// refers to the map, the setup to the link.
struct Pipeline {
  Pipeline() = default;
  Pipeline(const Pipeline&) = delete;
  Pipeline& operator=(const Pipeline&) = delete;

  /// A known start: the navigator starts there, and the RFID link bounds the first tags by it.
  void start_at(const StartPose& start, double seed_sigma_m);

  NavChoice choice;
  NavSetup nav;
  calibration::Calibration calibration;
  std::string calibration_path;  ///< the file read, empty when none
  std::string tags_path;         ///< the map read, empty when none
  rfid::TagMap map;
  std::optional<RfidLink> link;  ///< when a tag map is given
};

/// Builds `out` from `cfg` and `req`: the calibration file, the navigator choice, the tag map
/// and its RFID link. False with *err naming the file (and line) of the problem.
bool build_pipeline(const Config& cfg, const PipelineRequest& req, Pipeline& out, std::string* err);

}  // namespace hips::app
