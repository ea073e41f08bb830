// The exit codes of every `hips` subcommand (docs/formats.md section 5).
#pragma once

namespace hips::base {

/// 0 success, 1 an input is unusable (one-line reason on stderr), 2 usage error.
inline constexpr int kExitOk = 0;
inline constexpr int kExitInput = 1;
inline constexpr int kExitUsage = 2;

}  // namespace hips::base
