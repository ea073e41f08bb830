// The subcommands of `hips` (docs/formats.md section 5). Each takes argv with argv[0] = its name.
#pragma once

namespace hips::cli {

int cmd_replay(int argc, char** argv);
int cmd_calibrate_step(int argc, char** argv);
int cmd_eval(int argc, char** argv);

}  // namespace hips::cli
