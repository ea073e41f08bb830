// `hips replay --live`: the bundled walk as Cursor-on-Target events, received on loopback.
#include <arpa/inet.h>
#include <gtest/gtest.h>

#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>
#include "tests/support/scratch.hpp"

#include <string>
#include <vector>

#include "firmware/cli/commands.hpp"

namespace hips::cli {
namespace {

TEST(ReplayLive, SendsTheTrackAsCotEventsPacedToTheRecording) {
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  ASSERT_GE(fd, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = 0;
  ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
  socklen_t len = sizeof a;
  ASSERT_EQ(::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len), 0);
  int big = 4 << 20;
  ::setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &big, sizeof big);
  const std::string target = "127.0.0.1:" + std::to_string(ntohs(a.sin_port));
  const std::string rec = std::string(HIPS_SOURCE_DIR) + "/data/bundled/recording.csv";
  const std::string cfg = std::string(HIPS_SOURCE_DIR) + "/data/demo-unit.toml";
  const std::string out = hips::test::scratch_path("live_track.csv");
  std::vector<std::string> args = {
      "replay", rec,        "--config",     cfg,         "--start=0,0,0", "-o",     out, "--live",
      target,   "--origin", "41.9,12.5,30", "--speedup", "400",           "--quiet"};
  std::vector<char*> argv;
  for (auto& s : args) argv.push_back(s.data());
  ASSERT_EQ(cmd_replay(static_cast<int>(argv.size()), argv.data()), 0);
  std::vector<std::string> got;
  char buf[8192];
  while (true) {
    const ssize_t n = ::recv(fd, buf, sizeof buf, MSG_DONTWAIT);
    if (n <= 0) break;
    got.emplace_back(buf, static_cast<std::size_t>(n));
  }
  ::close(fd);
  // 191 s of recording, at most one event per recording second, and only when a row is written
  // (steps, tags, activity changes: none while the wearer stands).
  EXPECT_GE(got.size(), 40u);
  EXPECT_LE(got.size(), 200u);
  ASSERT_FALSE(got.empty());
  // Dead-reckoned until the first tag correction, fused after it.
  EXPECT_NE(got.front().find("how=\"m-n\""), std::string::npos) << got.front();
  for (const auto& g : got) {
    EXPECT_NE(g.find("<event"), std::string::npos);
    EXPECT_NE(g.find("type=\"a-f-G-U-C\""), std::string::npos);
    // The walk stays within ~60 m of the origin: 41.9 +- 0.001 deg.
    EXPECT_TRUE(g.find("<point lat=\"41.899") != std::string::npos ||
                g.find("<point lat=\"41.900") != std::string::npos)
        << g;
    EXPECT_NE(g.find("<track course="), std::string::npos) << g;
  }
  // Once a tag has corrected the estimate, the events say the position is fused.
  EXPECT_NE(got.back().find("how=\"m-f\""), std::string::npos) << got.back();
}

}  // namespace
}  // namespace hips::cli
