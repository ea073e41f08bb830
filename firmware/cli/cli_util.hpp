// Small helpers shared by the subcommands: strict number parsing and argument errors.
#pragma once

#include <charconv>
#include <cmath>
#include <cstdio>
#include <initializer_list>
#include <string>
#include <string_view>
#include <vector>

namespace hips::cli {

/// Exit codes: 0 success, 1 an input is unusable (one-line reason on stderr), 2 usage error.
inline constexpr int kExitOk = 0;
inline constexpr int kExitInput = 1;
inline constexpr int kExitUsage = 2;

inline bool parse_double(std::string_view s, double& out) {
  if (s.empty()) return false;
  const char* b = s.data();
  const char* e = b + s.size();
  if (*b == '+') ++b;
  auto r = std::from_chars(b, e, out);
  return r.ec == std::errc() && r.ptr == e && std::isfinite(out);
}

/// Splits "a,b,c" into numbers. False unless every field is a finite number.
inline bool parse_list(std::string_view s, std::vector<double>& out) {
  out.clear();
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = s.find(',', start);
    double v;
    if (!parse_double(s.substr(start, comma == std::string_view::npos ? std::string_view::npos
                                                                       : comma - start),
                      v))
      return false;
    out.push_back(v);
    if (comma == std::string_view::npos) return true;
    start = comma + 1;
  }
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

}  // namespace hips::cli
