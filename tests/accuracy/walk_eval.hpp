// Runs a simulated walk through `hips replay`'s code path and scores it against the truth:
// calibrate K on a straight 30 m walk of the same walker, replay with the known start pose,
// checkpoint errors as `hips eval` computes them.
#pragma once

#include <string>
#include <vector>

#include "firmware/cli/replay_session.hpp"
#include "tools/sim/sim.hpp"

namespace hips::test {

struct WalkScore {
  double path_m = 0.0;
  double mean_err_m = 0.0, max_err_m = 0.0;
  long true_steps = 0, steps = 0;
  double k = 0.0;
  int checkpoints = 0;
  /// The direction walked between checkpoints more than 5 m apart against the truth's (deg).
  double leg_heading_rms_deg = 0.0, leg_heading_worst_deg = 0.0;
  long corrections = 0;
  /// The mounting found from the gait: the summary's, and the track's first and last rows'.
  bool mount_estimated = false;
  double mount_summary_deg = 0.0;
  double mount_first_row_deg = 0.0, mount_last_row_deg = 0.0;
  double mean_pct() const { return 100.0 * mean_err_m / path_m; }
  double max_pct() const { return 100.0 * max_err_m / path_m; }
  double step_err_pct() const {
    return 100.0 * static_cast<double>(steps - true_steps) / static_cast<double>(true_steps);
  }
};

struct WalkRun {
  sim::ScenarioOptions opt;
  bool no_mag = false;
  bool give_heading = true;
  bool use_tags = false;            ///< replay with the walk's tags.csv (opt.tags must deploy some)
  double heading_offset_deg = 0.0;  ///< added to the true start heading (a poor start)
  double k_scale = 1.0;             ///< multiplies the calibrated K (a poorly calibrated walker)
};

/// Simulates (into a temporary folder named `tag`), calibrates, replays and scores.
/// Returns false with *err on any failure.
bool score_walk(const WalkRun& run, const std::string& tag, WalkScore* out, std::string* err);

}  // namespace hips::test
