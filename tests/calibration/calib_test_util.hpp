// Helpers of the calibration tests: temporary paths and simulated recordings.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "tools/sim_calib/sim_calib.hpp"

namespace hips::calibration::test {

/// A fresh path under the build tree, unique per test case.
inline std::string tmp_path(const std::string& file) {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::filesystem::path dir = std::filesystem::path(HIPS_BINARY_DIR) / "calibration-test-tmp" /
                              (std::string(info->test_suite_name()) + "." + info->name());
  std::filesystem::create_directories(dir);
  const std::filesystem::path p = dir / file;
  std::filesystem::remove(p);
  return p.string();
}

/// Writes a simulated recording and returns its path (fails the test on error).
inline std::string simulate(const std::string& scenario, const simcal::Truth& truth,
                            const simcal::Options& opt, const std::string& file) {
  const std::string path = tmp_path(file);
  std::string err;
  EXPECT_TRUE(simcal::write_recording(scenario, truth, opt, path, &err)) << err;
  return path;
}

}  // namespace hips::calibration::test
