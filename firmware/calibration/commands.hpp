// Subcommands for the `hips` dispatcher. argv[0] is the subcommand name.
// Exit codes: 0 ok, 1 refused or bad input (one-line reason on stderr), 2 usage.
// With -o FILE an existing calibration file is merged into (other sections kept); without -o
// the calibration is written to stdout and the summary to stderr.
#pragma once

namespace hips::calibration {

/// calibrate-imu RECORDING [-o CALIB.toml] [--gravity M_S2]
/// Accelerometer bias/scale/non-orthogonality and gyro bias from a six-position recording.
int cmd_calibrate_imu(int argc, char** argv);

/// calibrate-gyro-scale RECORDING --rate DEG_S [-o CALIB.toml]
/// Gyro scale errors from a turntable recording (each axis, both senses).
int cmd_calibrate_gyro_scale(int argc, char** argv);

/// calibrate-mag RECORDING [--field UT] [-o CALIB.toml]
/// Hard and soft iron from a recording turned through many orientations.
int cmd_calibrate_mag(int argc, char** argv);

/// calibrate-walker RECORDING [--step-k K] [-o CALIB.toml]
/// Activity threshold from a walk with still periods; K as `hips calibrate-step` reports it.
int cmd_calibrate_walker(int argc, char** argv);

}  // namespace hips::calibration
