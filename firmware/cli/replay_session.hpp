// One replay of a recording through the navigator: what `replay`, `calibrate-step` and the tests
// share. The composition root of the host build: file playback in, the device's estimator.
#pragma once

#include <optional>
#include <string>

#include "base/exit_codes.hpp"
#include "firmware/app/config.hpp"
#include "firmware/app/navigator.hpp"
#include "hal/playback/recording_reader.hpp"

namespace hips::cli {

using base::kExitInput;  // what run_replay returns
using base::kExitOk;
using base::kExitUsage;

struct ReplayOptions {
  std::string recording;
  std::optional<Vec2> start_p;
  std::optional<double> start_heading_deg;
  std::optional<double> step_k;               ///< --step-k
  std::string config_path;                    ///< --config
  std::string tags_path;                      ///< --tags
  std::string calibration_path;               ///< --calibration
  bool no_mag = false;                        ///< --no-mag
  std::optional<app::AttitudeKind> attitude;  ///< --attitude
  bool progress = false;                      ///< progress on stdout (a terminal)
  std::string ulog_path;                      ///< --ulog-out: estimator states as PX4 ULog
  bool diagnostics = false;                   ///< --diagnostics: estimator counters in the summary
  std::FILE* diag = stderr;                   ///< where damaged rows are reported
};

struct ReplayResult {
  app::NavigatorStats nav;
  hal::RecordingStats rec;
  double step_k = 0.0;
  const char* step_k_source = "default";
  double weinberg_sum = 0.0;
  Vec2 p = Vec2::Zero();
  Mat2 P = Mat2::Zero();
  double heading_deg = 0.0;
  long corrections = 0;
  std::string rfid_summary;
  estimation::AttitudeDiagnostics att;
  Vec3 gyro_bias = Vec3::Zero();
  bool ulog_created =
      false;  ///< the --ulog-out file was created (the command removes it on failure)
};

/// Runs the replay. Returns an exit code (cli_util.hpp); *err holds the one-line reason.
int run_replay(const ReplayOptions& o, app::TrackSink* sink, ReplayResult* out, std::string* err);

/// The one-paragraph summary printed at the end of a replay.
std::string replay_summary(const ReplayOptions& o, const ReplayResult& r);

}  // namespace hips::cli
