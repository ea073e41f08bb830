// `hips run`: the unit's mission loop (docs/device.md). argv[0] = "run".
//   hips run --config FILE [--log-dir DIR] [--simulate RECORDING [--sim-speed X]]
//            [--no-realtime] [--no-resume]
// Exit status 0 after a clean stop (SIGTERM/SIGINT or the end of a simulated input), 1 when an
// input (configuration, bus, log folder) is unusable, 2 on a usage error.
// The board is the Linux buses', or with --simulate the one `simulated` makes (nullptr: this
// program cannot simulate; the `hips` executable passes sim::open_simulated_board).
#pragma once

#include "firmware/device/board.hpp"

namespace hips::device {

int cmd_run(int argc, char** argv, SimulatedBoardMaker simulated);

}  // namespace hips::device
