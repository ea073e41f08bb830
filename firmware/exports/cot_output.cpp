#include "firmware/exports/cot_output.hpp"

#include <netdb.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>

namespace hips::exports {
namespace {

constexpr const char* kTeams[] = {"White",  "Yellow", "Orange",     "Magenta", "Red",
                                  "Maroon", "Purple", "Dark Blue",  "Blue",    "Cyan",
                                  "Teal",   "Green",  "Dark Green", "Brown"};
constexpr const char* kRoles[] = {"Team Member", "Team Lead",        "HQ",  "Sniper",
                                  "Medic",       "Forward Observer", "RTO", "K9"};
constexpr int64_t kMaxBackoffUs = 30'000'000;

template <std::size_t N>
bool one_of(const std::string& v, const char* const (&list)[N]) {
  return std::any_of(std::begin(list), std::end(list), [&](const char* s) { return v == s; });
}

bool split_target(const std::string& target, bool& tcp, std::string& host, uint16_t& port,
                  std::string* err) {
  std::string rest = target;
  tcp = false;
  if (rest.rfind("tcp://", 0) == 0) {
    tcp = true;
    rest = rest.substr(6);
  } else if (rest.rfind("udp://", 0) == 0) {
    rest = rest.substr(6);
  }
  std::string why;
  if (!parse_host_port(rest, host, port, why)) {
    if (err) *err = "output.cot: " + why + " (udp://HOST:PORT, tcp://HOST:PORT or HOST:PORT)";
    return false;
  }
  return true;
}

}  // namespace

bool is_tak_team(const std::string& team) { return one_of(team, kTeams); }
bool is_tak_role(const std::string& role) { return one_of(role, kRoles); }

bool check_cot_settings(const CotOutputSettings& s, std::string* why) {
  auto fail = [&](const std::string& w) {
    if (why) *why = w;
    return false;
  };
  if (s.target.empty()) return true;
  bool tcp = false;
  std::string host;
  uint16_t port = 0;
  if (!split_target(s.target, tcp, host, port, why)) return false;
  if (!std::isfinite(s.origin.lat_deg) || !std::isfinite(s.origin.lon_deg))
    return fail(
        "output.cot_origin: needed with output.cot (the WGS-84 lat, lon of the site "
        "frame's origin)");
  if (std::fabs(s.origin.lat_deg) > 90.0 || std::fabs(s.origin.lon_deg) > 180.0)
    return fail("output.cot_origin: latitude must be in [-90, 90], longitude in [-180, 180]");
  if (!is_tak_team(s.team))
    return fail("output.cot_team: '" + s.team +
                "' is not a TAK team colour (White, Yellow, "
                "Orange, Magenta, Red, Maroon, Purple, Dark Blue, Blue, Cyan, Teal, Green, Dark "
                "Green, Brown)");
  if (!is_tak_role(s.role))
    return fail("output.cot_role: '" + s.role +
                "' is not a TAK role (Team Member, Team Lead, HQ, "
                "Sniper, Medic, Forward Observer, RTO, K9)");
  return true;
}

CotTcpSender::~CotTcpSender() {
  if (fd_ >= 0) ::close(fd_);
}

bool CotTcpSender::open(const std::string& host, uint16_t port, std::string& error) {
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  addrinfo* res = nullptr;
  const int gai = ::getaddrinfo(host.c_str(), std::to_string(port).c_str(), &hints, &res);
  if (gai != 0 || res == nullptr) {
    error = "cannot resolve '" + host + "': " + ::gai_strerror(gai);
    return false;
  }
  std::memcpy(&addr_, res->ai_addr, res->ai_addrlen);
  addr_len_ = res->ai_addrlen;
  family_ = res->ai_family;
  ::freeaddrinfo(res);
  next_connect_us_ = 0;
  return true;
}

void CotTcpSender::connect_now(int64_t mono_now_us) {
  if (mono_now_us < next_connect_us_) return;
  fd_ = ::socket(family_, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd_ >= 0 && ::connect(fd_, reinterpret_cast<const sockaddr*>(&addr_), addr_len_) == 0) {
    connected_ = true;
    backoff_us_ = 1'000'000;
    return;
  }
  if (fd_ >= 0 && errno == EINPROGRESS) return;  // connection_state() picks it up later
  counters_.last_errno = errno;
  drop_connection(mono_now_us);
}

CotTcpSender::Connection CotTcpSender::connection_state() {
  if (connected_) return Connection::kUp;
  pollfd pfd{fd_, POLLOUT, 0};
  if (::poll(&pfd, 1, 0) <= 0) return Connection::kPending;
  int so_error = 0;
  socklen_t len = sizeof so_error;
  if (::getsockopt(fd_, SOL_SOCKET, SO_ERROR, &so_error, &len) != 0) so_error = errno;
  if (so_error != 0) {
    counters_.last_errno = so_error;
    return Connection::kFailed;
  }
  connected_ = true;
  backoff_us_ = 1'000'000;
  return Connection::kUp;
}

void CotTcpSender::drop_connection(int64_t mono_now_us) {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  if (connected_) ++reconnects_;
  connected_ = false;
  pending_off_ = pending_len_ = 0;
  next_connect_us_ = mono_now_us + backoff_us_;
  backoff_us_ = std::min(backoff_us_ * 2, kMaxBackoffUs);
}

bool CotTcpSender::flush_pending() {
  while (pending_off_ < pending_len_) {
    const ssize_t n = ::send(fd_, pending_.data() + pending_off_, pending_len_ - pending_off_,
                             MSG_DONTWAIT | MSG_NOSIGNAL);
    if (n < 0) {
      if (errno == EAGAIN || errno == EWOULDBLOCK) return true;  // later
      counters_.last_errno = errno;
      return false;
    }
    pending_off_ += static_cast<std::size_t>(n);
  }
  pending_off_ = pending_len_ = 0;
  return true;
}

SendStatus CotTcpSender::send(const char* data, std::size_t len, int64_t mono_now_us) {
  if (addr_len_ == 0) return SendStatus::kNotOpen;
  if (len > pending_.size()) {
    ++counters_.too_large;
    return SendStatus::kTooLarge;
  }
  if (fd_ < 0) connect_now(mono_now_us);
  const Connection c = fd_ < 0 ? Connection::kFailed : connection_state();
  if (c == Connection::kPending) {
    ++counters_.would_block;  // still connecting: this event is dropped
    return SendStatus::kWouldBlock;
  }
  if (c == Connection::kFailed || !flush_pending()) {
    if (fd_ >= 0) drop_connection(mono_now_us);
    ++counters_.errors;  // not reachable now: retried after the back-off
    return SendStatus::kError;
  }
  if (pending_len_ > 0) {  // the previous event is still half sent: never interleave
    ++counters_.would_block;
    return SendStatus::kWouldBlock;
  }
  std::memcpy(pending_.data(), data, len);
  pending_len_ = len;
  if (!flush_pending()) {
    drop_connection(mono_now_us);
    ++counters_.errors;
    return SendStatus::kError;
  }
  ++counters_.sent;
  return SendStatus::kSent;
}

bool CotOutput::open(const CotOutputSettings& s, const std::string& unit_id, double pose_rate_hz,
                     std::string* err) {
  if (!check_cot_settings(s, err)) return false;
  std::string host;
  uint16_t port = 0;
  if (!split_target(s.target, tcp_, host, port, err)) return false;
  id_ = CotIdentity{};
  id_.uid = s.uid.empty() ? "HIPS-" + unit_id : s.uid;
  id_.callsign = s.callsign.empty() ? unit_id : s.callsign;
  id_.type = s.type;
  id_.team = s.team;
  id_.role = s.role;
  id_.stale_us = cot_stale_us(pose_rate_hz);
  frame_.emplace(s.origin);
  std::string why;
  bool ok = false;
  if (tcp_) {
    ok = tcp_sender_.open(host, port, why);
  } else {
    UdpTarget t;
    t.host = host;
    t.port = port;
    t.multicast_ttl = s.multicast_ttl;
    t.max_rate_hz = 0.0;  // the loop sends at pose_rate_hz
    ok = udp_.open(t, why);
  }
  if (!ok && err) *err = "output.cot '" + s.target + "': " + why;
  return ok;
}

SendStatus CotOutput::send(const CotFix& fix, int64_t mono_now_us) {
  if (!frame_) return SendStatus::kNotOpen;
  const Geodetic g = frame_->to_geodetic(Vec3(fix.x, fix.y, 0.0));
  CotPose pose;
  pose.time_unix_us = fix.time_unix_us;
  pose.lat_deg = g.lat_deg;
  pose.lon_deg = g.lon_deg;
  const double ce = std::max(std::isfinite(fix.sigma_m) ? fix.sigma_m : 0.0, kMinCeM);
  pose.cov_en = Mat2::Identity() * (ce * ce);
  pose.heading_deg = fix.heading_deg;
  pose.speed_mps = fix.speed_mps;
  pose.rfid_corrected = fix.rfid_corrected;
  const std::size_t len = format_cot_event(id_, pose, buf_.data(), buf_.size());
  if (len == 0) return SendStatus::kTooLarge;
  return tcp_ ? tcp_sender_.send(buf_.data(), len, mono_now_us)
              : udp_.send(buf_.data(), len, mono_now_us);
}

}  // namespace hips::exports
