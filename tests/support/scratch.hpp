// Scratch files for tests: paths unique to the test process (two build trees, or two ctest
// runs, on one machine run the same test names at once, and a fixed /tmp name let one
// overwrite the other's files mid-test: seen with a Release and an ASan run of the same walk),
// and reading a file back whole.
#pragma once

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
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

/// Like scratch_dir, but emptied first (rm -rf, mkdir -p).
inline std::string fresh_dir(const std::string& name) {
  const std::string d = scratch_path(name);
  const std::string cmd = "rm -rf '" + d + "' && mkdir -p '" + d + "'";
  EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
  return d;
}

/// The whole file as bytes; empty when it cannot be read.
inline std::string slurp(const std::string& path) {
  std::string s;
  if (std::FILE* f = std::fopen(path.c_str(), "rb")) {
    char buf[65536];
    std::size_t n;
    while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) s.append(buf, n);
    std::fclose(f);
  }
  return s;
}

}  // namespace hips::test
