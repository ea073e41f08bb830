// Reads and parses one of the unit's TOML files (configuration, calibration) through the guard
// of toml_guard.hpp. Errors read "path:line: what".
#pragma once

#include <toml++/toml.h>

#include <sstream>
#include <string>

#include "firmware/calibration/toml_guard.hpp"

namespace hips::calib {

inline bool load_toml_file(const std::string& path, toml::table& out, std::string* err) {
  std::string text;
  if (!read_toml_text(path, text, err)) return false;
  try {
    out = toml::parse(text, path);
  } catch (const toml::parse_error& e) {
    if (err) {
      std::ostringstream os;
      os << path << ":" << e.source().begin.line << ": " << e.description();
      *err = os.str();
    }
    return false;
  }
  return true;
}

/// The folder of `path` with its trailing '/', for resolving relative file names in it.
inline std::string folder_of(const std::string& path) {
  return path.find('/') == std::string::npos ? "" : path.substr(0, path.rfind('/') + 1);
}

}  // namespace hips::calib
