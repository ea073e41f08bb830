// hips-calibrate: stand-alone front end to the calibration subcommands (the same functions the
// `hips` dispatcher calls), for bench use and for reproducing the figures of docs/calibration.md.
#include <cstdio>
#include <cstring>

#include "firmware/calibration/commands.hpp"

int main(int argc, char** argv) {
  struct Entry {
    const char* name;
    int (*fn)(int, char**);
  };
  static const Entry kCommands[] = {
      {"calibrate-imu", hips::calibration::cmd_calibrate_imu},
      {"calibrate-gyro-scale", hips::calibration::cmd_calibrate_gyro_scale},
      {"calibrate-mag", hips::calibration::cmd_calibrate_mag},
      {"calibrate-walker", hips::calibration::cmd_calibrate_walker},
  };
  if (argc >= 2)
    for (const auto& e : kCommands)
      if (std::strcmp(argv[1], e.name) == 0) return e.fn(argc - 1, argv + 1);
  std::fputs(
      "usage: hips-calibrate calibrate-imu|calibrate-gyro-scale|calibrate-mag|"
      "calibrate-walker ARGS...\n",
      stderr);
  return 2;
}
