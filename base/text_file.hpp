// Bounded reading of the unit's small text files (configuration, calibration, state file):
// regular files only (a FIFO or /dev/zero is refused, never waited on), a size limit, a line
// length limit, a UTF-8 byte-order mark dropped. Errors name the file (and the line).
#pragma once

#include <cstddef>
#include <string>

namespace hips::base {

struct TextFileLimits {
  std::size_t max_bytes = 1u << 20;  ///< 1 MiB: a configuration or calibration is a few kB
  std::size_t max_line = 4096;       ///< bytes per line
};

/// Reads all of `path` into `text` (without a leading BOM). False with *err
/// ("path: not a regular file", "path: 2147483648 bytes, more than the limit of 1048576",
/// "path:12: line longer than 4096 bytes") on any problem.
bool read_text_file(const std::string& path, const TextFileLimits& limits, std::string& text,
                    std::string* err);

/// True when `path` names a regular file (or stdin's "-"); otherwise *err says why.
bool is_regular_file(const std::string& path, std::string* err);

/// Removes the output a failed command left at `path`, when it is a regular file: a device, a
/// pipe or stdin's "-" given as the output is left alone (as root, /dev/full must survive).
void remove_partial_output(const std::string& path);

}  // namespace hips::base
