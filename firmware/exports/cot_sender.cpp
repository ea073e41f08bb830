#include "firmware/exports/cot_sender.hpp"

#include "base/parse.hpp"

#include <arpa/inet.h>
#include <netdb.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <system_error>

namespace hips::exports {

bool parse_host_port(const std::string& text, std::string& host, uint16_t& port,
                     std::string& error) {
  return base::parse_host_port(text, host, port, &error);  // one parser, the port range-checked
}

const char* to_string(SendStatus s) {
  switch (s) {
    case SendStatus::kSent: return "sent";
    case SendStatus::kRateLimited: return "rate-limited";
    case SendStatus::kWouldBlock: return "would-block";
    case SendStatus::kError: return "error";
    case SendStatus::kNotOpen: return "not-open";
    case SendStatus::kTooLarge: return "too-large";
  }
  return "?";
}

CotUdpSender::~CotUdpSender() { close(); }

void CotUdpSender::close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

bool CotUdpSender::open(const UdpTarget& target, std::string& error) {
  close();
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_DGRAM;
  hints.ai_protocol = IPPROTO_UDP;
  addrinfo* res = nullptr;
  const std::string port = std::to_string(target.port);
  const int gai = getaddrinfo(target.host.c_str(), port.c_str(), &hints, &res);
  if (gai != 0 || res == nullptr) {
    error = "cannot resolve '" + target.host + "': " + gai_strerror(gai);
    return false;
  }
  std::memcpy(&addr_, res->ai_addr, res->ai_addrlen);
  addr_len_ = res->ai_addrlen;
  const int family = res->ai_family;
  freeaddrinfo(res);

  fd_ = ::socket(family, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, IPPROTO_UDP);
  if (fd_ < 0) {
    error = std::string("socket: ") + std::strerror(errno);
    return false;
  }
  const int ttl = target.multicast_ttl;
  if (family == AF_INET) {
    const int on = 1;  // lets a broadcast address (255.255.255.255, x.y.z.255) work too
    (void)setsockopt(fd_, SOL_SOCKET, SO_BROADCAST, &on, sizeof on);
    sockaddr_in sin{};
    std::memcpy(&sin, &addr_, sizeof sin);
    if (IN_MULTICAST(ntohl(sin.sin_addr.s_addr))) {
      const unsigned char t = static_cast<unsigned char>(ttl < 0 ? 1 : (ttl > 255 ? 255 : ttl));
      const unsigned char loop = 1;  // a TAK client on this same host should see us too
      if (setsockopt(fd_, IPPROTO_IP, IP_MULTICAST_TTL, &t, sizeof t) != 0 ||
          setsockopt(fd_, IPPROTO_IP, IP_MULTICAST_LOOP, &loop, sizeof loop) != 0) {
        error = std::string("multicast options: ") + std::strerror(errno);
        close();
        return false;
      }
    }
  } else if (family == AF_INET6) {
    sockaddr_in6 sin6{};
    std::memcpy(&sin6, &addr_, sizeof sin6);
    if (IN6_IS_ADDR_MULTICAST(&sin6.sin6_addr)) {
      const int hops = ttl;
      if (setsockopt(fd_, IPPROTO_IPV6, IPV6_MULTICAST_HOPS, &hops, sizeof hops) != 0) {
        error = std::string("multicast options: ") + std::strerror(errno);
        close();
        return false;
      }
    }
  }
  min_interval_us_ =
      target.max_rate_hz > 0.0 ? static_cast<int64_t>(std::llround(1e6 / target.max_rate_hz)) : 0;
  have_sent_ = false;
  counters_ = SenderCounters{};
  return true;
}

SendStatus CotUdpSender::send(const char* data, std::size_t len, int64_t mono_now_us) {
  if (fd_ < 0) return SendStatus::kNotOpen;
  if (have_sent_ && mono_now_us - last_sent_us_ < min_interval_us_) {
    ++counters_.rate_limited;
    return SendStatus::kRateLimited;
  }
  const ssize_t n = ::sendto(fd_, data, len, MSG_DONTWAIT | MSG_NOSIGNAL,
                             reinterpret_cast<const sockaddr*>(&addr_), addr_len_);
  if (n < 0) {
    counters_.last_errno = errno;
    if (errno == EAGAIN || errno == EWOULDBLOCK || errno == ENOBUFS) {
      ++counters_.would_block;
      return SendStatus::kWouldBlock;
    }
    ++counters_.errors;
    return SendStatus::kError;
  }
  // Counted as sent and rate-limited from here even if the kernel later drops it: UDP has no
  // delivery report, and a receiver never waits for more than one datagram per interval.
  last_sent_us_ = mono_now_us;
  have_sent_ = true;
  ++counters_.sent;
  return SendStatus::kSent;
}

SendStatus CotUdpSender::send_pose(const CotIdentity& id, const CotPose& pose,
                                   int64_t mono_now_us) {
  if (fd_ < 0) return SendStatus::kNotOpen;
  if (have_sent_ && mono_now_us - last_sent_us_ < min_interval_us_) {
    ++counters_.rate_limited;  // checked before formatting: a refused event costs nothing
    return SendStatus::kRateLimited;
  }
  const std::size_t len = format_cot_event(id, pose, buf_.data(), buf_.size());
  if (len == 0) {
    ++counters_.too_large;
    return SendStatus::kTooLarge;
  }
  return send(buf_.data(), len, mono_now_us);
}

}  // namespace hips::exports
