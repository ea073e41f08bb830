// The options `hips replay` and `hips calibrate-step` share (--start, --step-k, --config, ...).
#pragma once

#include <optional>
#include <string>

#include "base/command_line.hpp"
#include "firmware/cli/replay_session.hpp"

namespace hips::cli {

using base::CommandLine;

/// The shared options as typed, before they are turned into ReplayOptions.
struct ReplayText {
  std::string start;
  std::string attitude;
};

/// Declares RECORDING and the shared options on `cl`, stored into `o` and `t`.
void add_replay_options(CommandLine& cl, ReplayOptions& o, ReplayText& t);

/// After parsing: the typed values (--start, --attitude) into `o`; an exit code on a usage error.
std::optional<int> apply_replay_options(const CommandLine& cl, const ReplayText& t,
                                        ReplayOptions& o);

}  // namespace hips::cli
