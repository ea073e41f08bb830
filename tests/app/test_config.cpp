// The one loader of the configuration file (firmware/app/config_file.hpp): key tables per
// section, every refusal naming file, line and key; the shared sections as replay reads them.
#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include "firmware/app/config.hpp"
#include "firmware/app/config_file.hpp"
#include "tests/support/scratch.hpp"

namespace hips::app {
namespace {

std::string write(const std::string& name, const std::string& text) {
  const std::string path = hips::test::scratch_dir("app_config") + "/" + name + ".toml";
  std::ofstream(path) << text;
  return path;
}

/// A schema of one section [s] with a number in [1, 10], an integer in [0, 5], a file name and
/// a prefix key "x*" read elsewhere.
struct Sample {
  double number = 0.0;
  int integer = -1;
  std::string file;
  ConfigSchema schema() {
    KeySpec elsewhere{"x", ValueKind::kText, {}, "", nullptr, true};
    return {{{"s",
              {number_key("number", {1.0, 10.0}, number, "expected 1 to 10"),
               integer_key("integer", {0.0, 5.0}, integer, "expected 0 to 5"),
               path_key("file", file, "expected a file name"), elsewhere}}},
            {"other"}};
  }
};

TEST(ConfigFile, KeysAreStoredThroughTheirTable) {
  Sample s;
  std::string err;
  const std::string p = write(
      "ok",
      "[s]\nnumber = 2\ninteger = 3\nfile = \"t.csv\"\nx_any = 1\n[other]\nwhatever = \"?\"\n");
  ASSERT_TRUE(load_config_file(p, s.schema(), &err)) << err;
  EXPECT_EQ(s.number, 2.0);  // an integer is a number
  EXPECT_EQ(s.integer, 3);
  EXPECT_EQ(s.file, hips::test::scratch_dir("app_config") + "/t.csv");  // relative to the file
}

TEST(ConfigFile, RefusalsNameFileLineAndKey) {
  Sample s;
  std::string err;
  std::string p = write("range", "[s]\n\nnumber = 11\n");
  EXPECT_FALSE(load_config_file(p, s.schema(), &err));
  EXPECT_EQ(err, p + ":3: s.number: expected 1 to 10");
  p = write("fraction", "[s]\ninteger = 2.5\n");
  EXPECT_FALSE(load_config_file(p, s.schema(), &err));
  EXPECT_EQ(err, p + ":2: s.integer: expected 0 to 5");
  p = write("unknown", "[s]\nnumbr = 2\n");
  EXPECT_FALSE(load_config_file(p, s.schema(), &err));
  EXPECT_EQ(err, p + ":2: s.numbr: unknown key");
  p = write("section", "[t]\nnumber = 2\n");
  EXPECT_FALSE(load_config_file(p, s.schema(), &err));
  EXPECT_EQ(err, p + ":2: t.number: unknown key");
  p = write("table", "s = 3\n");
  EXPECT_FALSE(load_config_file(p, s.schema(), &err));
  EXPECT_EQ(err, p + ":1: s: expected a [section]");
}

TEST(ConfigFile, TheSharedSectionsKeepTheirMessages) {
  Config cfg;
  std::string err;
  std::string p = write("step_k", "[walker]\nstep_k = 0\n");
  EXPECT_FALSE(load_config(p, cfg, &err));
  EXPECT_EQ(err, p + ":2: walker.step_k: expected a number in (0, 2]");
  p = write("mount", "[mount]\nrpy_deg = [0, 400, 0]\n");
  EXPECT_FALSE(load_config(p, cfg, &err));
  EXPECT_EQ(err,
            p + ":2: mount.rpy_deg: expected [roll, pitch, yaw] in degrees, each in [-360, 360]");
  p = write("mount2", "[mount]\nrpy_deg = [0, 0]\n");
  EXPECT_FALSE(load_config(p, cfg, &err));
  EXPECT_EQ(err, p + ":2: mount.rpy_deg: expected [roll, pitch, yaw] in degrees");
  p = write("attitude", "[estimator]\nattitude = \"kalman\"\n");
  EXPECT_FALSE(load_config(p, cfg, &err));
  EXPECT_EQ(err, p + ":2: estimator.attitude: expected \"ekf\" or \"complementary\"");
}

TEST(ConfigFile, TheSharedSectionsAreRead) {
  Config cfg;
  std::string err;
  const std::string p =
      write("shared",
            "[walker]\nstep_k = 0.5\nactivity_threshold = 0.04\n[estimator]\n"
            "attitude = \"complementary\"\nuse_magnetometer = false\n[site]\n"
            "declination_deg = -3\ntags = \"/abs/tags.csv\"\n[unit]\ncalibration = \"c.toml\"\n"
            "[mount]\nrpy_deg = [0, 0, 90]\n[output]\nudp = \"127.0.0.1:5000\"\n");
  ASSERT_TRUE(load_config(p, cfg, &err)) << err;
  EXPECT_EQ(cfg.step_k.value_or(0), 0.5);
  EXPECT_EQ(cfg.activity_threshold.value_or(0), 0.04);
  EXPECT_EQ(cfg.attitude, AttitudeKind::kComplementary);
  EXPECT_FALSE(cfg.nav.attitude.use_magnetometer);
  EXPECT_EQ(cfg.declination_deg.value_or(0), -3.0);
  EXPECT_EQ(cfg.tags_path, "/abs/tags.csv");
  EXPECT_EQ(cfg.calibration_path, hips::test::scratch_dir("app_config") + "/c.toml");
  ASSERT_TRUE(cfg.mount_rpy_deg.has_value());
  EXPECT_EQ((*cfg.mount_rpy_deg)[2], 90.0);
  EXPECT_NEAR(cfg.q_bs.angularDistance(mount_from_rpy_deg(0, 0, 90)), 0.0, 1e-12);
  EXPECT_EQ(cfg.pose_udp, "127.0.0.1:5000");
}

}  // namespace
}  // namespace hips::app
