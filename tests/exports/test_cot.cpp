// CoT: the ce conversion, the event XML parsed back, and the UDP sender against a real socket
// bound on 127.0.0.1 (never any other address).
#include <arpa/inet.h>
#include <gtest/gtest.h>

#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>
#include "tests/support/alloc_counter.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <new>
#include <random>

#include "firmware/exports/commands.hpp"
#include "firmware/exports/cot.hpp"
#include "firmware/exports/cot_output.hpp"
#include "firmware/exports/cot_sender.hpp"
#include "firmware/exports/geodetic.hpp"
#include "firmware/exports/iso_time.hpp"
#include "firmware/exports/uncertainty.hpp"
#include "tests/exports/mini_xml.hpp"
#include "tests/support/scratch.hpp"

#include <sys/stat.h>

#include <thread>

// Counting global allocator: lets a test assert that a code path does not touch the heap.

namespace hips::exports {
namespace {

Mat2 rot(double a) {
  Mat2 r;
  r << std::cos(a), -std::sin(a), std::sin(a), std::cos(a);
  return r;
}

TEST(ExportCircularSigma, EqualsSigmaForACircularCovariance) {
  for (double s : {0.01, 0.5, 1.0, 3.7, 120.0}) {
    const Mat2 p = Mat2::Identity() * s * s;
    EXPECT_NEAR(circular_sigma(p), s, 1e-9 * s) << s;
  }
}

TEST(ExportCircularSigma, OneDimensionalLimit) {
  // P = diag(s^2, 0): mass inside r is erf(r / (s sqrt 2)); solve erf(u) = 1 - e^-1/2.
  double lo = 0.0, hi = 2.0;
  for (int i = 0; i < 100; ++i) {
    const double m = 0.5 * (lo + hi);
    (std::erf(m) < 1.0 - std::exp(-0.5) ? lo : hi) = m;
  }
  const double want = lo * std::sqrt(2.0);  // 0.5152...
  Mat2 p = Mat2::Zero();
  p(0, 0) = 4.0;
  EXPECT_NEAR(circular_sigma(p), 2.0 * want, 1e-6);
  EXPECT_NEAR(want, 0.5152, 1e-3);
}

TEST(ExportCircularSigma, MonteCarloOfAnEllipse) {
  Mat2 p;
  p << 4.0, 0.0, 0.0, 1.0;
  const Mat2 pr = rot(0.7) * p * rot(0.7).transpose();  // rotated: the answer must not change
  const double ce = circular_sigma(p);
  EXPECT_NEAR(circular_sigma(pr), ce, 1e-9);
  EXPECT_GT(ce, 1.0);
  EXPECT_LT(ce, 2.0);
  std::mt19937_64 rng(42);
  std::normal_distribution<double> n(0.0, 1.0);
  const Eigen::LLT<Mat2> llt(pr);
  const Mat2 l = llt.matrixL();
  const int kN = 400000;
  int inside = 0;
  for (int i = 0; i < kN; ++i) {
    const Vec2 x = l * Vec2(n(rng), n(rng));
    if (x.norm() <= ce) ++inside;
  }
  // binomial 1-sigma at 400k samples is 0.00077
  EXPECT_NEAR(static_cast<double>(inside) / kN, 1.0 - std::exp(-0.5), 0.004);
}

TEST(ExportCircularSigma, EdgeCases) {
  EXPECT_EQ(circular_sigma(Mat2::Zero()), 0.0);
  EXPECT_TRUE(std::isnan(circular_sigma(Mat2::Constant(std::nan("")))));
  EXPECT_TRUE(std::isinf(circular_sigma(Mat2::Identity() * 1e308)));  // eigenvalues overflow
  const double tiny = std::numeric_limits<double>::denorm_min();
  EXPECT_GT(circular_sigma(Mat2::Identity() * tiny), 0.0);
  EXPECT_TRUE(std::isfinite(circular_sigma(Mat2::Identity() * tiny)));
}

CotPose sample_pose() {
  CotPose p;
  EXPECT_TRUE(parse_iso8601_utc("2026-12-13T10:00:00.250Z", p.time_unix_us));
  p.lat_deg = 48.8583123;
  p.lon_deg = 2.2945456;
  p.hae_m = 35.25;
  p.cov_en << 0.09, 0.0, 0.0, 0.09;  // sigma 0.3 m
  p.heading_deg = 100.0;             // 10 deg north of west... course 350
  p.speed_mps = 1.234;
  return p;
}

std::unique_ptr<test::XNode> parse_event(const std::string& xml) {
  test::XmlParser xp(xml);
  std::string err;
  auto root = xp.parse(err);
  EXPECT_TRUE(root) << err << "\n" << xml;
  EXPECT_NE(xp.declaration().find("encoding=\"UTF-8\""), std::string::npos);
  if (!root) return std::make_unique<test::XNode>();  // failed above; callers may chain
  return root;
}

TEST(ExportCotEvent, FieldsParseBack) {
  CotIdentity id;
  id.uid = "HIPS-ff7";
  id.callsign = "Engine 7 / Smith";
  id.stale_us = 15'000'000;
  const CotPose p = sample_pose();
  char buf[2048];
  const std::size_t n = format_cot_event(id, p, buf, sizeof buf);
  ASSERT_GT(n, 0u);
  EXPECT_EQ(std::strlen(buf), n);
  const auto ev = parse_event(buf);
  ASSERT_TRUE(ev);
  EXPECT_EQ(ev->name, "event");
  EXPECT_EQ(ev->at("version"), "2.0");
  EXPECT_EQ(ev->at("uid"), "HIPS-ff7");
  EXPECT_EQ(ev->at("type"), "a-f-G-U-C");
  EXPECT_EQ(ev->at("how"), "m-n");  // never corrected by a tag: inertial
  EXPECT_EQ(ev->at("time"), "2026-12-13T10:00:00.250Z");
  EXPECT_EQ(ev->at("start"), "2026-12-13T10:00:00.250Z");
  EXPECT_EQ(ev->at("stale"), "2026-12-13T10:00:15.250Z");
  ASSERT_TRUE(ev->has_child("point"));
  const test::XNode* pt = ev->child("point");
  EXPECT_NEAR(std::stod(pt->at("lat")), p.lat_deg, 1e-7);
  EXPECT_NEAR(std::stod(pt->at("lon")), p.lon_deg, 1e-7);
  EXPECT_NEAR(std::stod(pt->at("hae")), 35.25, 1e-9);
  EXPECT_NEAR(std::stod(pt->at("ce")), 0.30, 1e-9);
  EXPECT_EQ(std::stod(pt->at("le")), kCotUnknown);
  ASSERT_TRUE(ev->has_child("detail"));
  const test::XNode* det = ev->child("detail");
  EXPECT_EQ(det->child("contact")->at("callsign"), "Engine 7 / Smith");
  ASSERT_TRUE(det->has_child("track"));
  const test::XNode* tr = det->child("track");
  EXPECT_NEAR(std::stod(tr->at("course")), 350.0, 1e-9);
  EXPECT_NEAR(std::stod(tr->at("speed")), 1.23, 1e-9);
}

TEST(ExportCotEvent, CeFromAnEllipticalCovariance) {
  CotIdentity id;
  CotPose p = sample_pose();
  p.cov_en << 2.0, 0.8, 0.8, 0.5;
  char buf[2048];
  ASSERT_GT(format_cot_event(id, p, buf, sizeof buf), 0u);
  const auto ev = parse_event(buf);
  const double ce = std::stod(ev->child("point")->at("ce"));
  EXPECT_GE(ce, circular_sigma(p.cov_en) - 1e-9);  // rounded up to the printed 0.01 m
  EXPECT_LT(ce, circular_sigma(p.cov_en) + 0.01);
  const SigmaEllipse e = sigma_ellipse(p.cov_en);
  EXPECT_GT(ce, e.minor);
  EXPECT_LT(ce, e.major);
}

TEST(ExportCotEvent, CourseIsCompassBearing) {
  CotIdentity id;
  CotPose p = sample_pose();
  char buf[2048];
  const double cases[][2] = {{90, 0},     {0, 90},  {-90, 180},  {180, 270},
                             {-179, 269}, {45, 45}, {89.999, 0}, {90.001, 0}};
  for (const auto& c : cases) {
    p.heading_deg = c[0];
    ASSERT_GT(format_cot_event(id, p, buf, sizeof buf), 0u);
    const auto ev = parse_event(buf);
    const double course = std::stod(ev->child("detail")->child("track")->at("course"));
    EXPECT_GE(course, 0.0);
    EXPECT_LT(course, 360.0);
    const double d = std::remainder(course - c[1], 360.0);
    EXPECT_NEAR(d, 0.0, 0.006) << "heading " << c[0];
  }
}

TEST(ExportCotEvent, HowUnknownsAndEscaping) {
  CotIdentity id;
  id.uid = "a&b<c>\"'";
  CotPose p = sample_pose();
  p.rfid_corrected = true;
  p.cov_en = Mat2::Constant(std::nan(""));
  p.hae_m = std::nan("");
  p.heading_deg = std::nan("");
  char buf[2048];
  ASSERT_GT(format_cot_event(id, p, buf, sizeof buf), 0u);
  const auto ev = parse_event(buf);
  EXPECT_EQ(ev->at("uid"), "a&b<c>\"'");
  EXPECT_EQ(ev->at("how"), "m-f");
  EXPECT_EQ(std::stod(ev->child("point")->at("ce")), kCotUnknown);
  EXPECT_EQ(std::stod(ev->child("point")->at("hae")), kCotUnknown);
  EXPECT_FALSE(ev->child("detail")->has_child("track"));
  id.how = "h-e";
  ASSERT_GT(format_cot_event(id, p, buf, sizeof buf), 0u);
  EXPECT_EQ(parse_event(buf)->at("how"), "h-e");
  EXPECT_EQ(format_cot_event(id, p, buf, 100), 0u);  // does not fit: refused, not cut
}

TEST(ExportHostPort, Parses) {
  std::string h, e;
  uint16_t port = 0;
  ASSERT_TRUE(parse_host_port("239.2.3.1:6969", h, port, e));
  EXPECT_EQ(h, "239.2.3.1");
  EXPECT_EQ(port, 6969);
  ASSERT_TRUE(parse_host_port("[::1]:4242", h, port, e));
  EXPECT_EQ(h, "::1");
  EXPECT_FALSE(parse_host_port("localhost", h, port, e));
  EXPECT_FALSE(parse_host_port("localhost:0", h, port, e));
  EXPECT_FALSE(parse_host_port("localhost:70000", h, port, e));
  EXPECT_FALSE(parse_host_port("[::1]4242", h, port, e));
}

class Receiver {
 public:
  Receiver() {
    fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    a.sin_port = 0;  // ephemeral
    EXPECT_EQ(::bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
    socklen_t len = sizeof a;
    ::getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &len);
    port_ = ntohs(a.sin_port);
  }
  ~Receiver() { ::close(fd_); }
  uint16_t port() const { return port_; }
  /// One datagram, or "" after timeout_ms.
  std::string recv(int timeout_ms) {
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, timeout_ms) <= 0) return "";
    char b[65536];
    const ssize_t n = ::recv(fd_, b, sizeof b, 0);
    return n > 0 ? std::string(b, static_cast<std::size_t>(n)) : std::string();
  }

 private:
  int fd_ = -1;
  uint16_t port_ = 0;
};

TEST(ExportCotUdp, DatagramsArriveWellFormed) {
  Receiver rx;
  CotUdpSender tx;
  UdpTarget target;
  target.host = "127.0.0.1";
  target.port = rx.port();
  target.max_rate_hz = 10.0;
  std::string err;
  ASSERT_TRUE(tx.open(target, err)) << err;
  CotIdentity id;
  id.uid = "HIPS-udp";
  CotPose p = sample_pose();
  p.cov_en << 1.0, 0.0, 0.0, 0.25;
  const int64_t t0 = 1'000'000'000;
  for (int i = 0; i < 5; ++i) {
    p.heading_deg = -90.0 + 10.0 * i;
    ASSERT_EQ(tx.send_pose(id, p, t0 + i * 100'000), SendStatus::kSent);
  }
  for (int i = 0; i < 5; ++i) {
    const std::string d = rx.recv(2000);
    ASSERT_FALSE(d.empty()) << "datagram " << i << " missing";
    const auto ev = parse_event(d);
    ASSERT_TRUE(ev);
    EXPECT_EQ(ev->at("uid"), "HIPS-udp");
    const double ce = std::stod(ev->child("point")->at("ce"));
    EXPECT_GE(ce, circular_sigma(p.cov_en) - 1e-9);
    EXPECT_LT(ce, circular_sigma(p.cov_en) + 0.01);
    EXPECT_NEAR(std::stod(ev->child("detail")->child("track")->at("course")), 180.0 - 10.0 * i,
                1e-9);
  }
  EXPECT_EQ(tx.counters().sent, 5);
}

TEST(ExportCotUdp, RateLimitRefusesBursts) {
  Receiver rx;
  CotUdpSender tx;
  UdpTarget target;
  target.host = "127.0.0.1";
  target.port = rx.port();
  target.max_rate_hz = 2.0;  // 500 ms apart
  std::string err;
  ASSERT_TRUE(tx.open(target, err)) << err;
  CotIdentity id;
  const CotPose p = sample_pose();
  EXPECT_EQ(tx.send_pose(id, p, 10'000'000), SendStatus::kSent);
  EXPECT_EQ(tx.send_pose(id, p, 10'100'000), SendStatus::kRateLimited);
  EXPECT_EQ(tx.send_pose(id, p, 10'499'999), SendStatus::kRateLimited);
  EXPECT_EQ(tx.send_pose(id, p, 10'500'000), SendStatus::kSent);
  EXPECT_EQ(tx.counters().sent, 2);
  EXPECT_EQ(tx.counters().rate_limited, 2);
  EXPECT_FALSE(rx.recv(1000).empty());
  EXPECT_FALSE(rx.recv(1000).empty());
  EXPECT_TRUE(rx.recv(100).empty());
}

TEST(ExportCotUdp, NeverBlocksNorAllocatesPerSend) {
  Receiver rx;  // never read during the burst: its buffer fills, the sender must not care
  CotUdpSender tx;
  UdpTarget target;
  target.host = "127.0.0.1";
  target.port = rx.port();
  target.max_rate_hz = 0.0;  // no limit: every call reaches the socket
  std::string err;
  ASSERT_TRUE(tx.open(target, err)) << err;
  const CotIdentity id;
  CotPose p = sample_pose();
  const long before = hips::test::heap_allocations();
  const auto w0 = std::chrono::steady_clock::now();
  for (int i = 0; i < 2000; ++i) {
    p.time_unix_us += 1000;
    const SendStatus s = tx.send_pose(id, p, i);
    ASSERT_TRUE(s == SendStatus::kSent || s == SendStatus::kWouldBlock) << to_string(s);
  }
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
  EXPECT_EQ(hips::test::heap_allocations() - before, 0) << "send_pose allocated";
  std::printf("[ cot ] 2000 sends in %.1f ms (a blocking send would hang: ctest's timeout)\n",
              secs * 1e3);
  EXPECT_EQ(tx.counters().sent + tx.counters().would_block, 2000);
}

TEST(ExportCotUdp, SendWithoutOpenIsAStatus) {
  CotUdpSender tx;
  EXPECT_EQ(tx.send("x", 1, 0), SendStatus::kNotOpen);
}

TEST(ExportCotSendCommand, ReplaysTheTrackToLoopback) {
  const std::string path = std::string(HIPS_BINARY_DIR) + "/tests/exports/cot_send_track.csv";
  {
    std::ofstream f(path);
    f << "t_us,x,y,heading_deg,var_x,cov_xy,var_y,activity,steps,event\n"
      << "0,0,0,90,0.04,0,0.04,still,0,start\n"
      << "700000,0,0.7,90,0.05,0,0.06,walk,1,step\n"
      << "1400000,0,1.4,90,0.06,0,0.08,walk,2,step\n"
      << "1500000,0.2,1.5,90,0.0625,0,0.0625,walk,2,tag\n"
      << "2100000,0,2.1,90,0.07,0,0.09,walk,3,step\n"
      << "3050000,0,2.1,90,0.07,0,0.09,still,3,end\n";
  }
  Receiver rx;
  const std::string to = "127.0.0.1:" + std::to_string(rx.port());
  const char* argv[] = {"cot-send",     path.c_str(),
                        "--origin",     "48.8583,2.2945,35",
                        "--to",         to.c_str(),
                        "--rate",       "2",
                        "--speedup",    "20",
                        "--uid",        "ff-1",
                        "--start-time", "2026-12-13T10:00:00Z"};
  const int rc = cmd_cot_send(static_cast<int>(std::size(argv)), const_cast<char**>(argv));
  ASSERT_EQ(rc, 0);
  // ticks at 0, 0.5, ..., 3.0 s, then one more period for the end row (3.05 s): 8 events
  std::vector<std::unique_ptr<test::XNode>> evs;
  for (;;) {
    const std::string d = rx.recv(200);
    if (d.empty()) break;
    evs.push_back(parse_event(d));
  }
  ASSERT_EQ(evs.size(), 8u);
  EXPECT_EQ(evs[0]->at("time"), "2026-12-13T10:00:00.000Z");
  EXPECT_EQ(evs[1]->at("time"), "2026-12-13T10:00:00.500Z");
  EXPECT_EQ(evs[7]->at("time"), "2026-12-13T10:00:03.500Z");
  EXPECT_EQ(evs[0]->at("uid"), "ff-1");
  EXPECT_EQ(evs[0]->at("how"), "m-n");
  EXPECT_EQ(evs[3]->at("how"), "m-f");  // t = 1.5 s: the tag row has been applied
  EXPECT_NEAR(std::stod(evs[0]->child("point")->at("lat")), 48.8583, 1e-7);
  EXPECT_NEAR(std::stod(evs[0]->child("point")->at("ce")), 0.2, 1e-9);
  EXPECT_NEAR(std::stod(evs[2]->child("detail")->child("track")->at("course")), 0.0, 1e-9);
  EXPECT_EQ(std::stod(evs[0]->child("detail")->child("track")->at("speed")), 0.0);  // still
  EXPECT_GT(std::stod(evs[2]->child("detail")->child("track")->at("speed")), 0.5);
}

TEST(ExportCotSendCommand, BadArgumentsAreUsageErrors) {
  const char* a1[] = {"cot-send"};
  EXPECT_EQ(cmd_cot_send(1, const_cast<char**>(a1)), 2);
  const char* a2[] = {"cot-send", "t.csv", "--origin", "1,2", "--to", "nohostport"};
  EXPECT_EQ(cmd_cot_send(6, const_cast<char**>(a2)), 2);
  const char* a3[] = {"cot-send", "t.csv", "--origin", "1,2", "--to", "127.0.0.1:9", "--rate", "0"};
  EXPECT_EQ(cmd_cot_send(8, const_cast<char**>(a3)), 2);
  const char* a4[] = {"cot-send", "/nonexistent.csv", "--origin", "1,2", "--to", "127.0.0.1:9"};
  EXPECT_EQ(cmd_cot_send(6, const_cast<char**>(a4)), 1);
}

// The unit's ce is the pose's sigma_m = sqrt((var_x + var_y) / 2): for any covariance it is at
// least the circular 1-sigma of the schema, so sending it never claims better than the estimate.
TEST(ExportCotFromTheUnit, PoseSigmaIsNeverBelowTheCircularSigma) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int i = 0; i < 2000; ++i) {
    Mat2 d = Mat2::Zero();
    d(0, 0) = std::pow(10.0, 4.0 * u(rng) - 2.0);
    d(1, 1) = d(0, 0) * u(rng) * u(rng);
    const double a = 6.3 * u(rng);
    const Mat2 p = rot(a) * d * rot(a).transpose();
    const Mat2 ps = 0.5 * (p + p.transpose());
    const double sigma_m = std::sqrt(0.5 * ps.trace());
    ASSERT_GE(sigma_m, circular_sigma(ps) * (1.0 - 1e-9)) << ps;
  }
}

TEST(ExportCotFromTheUnit, SettingsAreCheckedNamingTheKey) {
  CotOutputSettings s;
  std::string why;
  EXPECT_TRUE(check_cot_settings(s, &why)) << why;  // off
  s.target = "239.2.3.1:6969";
  EXPECT_FALSE(check_cot_settings(s, &why));
  EXPECT_NE(why.find("output.cot_origin"), std::string::npos) << why;
  s.origin = Geodetic{48.8583, 2.2945, 35.0};
  EXPECT_TRUE(check_cot_settings(s, &why)) << why;
  s.team = "Pink";
  EXPECT_FALSE(check_cot_settings(s, &why));
  EXPECT_NE(why.find("output.cot_team"), std::string::npos) << why;
  s.team = "Dark Blue";
  s.role = "Captain";
  EXPECT_FALSE(check_cot_settings(s, &why));
  EXPECT_NE(why.find("output.cot_role"), std::string::npos) << why;
  s.role = "Medic";
  s.target = "tcp://tak.example:notaport";
  EXPECT_FALSE(check_cot_settings(s, &why));
  EXPECT_NE(why.find("output.cot"), std::string::npos) << why;
  s.target = "udp://[::1]:6969";
  s.origin.lat_deg = 91.0;
  EXPECT_FALSE(check_cot_settings(s, &why));
}

// A TAK-server stand-in: a TCP socket listening on 127.0.0.1 (ephemeral port), or -1.
int tcp_listener() {
  const int srv = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (srv < 0 || ::bind(srv, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 ||
      ::listen(srv, 4) != 0)
    return -1;
  return srv;
}

// CoT settings sending to that listener's port.
CotOutputSettings tcp_settings(int srv) {
  sockaddr_in a{};
  socklen_t len = sizeof a;
  ::getsockname(srv, reinterpret_cast<sockaddr*>(&a), &len);
  CotOutputSettings s;
  s.target = "tcp://127.0.0.1:" + std::to_string(ntohs(a.sin_port));
  s.origin = Geodetic{48.8583, 2.2945, 35.0};
  return s;
}

// A TAK server's plain TCP input: events back to back on one stream, each complete.
TEST(ExportCotFromTheUnit, TcpStreamCarriesWholeEvents) {
  const int srv = tcp_listener();
  ASSERT_GE(srv, 0);
  CotOutput out;
  std::string err;
  ASSERT_TRUE(out.open(tcp_settings(srv), "tcp1", 1.0, &err)) << err;
  CotFix fix;
  fix.time_unix_us = 1'800'000'000'000'000;
  int sent = 0;
  for (int i = 0; i < 200 && sent < 3; ++i) {  // the first sends may meet a connect in progress
    fix.x = sent;
    if (out.send(fix, i * 1'000'000LL) == SendStatus::kSent) ++sent;
    if (sent == 0) ::usleep(2000);
  }
  ASSERT_EQ(sent, 3);
  const int c = ::accept(srv, nullptr, nullptr);
  ASSERT_GE(c, 0);
  std::string stream;
  auto events_in = [&] {
    int k = 0;
    for (std::size_t at = 0; (at = stream.find("</event>", at)) != std::string::npos; ++at) ++k;
    return k;
  };
  for (int i = 0; i < 100 && events_in() < 3; ++i) {
    pollfd p{c, POLLIN, 20};
    if (::poll(&p, 1, 20) > 0) {
      char b[8192];
      const ssize_t n = ::recv(c, b, sizeof b, 0);
      if (n > 0) stream.append(b, static_cast<std::size_t>(n));
    }
  }
  ::close(c);
  ::close(srv);
  int events = 0;
  for (std::size_t at = 0; (at = stream.find("<?xml", at)) != std::string::npos; ++events) {
    const std::size_t end = stream.find("</event>", at);
    ASSERT_NE(end, std::string::npos) << stream;
    const auto ev = parse_event(stream.substr(at, end + 8 - at));
    EXPECT_EQ(ev->at("uid"), "HIPS-tcp1");
    EXPECT_NEAR(std::stod(ev->child("point")->at("ce")), kMinCeM, 1e-9);  // sigma 0: the floor
    at = end;
  }
  EXPECT_EQ(events, 3);
}

// A TAK server that accepts and never reads, then goes away: sends never block nor allocate,
// a half-sent event is never interleaved, and the sender reconnects after the back-off.
TEST(ExportCotFromTheUnit, TcpNeverBlocksAndReconnects) {
  const int srv = tcp_listener();
  ASSERT_GE(srv, 0);
  CotOutput out;
  std::string err;
  ASSERT_TRUE(out.open(tcp_settings(srv), "tcp2", 1.0, &err)) << err;
  CotFix fix;
  fix.time_unix_us = 1'800'000'000'000'000;
  fix.sigma_m = 2.0;
  int64_t now = 0;
  const long before = hips::test::heap_allocations();
  int sent = 0, blocked = 0;
  for (int i = 0; i < 20000; ++i, now += 1000) {  // far more than the socket buffers hold
    const SendStatus st = out.send(fix, now);
    sent += st == SendStatus::kSent;
    blocked += st == SendStatus::kWouldBlock;
  }
  EXPECT_EQ(hips::test::heap_allocations() - before, 0) << "send allocated";
  EXPECT_GT(sent, 0);
  EXPECT_GT(blocked, 0) << "the buffers never filled: the test proves nothing";
  std::printf("[ cot ] tcp: %d sent, %d dropped while the server did not read\n", sent, blocked);
  // The server reads what is there: only whole events, then it closes.
  const int c = ::accept(srv, nullptr, nullptr);
  ASSERT_GE(c, 0);
  ::shutdown(c, SHUT_RDWR);
  ::close(c);
  int errors = 0;
  for (int i = 0; i < 200 && errors == 0; ++i, now += 1000) {
    errors += out.send(fix, now) == SendStatus::kError;
    ::usleep(1000);
  }
  EXPECT_EQ(errors, 1) << "the lost connection is reported once, then waits for the back-off";
  EXPECT_EQ(out.send(fix, now), SendStatus::kError) << "within the back-off: no new connection";
  now += 1'000'000;  // after the first back-off
  int after = 0;
  for (int i = 0; i < 200 && after == 0; ++i) {
    after += out.send(fix, now) == SendStatus::kSent;
    ::usleep(1000);
  }
  EXPECT_EQ(after, 1) << "reconnected and sent";
  const int c2 = ::accept(srv, nullptr, nullptr);
  ASSERT_GE(c2, 0);
  std::string got;
  for (int i = 0; i < 100 && got.find("</event>") == std::string::npos; ++i) {
    pollfd p{c2, POLLIN, 0};
    if (::poll(&p, 1, 20) > 0) {
      char b[8192];
      const ssize_t n = ::recv(c2, b, sizeof b, 0);
      if (n > 0) got.append(b, static_cast<std::size_t>(n));
    }
  }
  EXPECT_EQ(got.rfind("<?xml", 0), 0u) << "a new connection starts with a whole event";
  EXPECT_NE(got.find("ce=\"2.00\""), std::string::npos) << got;
  ::close(c2);
  ::close(srv);
}

// The listener test: `hips run --simulate` of the bundled walk with a CoT output to loopback,
// its own events read back and checked against its pose sentences of the same run.
struct UnitRun {
  std::vector<std::string> cot, poses;
  int64_t wall_before_us = 0, wall_after_us = 0;
  int rc = -1;
};

int64_t wall_us() {
  return std::chrono::duration_cast<std::chrono::microseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

UnitRun run_unit_with_cot() {
  UnitRun r;
  Receiver cot_rx, pose_rx;
  const std::string dir = test::fresh_dir("cot_unit");
  const std::string cfg = dir + "/unit.toml";
  std::ofstream(cfg)
      << "[walker]\nstep_k = 0.43944\n"
      << "[site]\ntags = \"" << HIPS_SOURCE_DIR << "/data/bundled/tags.csv\"\n"
      << "declination_deg = 0.0\n"
      << "[device]\nunit_id = \"ff7\"\nlog_dir = \"" << dir << "/log\"\n"
      << "realtime = false\nresume = false\n"
      << "[imu]\nodr_hz = 104\n"
      << "[output]\npose_rate_hz = 1.0\nserial = \"\"\n"
      << "udp = \"127.0.0.1:" << pose_rx.port() << "\"\n"
      << "cot = \"127.0.0.1:" << cot_rx.port() << "\"\n"
      << "cot_callsign = \"Engine 7\"\ncot_team = \"Red\"\ncot_role = \"Team Lead\"\n"
      << "cot_origin = [48.8583, 2.2945, 35.0]\n";
  const std::string cmd = std::string(HIPS_BINARY_DIR) + "/firmware/cli/hips run --config " + cfg +
                          " --simulate " + HIPS_SOURCE_DIR + "/data/bundled/recording.csv" +
                          " --sim-speed 0 2> " + dir + "/stderr.txt";
  std::atomic<bool> done{false};
  r.wall_before_us = wall_us();
  std::thread unit([&] {
    r.rc = std::system(cmd.c_str());
    done = true;
  });
  // Drain both sockets while the unit runs (a burst at --sim-speed 0 must not overflow them).
  for (int quiet = 0; quiet < 10;) {
    bool any = false;
    for (std::string d; !(d = cot_rx.recv(0)).empty(); any = true) r.cot.push_back(d);
    for (std::string d; !(d = pose_rx.recv(0)).empty(); any = true)
      if (d.rfind("$PHIPS,", 0) == 0) r.poses.push_back(d);
    if (!any) ::usleep(20000);
    quiet = done && !any ? quiet + 1 : 0;
  }
  unit.join();
  r.wall_after_us = wall_us();
  return r;
}

TEST(ExportCotFromTheUnit, ListenerReadsTheUnitsOwnEvents) {
  const std::string hips = std::string(HIPS_BINARY_DIR) + "/firmware/cli/hips";
  struct stat st {};
  ASSERT_EQ(::stat(hips.c_str(), &st), 0) << hips << ": build the `hips` target first";
  const UnitRun r = run_unit_with_cot();
  ASSERT_EQ(r.rc, 0);
  ASSERT_GE(r.poses.size(), 150u);  // a 191 s walk at 1 Hz
  ASSERT_EQ(r.cot.size(), r.poses.size()) << "one CoT event per pose sentence";
  const EnuFrame site(Geodetic{48.8583, 2.2945, 35.0});
  bool corrected = false;
  for (std::size_t i = 0; i < r.cot.size(); ++i) {
    SCOPED_TRACE("event " + std::to_string(i));
    const auto ev = parse_event(r.cot[i]);
    ASSERT_TRUE(ev->has_child("point"));
    EXPECT_EQ(ev->at("uid"), "HIPS-ff7");
    EXPECT_EQ(ev->at("type"), "a-f-G-U-C");
    // Inertial until a tag corrects the walk, fused from then on.
    const std::string how = ev->at("how");
    if (i == 0 || !corrected)
      EXPECT_TRUE(how == "m-n" || (i > 0 && how == "m-f")) << how;
    else
      EXPECT_EQ(how, "m-f");
    corrected = corrected || how == "m-f";
    int64_t t = 0, start = 0, stale = 0;
    ASSERT_TRUE(parse_iso8601_utc(ev->at("time"), t));
    ASSERT_TRUE(parse_iso8601_utc(ev->at("start"), start));
    ASSERT_TRUE(parse_iso8601_utc(ev->at("stale"), stale));
    EXPECT_EQ(start, t);
    EXPECT_GE(t, r.wall_before_us / 1000 * 1000);
    EXPECT_LE(t, r.wall_after_us);
    EXPECT_EQ(stale - t, 10'000'000) << "1 Hz: 5 missed events, at least 10 s";
    // The same pose as the sentence sent with it: position, and ce at least its 1-sigma.
    std::vector<std::string> f;
    std::string body = r.poses[i].substr(0, r.poses[i].find('*'));
    for (std::size_t a = 0, b; (b = body.find(',', a)), true; a = b + 1) {
      f.push_back(body.substr(a, b == std::string::npos ? std::string::npos : b - a));
      if (b == std::string::npos) break;
    }
    ASSERT_EQ(f.size(), 10u) << r.poses[i];
    const Geodetic g = site.to_geodetic(Vec3(std::stod(f[3]), std::stod(f[4]), 0.0));
    const test::XNode* pt = ev->child("point");
    EXPECT_NEAR(std::stod(pt->at("lat")), g.lat_deg, 2e-7);
    EXPECT_NEAR(std::stod(pt->at("lon")), g.lon_deg, 2e-7);
    const double ce = std::stod(pt->at("ce")), sigma = std::stod(f[6]);
    EXPECT_GE(ce + 0.005, sigma) << "the sentence's sigma is rounded to 0.01 m";
    EXPECT_GE(ce, kMinCeM);
    EXPECT_LE(ce, std::max(sigma, kMinCeM) + 0.016);
    ASSERT_TRUE(ev->has_child("detail"));
    const test::XNode* det = ev->child("detail");
    EXPECT_EQ(det->child("contact")->at("callsign"), "Engine 7");
    ASSERT_TRUE(det->has_child("__group"));
    EXPECT_EQ(det->child("__group")->at("name"), "Red");
    EXPECT_EQ(det->child("__group")->at("role"), "Team Lead");
  }
  EXPECT_TRUE(corrected) << "the bundled walk passes tags: later events are RFID-fused";
}

}  // namespace
}  // namespace hips::exports
