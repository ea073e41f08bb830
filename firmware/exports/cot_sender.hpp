// UDP sender of CoT events: the incident-command live feed.
//
// One datagram per event, the XML as payload (the TAK "protocol version 0" mesh convention).
// The default destination is TAK's situational-awareness multicast group 239.2.3.1:6969. The
// socket is non-blocking and every send uses MSG_DONTWAIT: a full socket buffer drops the event
// (counted), it never stalls the caller. After open() nothing allocates: the event is formatted
// into a buffer owned by the sender. Sends closer together than 1/max_rate_hz are refused
// (kRateLimited, counted) so a burst of track rows cannot flood a radio link.
#pragma once

#include <netinet/in.h>
#include <sys/socket.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>

#include "firmware/exports/cot.hpp"

namespace hips::exports {

struct UdpTarget {
  std::string host = "239.2.3.1";  ///< numeric address or name (resolved once, in open())
  uint16_t port = 6969;
  int multicast_ttl = 1;     ///< hops for a multicast group; 1 keeps it on the local net
  double max_rate_hz = 1.0;  ///< <= 0: no rate limit
};

/// Parses "HOST:PORT" or "[V6ADDR]:PORT".
bool parse_host_port(const std::string& text, std::string& host, uint16_t& port,
                     std::string& error);

enum class SendStatus : uint8_t { kSent, kRateLimited, kWouldBlock, kError, kNotOpen, kTooLarge };
const char* to_string(SendStatus s);

struct SenderCounters {
  long sent = 0;
  long rate_limited = 0;
  long would_block = 0;  ///< dropped: the socket buffer was full
  long errors = 0;       ///< sendto failed for another reason (last_errno says which)
  long too_large = 0;    ///< the event did not fit the buffer
  int last_errno = 0;
};

class CotUdpSender {
 public:
  static constexpr std::size_t kMaxDatagram = 4096;

  CotUdpSender() = default;
  ~CotUdpSender();
  CotUdpSender(const CotUdpSender&) = delete;
  CotUdpSender& operator=(const CotUdpSender&) = delete;

  /// Resolves the target and opens the socket. False (error says why) on failure.
  bool open(const UdpTarget& target, std::string& error);
  void close();
  bool is_open() const { return fd_ >= 0; }

  /// Sends `len` bytes as one datagram; `mono_now_us` is the caller's monotonic clock, used
  /// only for the rate limit.
  SendStatus send(const char* data, std::size_t len, int64_t mono_now_us);
  /// Formats the pose into the sender's own buffer and sends it.
  SendStatus send_pose(const CotIdentity& id, const CotPose& pose, int64_t mono_now_us);

  const SenderCounters& counters() const { return counters_; }
  /// The last formatted event (for logging), NUL-terminated.
  const char* last_event() const { return buf_.data(); }

 private:
  int fd_ = -1;
  sockaddr_storage addr_{};
  socklen_t addr_len_ = 0;
  int64_t min_interval_us_ = 0;
  int64_t last_sent_us_ = 0;
  bool have_sent_ = false;
  SenderCounters counters_;
  std::array<char, kMaxDatagram> buf_{};
};

}  // namespace hips::exports
