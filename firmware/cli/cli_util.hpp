// Small helpers shared by the subcommands: strict number parsing (base/parse.hpp) and options.
#pragma once

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <initializer_list>
#include <string>
#include <string_view>
#include <vector>

#include "base/parse.hpp"
#include "base/text_file.hpp"

namespace hips::cli {

/// Exit codes: 0 success, 1 an input is unusable (one-line reason on stderr), 2 usage error.
inline constexpr int kExitOk = 0;
inline constexpr int kExitInput = 1;
inline constexpr int kExitUsage = 2;

using base::parse_double;
/// Splits "a,b,c" into numbers. False unless every field is a finite number.
inline bool parse_list(std::string_view s, std::vector<double>& out) {
  return base::parse_number_list(s, out);
}

/// Reads the value of option `name` at argv[i] ("--opt V" or "--opt=V"). Advances i.
inline bool option_value(int argc, char** argv, int& i, std::string_view name, std::string& out) {
  std::string_view a = argv[i];
  if (a == name) {
    if (i + 1 >= argc) return false;
    out = argv[++i];
    return true;
  }
  if (a.size() > name.size() && a.substr(0, name.size()) == name && a[name.size()] == '=') {
    out = std::string(a.substr(name.size() + 1));
    return true;
  }
  return false;
}

inline bool is_option(std::string_view a, std::string_view name) {
  return a == name || (a.size() > name.size() && a.substr(0, name.size()) == name &&
                       a[name.size()] == '=');
}

/// An option whose value is a string stored as given.
struct StringOption {
  std::string_view name;
  std::string* value;
};

/// When argv[i] is one of `opts` ("--name VALUE" or "--name=VALUE"), stores its value: 1, or
/// -1 when the value is missing. 0 when argv[i] is none of them.
inline int string_option(int argc, char** argv, int& i, std::initializer_list<StringOption> opts) {
  for (const StringOption& o : opts)
    if (is_option(argv[i], o.name)) return option_value(argc, argv, i, o.name, *o.value) ? 1 : -1;
  return 0;
}

/// Flushes stdout and checks it: a command whose output was lost (a full disk, /dev/full, a
/// closed pipe) must not exit 0. Returns kExitOk, or kExitInput with a line on stderr.
inline int finish_stdout(const char* command) {
  if (std::fflush(stdout) != 0 || std::ferror(stdout)) {
    std::fprintf(stderr, "%s: writing to stdout failed\n", command);
    return kExitInput;
  }
  return kExitOk;
}

/// An output named on the command line: "-" or none is stdout. A regular file it created is
/// removed again unless the command keeps it, so a failed command leaves no half-written output
/// (a device or a pipe given as the output is only closed).
class OutputFile {
 public:
  OutputFile() = default;
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;
  ~OutputFile() {
    if (!f_ || f_ == stdout) return;
    std::fclose(f_);
    if (!kept_) base::remove_partial_output(path_);
  }

  /// Opens `path` for writing; false with "PATH: cannot create: reason" in *err.
  bool open(const std::string& path, std::string* err) {
    if (path.empty() || path == "-") {
      f_ = stdout;
      return true;
    }
    f_ = std::fopen(path.c_str(), "wb");
    if (!f_) {
      *err = path + ": cannot create: " + std::strerror(errno);
      return false;
    }
    path_ = path;
    return true;
  }
  std::FILE* get() const { return f_; }
  bool on_stdout() const { return f_ == stdout; }
  /// The command succeeded: the file stays.
  void keep() { kept_ = true; }

 private:
  std::FILE* f_ = nullptr;
  std::string path_;
  bool kept_ = false;
};

}  // namespace hips::cli
