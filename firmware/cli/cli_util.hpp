// Small helpers shared by the subcommands: strict number parsing (base/parse.hpp) and options.
#pragma once

#include <cstdio>
#include <initializer_list>
#include <string>
#include <string_view>
#include <vector>

#include "base/parse.hpp"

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

}  // namespace hips::cli
