// The calibration file (TOML, versioned; docs/calibration.md). Errors name file:line: key.
#pragma once

#include <string>
#include <string_view>

#include "firmware/calibration/calibration.hpp"

namespace hips::calibration {

inline constexpr int kCalibrationFileVersion = 1;

/// Parses calibration text. `name` is used in error messages ("name:line: key: reason").
/// Sections absent from the file stay invalid (identity). False with *err on any error.
bool parse_calibration(std::string_view text, const std::string& name, Calibration* out,
                       std::string* err);

/// Reads a calibration file.
bool read_calibration(const std::string& path, Calibration* out, std::string* err);

/// The file text for `c` (only the valid parts). `note` becomes a leading comment line.
/// Numbers are written with the fewest digits (15..17) that read back exactly, so
/// read(format(c)) == c.
std::string format_calibration(const Calibration& c, const std::string& note = "");

/// Writes `c` to `path` (through a temporary file and rename, so a power cut leaves the old
/// file or the new one). False with *err naming the path on failure.
bool write_calibration(const std::string& path, const Calibration& c, std::string* err,
                       const std::string& note = "");

}  // namespace hips::calibration
