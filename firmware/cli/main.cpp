// hips: the one executable (formats.md section 5). Subcommands live in their areas.
#include <cstdio>
#include <cstring>

#include "firmware/cli/cli_util.hpp"
#include "firmware/cli/commands.hpp"

namespace {

struct Command {
  const char* name;
  int (*run)(int, char**);
  const char* help;
};

constexpr Command kCommands[] = {
    {"replay", hips::cli::cmd_replay, "play a recording through the estimator, write the track"},
    {"calibrate-step", hips::cli::cmd_calibrate_step, "the walker's step constant K from a walk"},
    {"eval", hips::cli::cmd_eval, "checkpoint errors of tracks (the seed's Table 1)"},
};

void usage(std::FILE* f) {
  std::fputs("usage: hips COMMAND [ARGS]   (hips COMMAND --help for its options)\n\ncommands:\n", f);
  for (const auto& c : kCommands) std::fprintf(f, "  %-22s %s\n", c.name, c.help);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    usage(stderr);
    return hips::cli::kExitUsage;
  }
  if (!std::strcmp(argv[1], "-h") || !std::strcmp(argv[1], "--help") || !std::strcmp(argv[1], "help")) {
    usage(stdout);
    return hips::cli::kExitOk;
  }
  for (const auto& c : kCommands)
    if (!std::strcmp(argv[1], c.name)) return c.run(argc - 1, argv + 1);
  std::fprintf(stderr, "hips: unknown command '%s'\n", argv[1]);
  usage(stderr);
  return hips::cli::kExitUsage;
}
