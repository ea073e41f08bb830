// hips calibrate-step RECORDING --distance METRES [--config FILE] [--start ...]
// The walker's Weinberg constant from a walk of known path length: the recording is replayed
// with the same estimator, and K = distance / sum over steps of (a_max - a_min)^(1/4). The walk
// need not be straight: only its length enters. Last stdout line: k=<value>.
#include <cstdio>
#include <optional>
#include <string>

#include "base/command_line.hpp"
#include "base/ranges.hpp"
#include "firmware/cli/commands.hpp"
#include "firmware/cli/replay_options.hpp"
#include "firmware/cli/replay_session.hpp"

namespace hips::cli {

using base::CommandLine;
using base::input_path;

namespace {
constexpr const char* kDescription =
    "Finds the walker's step-length constant K from a walk whose path length is known.\n"
    "The last line printed is k=<value>. The recording may be - (stdin).";
constexpr long kMinSteps = 10;
}  // namespace

int cmd_calibrate_step(int argc, char** argv) {
  ReplayOptions o;
  ReplayText text;
  double distance = 0.0;
  CommandLine cl("calibrate-step", kDescription);
  add_replay_options(cl, o, text);
  cl.number("--distance", distance, base::ranges::kWalkLength, "the walk's path length")
      ->required();
  if (const std::optional<int> done = cl.parse(argc, argv)) return *done;
  if (const std::optional<int> done = apply_replay_options(cl, text, o)) return *done;
  ReplayResult res;
  std::string err;
  const int rc = run_replay(o, nullptr, &res, &err);
  if (rc != kExitOk) return cl.input_error(err), rc;
  if (res.nav.steps < kMinSteps || res.weinberg_sum <= 0.0) {
    std::fprintf(
        stderr,
        "hips calibrate-step: %s: only %ld steps detected; a calibration walk needs at least %ld "
        "(walk at your usual pace, at least 20 m)\n",
        o.recording.c_str(), res.nav.steps, kMinSteps);
    return kExitInput;
  }
  const double k = distance / res.weinberg_sum;
  if (const std::string why = base::range_error(base::ranges::kStepK, k); !why.empty()) {
    std::fprintf(stderr,
                 "hips calibrate-step: %s: k=%.5g from %.1f m over %ld steps: %s; is the "
                 "distance right?\n",
                 o.recording.c_str(), k, distance, res.nav.steps, why.c_str());
    return kExitInput;
  }
  std::printf("steps detected: %ld\n", res.nav.steps);
  std::printf("distance: %.2f m, mean step length: %.3f m\n", distance,
              distance / static_cast<double>(res.nav.steps));
  std::printf("k=%.5f\n", k);
  return base::finish_stdout(cl.prefix());
}

}  // namespace hips::cli
