// A guard in front of toml++ 3.3.0 (Debian 12): fuzzing found inputs that reach undefined
// behaviour inside it (a malformed table header; a non-ASCII byte where whitespace may stand;
// fixed upstream after 3.3.0). The unit's configuration and calibration files are ASCII, so
// anything else is refused with the line it is on before the text reaches the library.
#pragma once

#include <cstdio>
#include <string>
#include <string_view>

namespace hips::base {

/// Empty when `text` is safe to parse; otherwise "line N: reason".
inline std::string toml_precheck(std::string_view text) {
  long line = 1;
  bool line_start = true;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (c == '\n') {
      ++line;
      line_start = true;
      continue;
    }
    if (c >= 0x80)
      return "line " + std::to_string(line) + ": non-ASCII byte (the file must be ASCII)";
    if (c < 0x20 && c != '\t' && c != '\r')
      return "line " + std::to_string(line) + ": control character";
    if (line_start && c != ' ' && c != '\t') {
      line_start = false;
      if (text.substr(i, 3) == "[[[")
        return "line " + std::to_string(line) + ": malformed table header";
    }
  }
  return std::string();
}

/// Reads a TOML file for toml++: false with *err ("path: ..." or "path:line: ...") when it
/// cannot be read or fails toml_precheck.
inline bool read_toml_text(const std::string& path, std::string& text, std::string* err) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) {
    if (err) *err = path + ": cannot open";
    return false;
  }
  char buf[4096];
  std::size_t n;
  text.clear();
  while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) text.append(buf, n);
  std::fclose(f);
  if (const std::string bad = toml_precheck(text); !bad.empty()) {
    if (err) *err = path + ":" + bad.substr(5);
    return false;
  }
  return true;
}

}  // namespace hips::base
