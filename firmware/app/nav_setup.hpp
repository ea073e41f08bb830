// One place that turns the unit's configuration, its calibration file and (for a replay) the
// recording's metadata into navigator settings, so that `hips run` and `hips replay` cannot
// drift apart: a mission replays to the unit's own track only if both read them the same way.
// Precedence (docs/formats.md section 5.2): command line > configuration > calibration file >
// recording metadata > default.
#pragma once

#include <optional>
#include <string>

#include "firmware/app/config.hpp"
#include "firmware/calibration/calibration.hpp"
#include "firmware/rfid/rfid_corrector.hpp"

namespace hips::app {

/// What a recording (or the command line) adds to the configuration; unset when absent.
struct NavOverrides {
  std::optional<double> step_k_cli;       ///< --step-k
  std::optional<double> step_k_meta;      ///< the recording's step-k
  std::optional<double> declination_meta; ///< the recording's declination-deg
  std::optional<Quat> mount_meta;         ///< the recording's mount-rpy-deg
};

struct NavChoice {
  est::NavigatorSettings settings;
  Quat q_bs = Quat::Identity();
  const char* step_k_source = "default";  ///< "--step-k", "config", "calibration", "recording", "default"
  double declination_deg = 0.0;
};

NavChoice choose_navigator(const Config& cfg, const calib::Calibration& calibration,
                           const NavOverrides& o = NavOverrides{});

/// The RFID correction as the unit runs it (and so its replay): one tag read with the
/// prediction outside its lobe is fused with the lobe's uncertainty rather than the design's
/// reset (firmware/rfid/README.md).
inline rfid::RfidConfig unit_rfid_config() {
  rfid::RfidConfig rc;
  rc.single_tag_fuse = true;
  return rc;
}

}  // namespace hips::app
