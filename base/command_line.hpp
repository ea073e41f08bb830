// The command line of every `hips` subcommand (docs/formats.md section 5), over CLI11: one way
// to declare options (units and ranges in the help), --help on stdout with exit 0, usage errors
// as "hips COMMAND: reason" plus a hint with exit 2, "-" as stdin/stdout, and the output guard.
#pragma once

#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "base/exit_codes.hpp"
#include "base/ranges.hpp"

namespace hips::base {

/// The path a one-pass reader opens for an input given as "-": standard input.
std::string input_path(const std::string& arg);

class CommandLine {
 public:
  /// `command` as typed after `hips` ("replay"); `description` is the help's first paragraph.
  CommandLine(const std::string& command, const std::string& description);

  /// A required positional file ("-" is stdin when `stdin_ok`).
  CLI::Option* input(const std::string& name, std::string& path, const std::string& help,
                     bool stdin_ok = true);
  /// A file written by the command ("-" or none: stdout).
  CLI::Option* output(const std::string& names, std::string& path, const std::string& help);
  /// A number that must lie in `range` (its interval and unit are added to the help).
  CLI::Option* number(const std::string& names, double& value, const Range& range,
                      const std::string& help);
  CLI::Option* number(const std::string& names, std::optional<double>& value, const Range& range,
                      const std::string& help);
  /// Any other value (a string, a list; CLI11 checks the type), shown in the help as `type`.
  template <typename T>
  CLI::Option* option(const std::string& names, T& value, const std::string& type,
                      const std::string& help) {
    return app_.add_option(names, value, help)->type_name(type);
  }
  CLI::Option* flag(const std::string& names, bool& value, const std::string& help) {
    return app_.add_flag(names, value, help);
  }
  CLI::App& app() { return app_; }

  /// Parses argv (argv[0] is the command); an exit code when the command ends here: help
  /// (printed, 0) or a usage error (printed, 2).
  std::optional<int> parse(int argc, char** argv);

  /// "hips COMMAND: why" and the --help hint on stderr; returns kExitUsage.
  int usage_error(const std::string& why) const;
  /// "hips COMMAND: why" on stderr; returns kExitInput.
  int input_error(const std::string& why) const;
  /// "hips COMMAND", the prefix of every message.
  const std::string& prefix() const { return prefix_; }

 private:
  std::string prefix_;
  CLI::App app_;
};

/// Flushes stdout and checks it: a command whose output was lost (a full disk, /dev/full, a
/// closed pipe) must not exit 0. Returns kExitOk, or kExitInput with a line on stderr.
int finish_stdout(const std::string& prefix);

/// An output named on the command line: "-" or none is stdout. A regular file it created is
/// removed again unless the command keeps it, so a failed command leaves no half-written output
/// (a device or a pipe given as the output is only closed).
class OutputFile {
 public:
  OutputFile() = default;
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;
  ~OutputFile();

  /// Opens `path` for writing; false with "PATH: cannot create: reason" in *err.
  bool open(const std::string& path, std::string* err);
  std::FILE* get() const { return f_; }
  bool on_stdout() const { return f_ == stdout; }
  /// The command succeeded: the file stays.
  void keep() { kept_ = true; }

 private:
  std::FILE* f_ = nullptr;
  std::string path_;
  bool kept_ = false;
};

/// Standard input copied into a temporary file, for a reader that needs a file it can read
/// twice (the export passes). Removed when this goes out of scope.
class StdinCopy {
 public:
  StdinCopy() = default;
  StdinCopy(const StdinCopy&) = delete;
  StdinCopy& operator=(const StdinCopy&) = delete;
  ~StdinCopy();
  /// `arg` itself, or for "-" the path of a copy of stdin; empty with *err when the copy failed.
  std::string path_for(const std::string& arg, std::string* err);

 private:
  std::string path_;
};

}  // namespace hips::base
