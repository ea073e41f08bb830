// Reads and parses one of the unit's TOML files (configuration, calibration) through the guard
// of toml_guard.hpp. Errors read "path:line: what".
#pragma once

#include <sstream>
#include <string>
#include <string_view>

#include "base/toml.hpp"
#include "base/toml_guard.hpp"

namespace hips::base {

/// Parses `text` (named `name` in errors) through the guard; false with *err "name:line: what".
inline bool parse_toml_text(std::string_view text, const std::string& name, toml::table& out,
                            std::string* err) {
  if (const std::string bad = toml_precheck(text); !bad.empty()) {
    if (err) *err = name + ":" + bad.substr(5);
    return false;
  }
  try {
    out = toml::parse(text, name);
  } catch (const toml::parse_error& e) {
    if (err) {
      std::ostringstream os;
      os << name << ":" << e.source().begin.line << ": " << e.description();
      *err = os.str();
    }
    return false;
  } catch (const TomlCheckFailed& e) {
    if (err) *err = name + ": malformed TOML (the parser's check '" + e.what() + "' failed)";
    return false;
  }
  return true;
}

inline bool load_toml_file(const std::string& path, toml::table& out, std::string* err) {
  std::string text;
  if (!read_toml_text(path, text, err)) return false;
  return parse_toml_text(text, path, out, err);
}

/// The folder of `path` with its trailing '/', for resolving relative file names in it.
inline std::string folder_of(const std::string& path) {
  return path.find('/') == std::string::npos ? "" : path.substr(0, path.rfind('/') + 1);
}

}  // namespace hips::base
