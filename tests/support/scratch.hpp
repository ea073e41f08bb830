// Scratch paths for tests, unique to the test process: two build trees (or two ctest runs)
// on one machine run the same test names at once, and a fixed /tmp name let one overwrite the
// other's files mid-test (seen: a Release and an ASan run of the same walk).
#pragma once

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <string>

namespace hips::test {

/// A file path under the test temp folder: "<TempDir>hips_<pid>_<name>".
inline std::string scratch_path(const std::string& name) {
  return ::testing::TempDir() + "hips_" + std::to_string(::getpid()) + "_" + name;
}

/// A folder (created if needed) under the test temp folder, unique to this process.
inline std::string scratch_dir(const std::string& name) {
  const std::string d = scratch_path(name);
  ::mkdir(d.c_str(), 0755);
  return d;
}

}  // namespace hips::test
