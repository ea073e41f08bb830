// Pose sentences: checksum (against the classic NMEA example), format -> parse round trip,
// damaged lines rejected; device configuration (the shipped example must load).
#include <gtest/gtest.h>

#include <fcntl.h>
#include <poll.h>
#include <unistd.h>

#include <cstdlib>

#include <cstring>
#include <fstream>
#include <string>

#include "firmware/app/config.hpp"
#include "firmware/device/device_config.hpp"
#include "firmware/device/pose_stream.hpp"
#include "hal/linux/serial/termios_stream.hpp"
#include "tests/support/scratch.hpp"

namespace hips::device {
namespace {

TEST(PoseStream, ChecksumMatchesTheNmeaExample) {
  const char* body = "GPGLL,4916.45,N,12311.12,W,225444,A,";  // NMEA 0183 example: *1D
  EXPECT_EQ(sentence_checksum(body, std::strlen(body)), 0x1D);
}

TEST(PoseStream, FormatParseRoundTrip) {
  PoseReport p;
  p.t_us = 123456789;
  p.x = -12.345;
  p.y = 7.891;
  p.heading_deg = -179.96;
  p.sigma_m = 1.234;
  p.walking = true;
  p.steps = 42;
  p.flags = kFlagResumed | kFlagReaderDown;
  char buf[160];
  const std::size_t n = format_pose("unit-7", p, buf, sizeof buf);
  ASSERT_GT(n, 0u);
  const std::string line(buf, n);
  EXPECT_EQ(line.substr(line.size() - 2), "\r\n");
  EXPECT_EQ(line.rfind("$PHIPS,unit-7,123456789,-12.35,7.89,-180.0,1.23,walk,42,5*", 0), 0u)
      << line;
  std::string unit, err;
  PoseReport q;
  ASSERT_TRUE(parse_pose(line, &unit, &q, &err)) << err;
  EXPECT_EQ(unit, "unit-7");
  EXPECT_EQ(q.t_us, p.t_us);
  EXPECT_NEAR(q.x, p.x, 0.005);
  EXPECT_NEAR(q.y, p.y, 0.005);
  EXPECT_EQ(q.steps, 42);
  EXPECT_TRUE(q.walking);
  EXPECT_EQ(q.flags, p.flags);
}

TEST(PoseStream, DamagedLinesAreRejectedWithAReason) {
  PoseReport p;
  char buf[160];
  const std::size_t n = format_pose("u1", p, buf, sizeof buf);
  std::string good(buf, n), err;
  ASSERT_TRUE(parse_pose(good, nullptr, nullptr, &err)) << err;
  std::string flipped = good;
  flipped[8] = flipped[8] == '0' ? '1' : '0';
  EXPECT_FALSE(parse_pose(flipped, nullptr, nullptr, &err));
  EXPECT_NE(err.find("checksum"), std::string::npos) << err;
  EXPECT_FALSE(parse_pose(good.substr(0, good.size() - 5), nullptr, nullptr, &err));
  EXPECT_FALSE(parse_pose("$GPGLL,4916.45,N,12311.12,W,225444,A,*1D", nullptr, nullptr, &err));
  EXPECT_FALSE(parse_pose("", nullptr, nullptr, &err));
}

// Lines logged by units from before the rename ($HIPS, its checksum over "HIPS,...") still read.
TEST(PoseStream, OldHipsLinesOfExistingLogsStillParse) {
  const std::string old_line = "$HIPS,ff01,73526012,12.34,-5.60,91.3,1.85,walk,118,0*2D\r\n";
  std::string unit, err;
  PoseReport q;
  ASSERT_TRUE(parse_pose(old_line, &unit, &q, &err)) << err;
  EXPECT_EQ(unit, "ff01");
  EXPECT_EQ(q.t_us, 73526012);
  EXPECT_DOUBLE_EQ(q.sigma_m, 1.85);
  EXPECT_EQ(q.steps, 118);
  // The same fields under the new address: a different checksum, also read.
  const std::string new_line = "$PHIPS,ff01,73526012,12.34,-5.60,91.3,1.85,walk,118,0*7D";
  ASSERT_TRUE(parse_pose(new_line, &unit, &q, &err)) << err;
  EXPECT_EQ(q.steps, 118);
  // The old checksum under the new address (or the reverse) is a damaged line.
  EXPECT_FALSE(parse_pose("$PHIPS,ff01,73526012,12.34,-5.60,91.3,1.85,walk,118,0*2D", nullptr,
                          nullptr, &err));
  EXPECT_NE(err.find("checksum"), std::string::npos) << err;
  EXPECT_FALSE(parse_pose("$PHIPSX,ff01,73526012,12.34,-5.60,91.3,1.85,walk,118,0*7D", nullptr,
                          nullptr, &err));
}

// An independent NMEA 0183 parser (pynmea2, when installed) accepts both sentences as
// proprietary ones of maker "HIP" with a valid checksum, and rejects the old "$HIPS".
TEST(PoseStream, PynmeaReadsThePoseAndHealthSentences) {
  if (std::system("python3 -c 'import pynmea2' > /dev/null 2>&1") != 0)
    GTEST_SKIP() << "pynmea2 not installed (pip install pynmea2)";
  PoseReport p;
  p.x = 3.5;
  p.steps = 7;
  HealthReport h;
  h.samples = 52;
  char pose[160], health[200];
  const std::size_t np = format_pose("u1", p, pose, sizeof pose);
  const std::size_t nh = format_health("u1", h, health, sizeof health);
  ASSERT_GT(np, 0u);
  ASSERT_GT(nh, 0u);
  const std::string script =
      "import sys, pynmea2\n"
      "for line, kind in (('" +
      std::string(pose, np - 2) + "', 'S'), ('" + std::string(health, nh - 2) +
      "', 'H')):\n"
      "    m = pynmea2.parse(line, check=True)\n"
      "    assert isinstance(m, pynmea2.ProprietarySentence), type(m)\n"
      "    assert m.manufacturer == 'HIP' and m.data[0] == kind and m.data[1] == 'u1', m.data\n"
      "try:\n"
      "    pynmea2.parse('$HIPS,ff01,73526012,12.34,-5.60,91.3,1.85,walk,118,0*2D', check=True)\n"
      "    sys.exit('pynmea2 accepted the old $HIPS')\n"
      "except pynmea2.ParseError:\n"
      "    pass\n";
  const std::string path = test::scratch_path("pynmea_check.py");
  std::ofstream(path) << script;
  const std::string cmd = "python3 '" + path + "'";
  EXPECT_EQ(std::system(cmd.c_str()), 0) << script;
  std::remove(path.c_str());
}

TEST(PoseStream, HealthSentenceIsChecksummed) {
  HealthReport h;
  h.samples = 1000;
  h.missed = 3;
  h.polling = true;
  char buf[200];
  const std::size_t n = format_health("u1", h, buf, sizeof buf);
  ASSERT_GT(n, 0u);
  const std::string line(buf, n);
  EXPECT_EQ(line.rfind("$PHIPH,u1,0,1000,3,0,0,0,1,", 0), 0u) << line;
  const std::size_t star = line.find('*');
  ASSERT_NE(star, std::string::npos);
  EXPECT_EQ(std::stoul(line.substr(star + 1, 2), nullptr, 16),
            sentence_checksum(buf + 1, star - 1));
  EXPECT_EQ(format_health("u1", h, buf, 20), 0u);  // does not fit: nothing, no overflow
}

// The serial pose output over a pseudo-terminal (what a UART or /dev/rfcomm0 looks like).
TEST(PoseStream, SerialOutputWritesLinesAndSurvivesAHangUp) {
  const int master = ::posix_openpt(O_RDWR | O_NOCTTY);
  ASSERT_GE(master, 0);
  ASSERT_EQ(::grantpt(master), 0);
  ASSERT_EQ(::unlockpt(master), 0);
  hal::SerialSettings ss;
  ss.path = ::ptsname(master);
  ss.baud = 115200;
  ss.write_timeout_ms = 0;
  hal::TermiosStream tty(ss);
  ASSERT_TRUE(tty.reopen()) << tty.last_error();
  StreamPoseOutput out(tty, 1'000'000);
  PoseReport p;
  p.steps = 3;
  char buf[160];
  const std::size_t n = format_pose("u9", p, buf, sizeof buf);
  ASSERT_TRUE(out.send(buf, n));
  std::string got;
  for (int i = 0; i < 50 && got.find('\n') == std::string::npos; ++i) {
    pollfd pfd{master, POLLIN, 0};
    if (::poll(&pfd, 1, 20) > 0) {
      char r[256];
      const ssize_t k = ::read(master, r, sizeof r);
      if (k > 0) got.append(r, static_cast<std::size_t>(k));
    }
  }
  PoseReport q;
  std::string unit, err;
  ASSERT_TRUE(parse_pose(got, &unit, &q, &err)) << err << ": " << got;
  EXPECT_EQ(unit, "u9");
  EXPECT_EQ(q.steps, 3);
  EXPECT_EQ(out.sent(), 1u);
  // The far end goes away: sends fail fast and are counted, never block.
  ::close(master);
  for (int i = 0; i < 5; ++i) {
    out.set_now_us(i * 100'000);
    EXPECT_FALSE(out.send(buf, n));
  }
  EXPECT_EQ(out.errors(), 5u);
}

TEST(DeviceConfig, ShippedExampleLoads) {
  const std::string path = std::string(HIPS_SOURCE_DIR) + "/deploy/hips.toml.example";
  UnitConfig u;
  std::string err;
  // The example's tag map path is relative and need not exist for parsing.
  ASSERT_TRUE(load_unit_config(path, u, &err)) << err;
  EXPECT_FALSE(u.device.unit_id.empty());
  EXPECT_TRUE(u.app.mount_rpy_deg.has_value());
  EXPECT_GT(u.device.pose_rate_hz, 0.0);
  // A replay reads the same file: the device sections are skipped, the shared ones read.
  app::Config replay_cfg;
  ASSERT_TRUE(load_replay_config(path, replay_cfg, &err)) << err;
  EXPECT_TRUE(replay_cfg.mount_set);
}

TEST(DeviceConfig, UnknownKeyAndBadValueNameFileLineAndKey) {
  const std::string path = std::string(HIPS_BINARY_DIR) + "/device_bad.toml";
  {
    std::ofstream f(path);
    f << "[device]\nunit_id = \"a\"\n\n[output]\npose_rat_hz = 2\n";
  }
  UnitConfig dc;
  std::string err;
  EXPECT_FALSE(load_unit_config(path, dc, &err));
  EXPECT_NE(err.find(path + ":5: output.pose_rat_hz: unknown key"), std::string::npos) << err;
  {
    std::ofstream f(path);
    f << "[imu]\nodr_hz = 100\n";
  }
  EXPECT_FALSE(load_unit_config(path, dc, &err));
  EXPECT_NE(err.find(":2: imu.odr_hz"), std::string::npos) << err;
  {
    std::ofstream f(path);
    f << "[device]\nunit_id = \"bad,id\"\n";
  }
  EXPECT_FALSE(load_unit_config(path, dc, &err));
  EXPECT_NE(err.find("device.unit_id"), std::string::npos) << err;
}

}  // namespace
}  // namespace hips::device
