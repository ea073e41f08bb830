// Restart state (atomic save, damaged files refused, resume policy), numbered files that never
// overwrite, and the sd_notify protocol received on a socket bound in the test.
#include <gtest/gtest.h>

#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include "firmware/device/recorder.hpp"
#include "firmware/device/sd_notify.hpp"
#include "firmware/device/state_file.hpp"
#include "tests/device/notify_socket.hpp"
#include "tests/support/scratch.hpp"

namespace hips::device {
namespace {

TEST(StateFile, SaveLoadRoundTripAndNoTempLeft) {
  const std::string d = hips::test::fresh_dir("device_state");
  SavedPose s;
  s.wall_ns = 1'700'000'000'123'456'789;
  s.t_us = 987654321;
  s.x = 12.5;
  s.y = -3.25;
  s.heading_deg = 91.5;
  s.heading_valid = true;
  s.sigma_m = 0.8;
  s.steps = 311;
  s.unit_id = "u1";
  s.recording = d + "/u1-0001.csv";
  std::string err;
  ASSERT_TRUE(save_pose(d + "/state.txt", s, &err)) << err;
  EXPECT_NE(::access((d + "/state.txt.tmp").c_str(), F_OK), 0);
  auto got = load_pose(d + "/state.txt", &err);
  ASSERT_TRUE(got) << err;
  EXPECT_EQ(got->wall_ns, s.wall_ns);
  EXPECT_EQ(got->x, s.x);
  EXPECT_EQ(got->y, s.y);
  EXPECT_EQ(got->heading_deg, s.heading_deg);
  EXPECT_EQ(got->steps, 311);
  EXPECT_EQ(got->recording, s.recording);
  // A second save replaces the first completely.
  s.x = 1.0;
  ASSERT_TRUE(save_pose(d + "/state.txt", s, &err));
  EXPECT_EQ(load_pose(d + "/state.txt", &err)->x, 1.0);
}

TEST(StateFile, DamagedFilesAreRefusedWithFileAndLine) {
  const std::string d = hips::test::fresh_dir("device_state_bad");
  std::string err;
  EXPECT_FALSE(load_pose(d + "/missing.txt", &err));
  EXPECT_NE(err.find("missing.txt"), std::string::npos);
  SavedPose s;
  ASSERT_TRUE(save_pose(d + "/s.txt", s, &err));
  std::ifstream in(d + "/s.txt");
  std::stringstream all;
  all << in.rdbuf();
  const std::string text = all.str();
  // Truncated in the middle (a file written without the rename protocol): incomplete.
  {
    std::ofstream f(d + "/t.txt");
    f << text.substr(0, text.size() / 2);
  }
  EXPECT_FALSE(load_pose(d + "/t.txt", &err));
  {
    std::ofstream f(d + "/n.txt");
    f << "hips-state 1\nx=abc\n";
  }
  EXPECT_FALSE(load_pose(d + "/n.txt", &err));
  EXPECT_NE(err.find("n.txt:2: x"), std::string::npos) << err;
}

TEST(StateFile, ResumeGrowsSigmaByWalkingSpeedTimesDowntime) {
  SavedPose s;
  s.wall_ns = 1'000'000'000'000;
  s.sigma_m = 0.5;
  ResumePolicy p;
  p.walk_speed_mps = 1.5;
  p.max_downtime_s = 600;
  ResumeDecision d = decide_resume(s, s.wall_ns + 10'000'000'000, p);
  EXPECT_TRUE(d.resume);
  EXPECT_NEAR(d.downtime_s, 10.0, 1e-9);
  EXPECT_NEAR(d.sigma_m, 0.5 + 15.0, 1e-9);
  d = decide_resume(s, s.wall_ns + 601'000'000'000, p);
  EXPECT_FALSE(d.resume);
  d = decide_resume(s, s.wall_ns - 5'000'000'000, p);  // clock set back
  EXPECT_TRUE(d.resume);
  EXPECT_NEAR(d.sigma_m, 0.5, 1e-9);
  EXPECT_NE(d.why.find("future"), std::string::npos);
}

using test_support::NotifySocket;

TEST(SdNotify, SendsTheProtocolLinesToTheSocket) {
  NotifySocket sock("/tmp/hips-notify-" + std::to_string(::getpid()));
  SdNotifier n(sock.path, 2'000'000);
  ASSERT_TRUE(n.enabled());
  EXPECT_EQ(n.watchdog_usec(), 2'000'000);
  EXPECT_TRUE(n.ready());
  EXPECT_TRUE(n.status("samples 5"));
  EXPECT_TRUE(n.watchdog());
  EXPECT_EQ(sock.drain(), "READY=1\nSTATUS=samples 5\nWATCHDOG=1\n");
  SdNotifier off("", 0);
  EXPECT_FALSE(off.enabled());
  EXPECT_FALSE(off.ready());
}

TEST(SdNotify, ReadsNotifySocketAndWatchdogFromTheEnvironment) {
  NotifySocket sock("/tmp/hips-notify-env-" + std::to_string(::getpid()));
  ::setenv("NOTIFY_SOCKET", sock.path.c_str(), 1);
  ::setenv("WATCHDOG_USEC", "3000000", 1);
  ::setenv("WATCHDOG_PID", std::to_string(::getpid()).c_str(), 1);
  SdNotifier n;
  ::unsetenv("NOTIFY_SOCKET");
  ::unsetenv("WATCHDOG_USEC");
  ::unsetenv("WATCHDOG_PID");
  EXPECT_EQ(n.watchdog_usec(), 3'000'000);
  EXPECT_TRUE(n.stopping());
  EXPECT_EQ(sock.drain(), "STOPPING=1\n");
}

}  // namespace
}  // namespace hips::device
