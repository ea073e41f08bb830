// `hips run`: the unit's mission loop (docs/device.md). argv[0] = "run".
//   hips run --config FILE [--log-dir DIR] [--simulate RECORDING [--sim-speed X]]
//            [--no-realtime] [--no-resume]
// Exit status 0 after a clean stop (SIGTERM/SIGINT or the end of a simulated input), 1 when an
// input (configuration, bus, log folder) is unusable, 2 on a usage error.
#pragma once

namespace hips::device {

int cmd_run(int argc, char** argv);

}  // namespace hips::device
