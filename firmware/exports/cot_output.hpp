// The unit's own Cursor-on-Target feed ([output] cot*, docs/outputs.md "CoT from the unit"):
// one event per pose, straight from `hips run`, no laptop bridge.
//
// - Target: "HOST:PORT" or "udp://HOST:PORT" (one datagram per event: the SA multicast group
//   239.2.3.1:6969 by default, a unicast or broadcast address, IPv4 or [IPv6]) or
//   "tcp://HOST:PORT" (a TAK server's plain TCP input, e.g. port 8087: events back to back on
//   one stream). Names are resolved once, at open().
// - Identity: uid (default "HIPS-<unit id>"), callsign (default the unit id), type, and the team
//   and role of the <__group> element TAK clients colour and label a team member by.
// - ce: the pose's 1-sigma, sqrt((var_x + var_y) / 2), which is never below the circular
//   1-sigma of the same covariance (uncertainty.hpp), and never below kMinCeM.
// - stale: cot_stale_us(pose rate) after time, as `hips cot-send` (cot.hpp).
// Sending never blocks and allocates nothing after open(): UDP with MSG_DONTWAIT; TCP on a
// non-blocking socket whose unsent tail waits in a fixed buffer (a new event is dropped and
// counted while one is still half sent); a lost TCP connection is re-made with back-off.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>

#include "firmware/exports/cot.hpp"
#include "firmware/exports/cot_sender.hpp"
#include "firmware/exports/geodetic.hpp"

namespace hips::exports {

inline constexpr double kMinCeM = 0.5;  ///< smallest ce sent (the wearer's own size)

/// Team colours and roles TAK (ATAK, WinTAK, iTAK) knows for <__group name= role=>.
bool is_tak_team(const std::string& team);
bool is_tak_role(const std::string& role);

struct CotOutputSettings {
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  std::string target;    ///< "" = off; see above
  std::string uid;       ///< "" = "HIPS-<unit id>"
  std::string callsign;  ///< "" = the unit id
  std::string type = "a-f-G-U-C";
  std::string team = "Cyan";
  std::string role = "Team Member";
  Geodetic origin{kNaN, kNaN, 0.0};  ///< WGS-84 position of the site's local frame origin
  int multicast_ttl = 1;
};

/// Checks the settings once the configuration is read: false with *why naming the key.
bool check_cot_settings(const CotOutputSettings& s, std::string* why);

/// One event as the unit sends it: time = start = time_unix_us, stale from the send interval.
struct CotFix {
  int64_t time_unix_us = 0;
  double x = 0.0, y = 0.0;   ///< m, site frame (ENU about the origin)
  double heading_deg = 0.0;  ///< CCW from east
  double sigma_m = 0.0;      ///< the estimate's 1-sigma horizontal uncertainty
  double speed_mps = std::numeric_limits<double>::quiet_NaN();
  bool rfid_corrected = false;
};

/// TCP stream of CoT events (a TAK server's plain input). See the header comment.
class CotTcpSender {
 public:
  static constexpr std::size_t kMaxEvent = CotUdpSender::kMaxDatagram;
  CotTcpSender() = default;
  ~CotTcpSender();
  CotTcpSender(const CotTcpSender&) = delete;
  CotTcpSender& operator=(const CotTcpSender&) = delete;

  /// Resolves host:port (once) and starts connecting. False with error when the name does not
  /// resolve; an unreachable server is not an error here (send() retries).
  bool open(const std::string& host, uint16_t port, std::string& error);
  SendStatus send(const char* data, std::size_t len, int64_t mono_now_us);
  bool connected() const { return connected_; }
  const SenderCounters& counters() const { return counters_; }
  long reconnects() const { return reconnects_; }

 private:
  enum class Connection : uint8_t { kUp, kPending, kFailed };
  void connect_now(int64_t mono_now_us);
  Connection connection_state();
  bool flush_pending();
  void drop_connection(int64_t mono_now_us);

  int fd_ = -1;
  bool connected_ = false;
  sockaddr_storage addr_{};
  socklen_t addr_len_ = 0;
  int family_ = 0;
  int64_t next_connect_us_ = 0;
  int64_t backoff_us_ = 1'000'000;
  long reconnects_ = 0;
  std::array<char, kMaxEvent> pending_{};
  std::size_t pending_off_ = 0, pending_len_ = 0;
  SenderCounters counters_;
};

/// The CoT output of the unit: formats a fix and hands it to the UDP or TCP sender.
class CotOutput {
 public:
  /// unit_id fills the uid and callsign defaults; pose_rate_hz gives the stale time.
  bool open(const CotOutputSettings& s, const std::string& unit_id, double pose_rate_hz,
            std::string* err);
  SendStatus send(const CotFix& fix, int64_t mono_now_us);
  const CotIdentity& identity() const { return id_; }
  /// The last event formatted (NUL-terminated), for logs and tests.
  const char* last_event() const { return buf_.data(); }
  const SenderCounters& counters() const { return tcp_ ? tcp_sender_.counters() : udp_.counters(); }

 private:
  CotIdentity id_;
  std::optional<EnuFrame> frame_;  ///< the site frame about the configured origin
  bool tcp_ = false;
  CotUdpSender udp_;
  CotTcpSender tcp_sender_;
  std::array<char, CotUdpSender::kMaxDatagram> buf_{};
};

}  // namespace hips::exports
