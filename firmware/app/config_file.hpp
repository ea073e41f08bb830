// The one loader of the unit's configuration file (TOML): a table of keys per section, each with
// its type, its accepted range and where its value goes. The shared sections are app's
// (config.hpp), the device sections the unit's (firmware/device/device_config.hpp); `hips run`
// reads them all in one pass, `hips replay` reads the shared ones and skips the device's.
// Every refusal reads "file:line: section.key: why". Documented in docs/configuration.md.
#pragma once

#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <vector>

namespace hips::app {

enum class ValueKind : uint8_t { kNumber, kInteger, kBool, kText, kNumbers };

/// One key's value as read from the file, converted to its KeySpec's kind.
struct ConfigValue {
  double number = 0.0;          ///< kNumber (integers are accepted as numbers)
  int64_t integer = 0;          ///< kInteger
  bool flag = false;            ///< kBool
  std::string text;             ///< kText
  std::vector<double> numbers;  ///< kNumbers: an array of finite numbers
  long line = 0;                ///< where it was written
  std::string folder;           ///< the configuration file's folder (with '/'), for relative paths
};

/// The accepted interval of a number, an integer or each element of a list.
struct Interval {
  double lo = -std::numeric_limits<double>::max();
  double hi = std::numeric_limits<double>::max();
  bool lo_open = false;  ///< (lo, hi] instead of [lo, hi]
  bool contains(double v) const { return (lo_open ? v > lo : v >= lo) && v <= hi; }
};

struct KeySpec {
  std::string name;  ///< the key inside its section
  ValueKind kind = ValueKind::kNumber;
  Interval range;        ///< for kNumber, kInteger and the elements of kNumbers
  std::string expected;  ///< the refusal when the type or the range is wrong
  /// Stores the checked value; false refuses it, with *why (or `expected` when *why is empty).
  /// Empty: the key is known but read elsewhere (it is accepted without a check here).
  std::function<bool(const ConfigValue&, std::string* why)> store;
  bool prefix = false;  ///< `name` matches every key that starts with it
};

struct SectionSpec {
  std::string name;
  std::vector<KeySpec> keys;
};

struct ConfigSchema {
  std::vector<SectionSpec> read;  ///< sections (parts of one may be in two entries)
  /// Sections another command reads: their keys not in `read` are skipped, unchecked.
  std::vector<std::string> skipped;
};

/// Reads `path` and stores every key through its KeySpec, in file order. False with *err naming
/// the file, line and key at the first problem: a key no section lists is "unknown key".
bool load_config_file(const std::string& path, const ConfigSchema& schema, std::string* err);

/// The section names of `sections`, for ConfigSchema::skipped.
std::vector<std::string> section_names(const std::vector<SectionSpec>& sections);

// Key table entries for the common cases: the value stored as read.
KeySpec number_key(std::string name, Interval range, double& to, std::string expected);
KeySpec integer_key(std::string name, Interval range, int& to, std::string expected);
KeySpec bool_key(std::string name, bool& to, std::string expected);
/// A text; non_empty refuses "".
KeySpec text_key(std::string name, std::string& to, std::string expected, bool non_empty = false);
/// A file name, relative to the configuration's folder unless absolute; non_empty refuses "".
KeySpec path_key(std::string name, std::string& to, std::string expected, bool non_empty = false);

}  // namespace hips::app
