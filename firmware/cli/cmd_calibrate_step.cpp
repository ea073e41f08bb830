// hips calibrate-step RECORDING --distance METRES [--config FILE] [--start ...]
// The walker's Weinberg constant from a walk of known path length: the recording is replayed
// with the same estimator, and K = distance / sum over steps of (a_max - a_min)^(1/4). The walk
// need not be straight: only its length enters. Last stdout line: k=<value>.
#include <cstdio>
#include <string>

#include "base/ranges.hpp"
#include "firmware/cli/cli_util.hpp"
#include "firmware/cli/commands.hpp"
#include "firmware/cli/replay_session.hpp"

namespace hips::cli {

int parse_replay_option(int argc, char** argv, int& i, ReplayOptions& o);

namespace {
constexpr const char* kUsage =
    "usage: hips calibrate-step RECORDING --distance METRES [--config FILE]\n"
    "Finds the walker's step-length constant K from a walk whose path length is known.\n"
    "The last line printed is k=<value>.\n";
constexpr long kMinSteps = 10;
}  // namespace

int cmd_calibrate_step(int argc, char** argv) {
  ReplayOptions o;
  double distance = -1.0;
  for (int i = 1; i < argc; ++i) {
    const std::string_view a = argv[i];
    std::string v;
    const int r = parse_replay_option(argc, argv, i, o);
    if (r > 0) return r;
    if (r == 0) continue;
    if (is_option(a, "--distance")) {
      if (!option_value(argc, argv, i, "--distance", v) || !parse_double(v, distance)) {
        std::fprintf(stderr, "hips calibrate-step: --distance expects a positive number of metres\n");
        return kExitUsage;
      }
      if (const std::string why = base::range_error(base::ranges::kWalkLength, distance);
          !why.empty()) {
        std::fprintf(stderr, "hips calibrate-step: --distance: %s\n", why.c_str());
        return kExitUsage;
      }
    } else if (a == "-h" || a == "--help") {
      std::fputs(kUsage, stdout);
      return kExitOk;
    } else if (!a.empty() && a[0] == '-') {
      std::fprintf(stderr, "hips calibrate-step: unknown option '%s'\n%s", argv[i], kUsage);
      return kExitUsage;
    } else if (o.recording.empty()) {
      o.recording = argv[i];
    } else {
      return std::fputs(kUsage, stderr), kExitUsage;
    }
  }
  if (o.recording.empty() || distance <= 0.0) return std::fputs(kUsage, stderr), kExitUsage;
  ReplayResult res;
  std::string err;
  const int rc = run_replay(o, nullptr, &res, &err);
  if (rc != kExitOk) {
    std::fprintf(stderr, "hips calibrate-step: %s\n", err.c_str());
    return rc;
  }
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
  return finish_stdout("hips calibrate-step");
}

}  // namespace hips::cli
