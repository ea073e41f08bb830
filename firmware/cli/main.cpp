// hips: the one executable (docs/formats.md section 5). Subcommands live in their areas.
#include <cstdio>
#include <cstring>

#include "base/command_line.hpp"
#include "firmware/calibration/commands.hpp"
#include "firmware/cli/commands.hpp"
#include "firmware/device/sim/sim_board.hpp"
#include "firmware/exports/commands.hpp"
#include "firmware/version.hpp"

namespace {

struct Command {
  const char* name;
  int (*run)(int, char**);
  const char* help;
};

constexpr Command kCommands[] = {
    {"replay", hips::cli::cmd_replay, "play a recording through the estimator, write the track"},
    {"calibrate-step", hips::cli::cmd_calibrate_step, "the walker's step constant K from a walk"},
    {"eval", hips::cli::cmd_eval, "checkpoint errors of tracks (the design's Table 1)"},
    {"calibrate-imu", hips::calibration::cmd_calibrate_imu,
     "accelerometer bias/scale/non-orthogonality and gyro bias from static poses"},
    {"calibrate-gyro-scale", hips::calibration::cmd_calibrate_gyro_scale,
     "gyro scale from a turntable recording (--rate DEG_S)"},
    {"calibrate-mag", hips::calibration::cmd_calibrate_mag, "magnetometer hard and soft iron"},
    {"calibrate-walker", hips::calibration::cmd_calibrate_walker,
     "the walker's step constant and activity threshold, into a calibration file"},
    {"run", hips::device::sim::cmd_run,
     "the unit's mission loop on the device (or --simulate REC)"},
    {"export", hips::exports::cmd_export, "a track as GeoJSON, GPX or CSV (lat/lon)"},
    {"cot-send", hips::exports::cmd_cot_send, "a track as Cursor-on-Target events over UDP"},
};

/// True when an argument after the command is --version: every subcommand answers it alike.
bool asks_version(int argc, char** argv) {
  for (int i = 2; i < argc; ++i)
    if (!std::strcmp(argv[i], "--version")) return true;
  return false;
}

int print_version() {
  std::printf("hips %s\n", hips::kVersion);
  return hips::base::finish_stdout("hips");
}

void usage(std::FILE* f) {
  std::fputs(
      "usage: hips COMMAND [ARGS]   (hips COMMAND --help for its options)\n"
      "       hips --version             (also hips COMMAND --version)\n\ncommands:\n",
      f);
  for (const auto& c : kCommands) std::fprintf(f, "  %-22s %s\n", c.name, c.help);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    usage(stderr);
    return hips::base::kExitUsage;
  }
  if (!std::strcmp(argv[1], "-h") || !std::strcmp(argv[1], "--help") ||
      !std::strcmp(argv[1], "help")) {
    usage(stdout);
    return hips::base::kExitOk;
  }
  if (!std::strcmp(argv[1], "--version") || !std::strcmp(argv[1], "version"))
    return print_version();
  for (const auto& c : kCommands) {
    if (std::strcmp(argv[1], c.name) != 0) continue;
    return asks_version(argc, argv) ? print_version() : c.run(argc - 1, argv + 1);
  }
  std::fprintf(stderr, "hips: unknown command '%s'\n", argv[1]);
  usage(stderr);
  return hips::base::kExitUsage;
}
