// The simulated board of `hips run --simulate REC` (board.hpp): the simulated LSM6DSOX and
// LIS3MDL (drivers/imu/sim, register level) fed from a recording by SimFeed, which also plays the
// recording's tag reads as the reader. Linked by the `hips` executable, not the mission library.
#pragma once

#include <memory>
#include <string>

#include "firmware/device/board.hpp"

namespace hips::device::sim {

/// A SimulatedBoardMaker (board.hpp): nullptr with *err when the recording cannot be read.
std::unique_ptr<Board> open_simulated_board(const std::string& recording, double speed,
                                            const DeviceConfig& dc, std::string* err);

/// `hips run` with --simulate available (firmware/device/cmd_run.hpp).
int cmd_run(int argc, char** argv);

}  // namespace hips::device::sim
