#include <gtest/gtest.h>

#include "tests/support/scratch.hpp"

#include <cstdio>
#include <fstream>
#include <sstream>

#include "firmware/exports/commands.hpp"
#include "tests/exports/mini_json.hpp"
#include "tests/exports/mini_xml.hpp"

namespace hips::exports {
namespace {

std::string dir() { return std::string(HIPS_BINARY_DIR) + "/tests/exports/"; }

int run(std::vector<std::string> args) {
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  return cmd_export(static_cast<int>(argv.size()), argv.data());
}

class ExportCommandTest : public ::testing::Test {
 protected:
  void SetUp() override {
    // one file per test: ctest -j runs the tests of this fixture in parallel processes
    track_ = dir() + "cmd_track_" +
             ::testing::UnitTest::GetInstance()->current_test_info()->name() + ".csv";
    std::ofstream f(track_);
    f << "t_us,x,y,heading_deg,var_x,cov_xy,var_y,activity,steps,event\n"
      << "0,0,0,0,0.01,0,0.01,still,0,start\n"
      << "800000,0.7,0,0,0.02,0,0.02,walk,1,step\n"
      << "oops,1.4,0,0,0.03,0,0.03,walk,2,step\n"
      << "1600000,1.4,0,0,0.03,0,0.03,walk,2,step\n"
      << "2000000,1.4,0,0,0.03,0,0.03,still,2,end\n";
  }
  std::string track_;
};

TEST_F(ExportCommandTest, WritesEachFormat) {
  const std::string gj = dir() + "cmd_out.geojson";
  ASSERT_EQ(run({"export", track_, "--origin", "-33.8568,151.2153,5", "--format", "geojson", "-o",
                 gj, "--start-time", "2026-12-13T10:00:00Z", "--name", "FF 1"}),
            0);
  test::JValue v;
  std::string err;
  ASSERT_TRUE(test::parse_json(hips::test::slurp(gj), v, err)) << err;
  EXPECT_EQ(v.get("type")->s, "FeatureCollection");
  EXPECT_EQ(v.get("features")->a.size(), 5u);  // the bad row was skipped: path + 4 points
  const auto& first = v.get("features")->a[0].get("geometry")->get("coordinates")->a[0];
  EXPECT_NEAR(first.a[0].n, 151.2153, 1e-7);
  EXPECT_NEAR(first.a[1].n, -33.8568, 1e-7);

  const std::string gpx = dir() + "cmd_out.gpx";
  ASSERT_EQ(run({"export", track_, "--origin=-33.8568,151.2153,5", "--format=gpx", "-o", gpx}), 0);
  const std::string text = hips::test::slurp(gpx);
  test::XmlParser xp(text);
  ASSERT_TRUE(xp.parse(err)) << err;

  const std::string csv = dir() + "cmd_out.csv";
  ASSERT_EQ(run({"export", track_, "--origin", "-33.8568,151.2153", "--format", "csv", "-o", csv}),
            0);
  std::istringstream in(hips::test::slurp(csv));
  std::string line;
  int n = 0;
  while (std::getline(in, line)) ++n;
  EXPECT_EQ(n, 5);  // header + 4 rows
}

TEST_F(ExportCommandTest, ExitCodes) {
  EXPECT_EQ(run({"export"}), 2);
  EXPECT_EQ(run({"export", track_, "--format", "geojson"}), 2);  // no origin
  EXPECT_EQ(run({"export", track_, "--origin", "1,2"}), 2);      // no format
  EXPECT_EQ(run({"export", track_, "--origin", "1,2", "--format", "kml"}), 2);
  EXPECT_EQ(run({"export", track_, "--origin", "100,2", "--format", "csv"}), 2);
  EXPECT_EQ(run({"export", track_, "--origin", "1,2", "--format", "csv", "--bogus"}), 2);
  EXPECT_EQ(run({"export", track_, "--origin", "1,2", "--format", "csv", "--start-time", "noon"}),
            2);
  EXPECT_EQ(run({"export", dir() + "missing.csv", "--origin", "1,2", "--format", "csv"}), 1);
  EXPECT_EQ(run({"export", track_, "--origin", "1,2", "--format", "csv", "-o",
                 "/nonexistent/dir/out.csv"}),
            1);
  EXPECT_EQ(run({"export", "--help"}), 0);
}

}  // namespace
}  // namespace hips::exports
