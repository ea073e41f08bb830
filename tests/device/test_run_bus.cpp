// `hips run` as the default build compiles it reaches the real Linux buses: pointed at an I2C or
// SPI device that does not exist it fails naming that device. A build that compiled its bus
// support out answers "no Linux bus support" instead, and these tests fail.
#include <gtest/gtest.h>

#include <fstream>
#include <string>
#include <vector>

#include "firmware/device/cmd_run.hpp"
#include "tests/support/scratch.hpp"

namespace hips::device {
namespace {

struct RunResult {
  int exit_code = -1;
  std::string err;
};

RunResult run_with_imu(const std::string& bus, const std::string& device) {
  const std::string d = hips::test::fresh_dir("run_bus_" + bus);
  const std::string cfg = d + "/hips.toml";
  {
    std::ofstream f(cfg);
    f << "[device]\nunit_id = \"bus1\"\nlog_dir = \"" << d << "/log\"\nrealtime = false\n\n"
      << "[imu]\nbus = \"" << bus << "\"\ndevice = \"" << device << "\"\ndrdy_line = -1\n\n"
      << "[mag]\nenabled = false\n\n[reader]\nenabled = false\n";
  }
  std::vector<std::string> args = {"run", "--config", cfg, "--no-realtime", "--no-resume"};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  testing::internal::CaptureStderr();
  RunResult r;
  r.exit_code = cmd_run(static_cast<int>(args.size()), argv.data(),
                        nullptr);  // the mission build: no simulation
  r.err = testing::internal::GetCapturedStderr();
  return r;
}

void expect_named_bus_failure(const RunResult& r, const std::string& device) {
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find(device), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("no Linux bus support"), std::string::npos)
      << "the build compiled its bus support out: " << r.err;
}

TEST(DeviceBus, HipsRunReachesTheI2cBusAndNamesAMissingDevice) {
  const std::string dev = "/dev/i2c-hips-test-absent";
  expect_named_bus_failure(run_with_imu("i2c", dev), dev);
}

TEST(DeviceBus, HipsRunReachesTheSpiBusAndNamesAMissingDevice) {
  const std::string dev = "/dev/spidev-hips-test-absent.0";
  expect_named_bus_failure(run_with_imu("spi", dev), dev);
}

}  // namespace
}  // namespace hips::device
