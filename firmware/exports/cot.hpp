// Cursor-on-Target (CoT 2.0) event XML for one pose of the wearer.
//
// Field choices (see docs/outputs.md for the sources):
// - type: "a-f-G-U-C" by default (atom, friendly, ground, unit, combat: what TAK clients use
//   for a team member's own position); configurable.
// - how: the CoT "how" codes are machine "m-g" GPS, "m-n" INS, "m-f" fused, ... TAK weights
//   and displays positions by it. Our estimate is pedestrian dead reckoning from an IMU (an
//   inertial solution: "m-n") until a tag has corrected it, and a fusion of inertial and RFID
//   fixes after that ("m-f"). "m-g" would claim GPS quality indoors, which is false.
//   An explicit `how` in CotIdentity overrides this.
// - point/@ce: the circular 1-sigma error of the 2x2 covariance (uncertainty.hpp), rounded up
//   to the printed 0.01 m so that it never claims better; le and hae: the unit estimates no
//   vertical error, so le = 9999999 (CoT's "unknown").
// - detail/__group: the wearer's team colour and role, when a team is set (TAK's extension).
// - detail/track: course = compass bearing of the heading (90 - heading, [0, 360)), speed m/s.
// - time = start = the send time (UTC); stale = time + stale_us.
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>

#include "firmware/estimation/types.hpp"

namespace hips::exports {

inline constexpr double kCotUnknown = 9999999.0;  ///< CoT convention for an unknown ce/le/hae

struct CotIdentity {
  std::string uid = "HIPS-1";
  std::string type = "a-f-G-U-C";
  std::string callsign;  ///< empty: the uid
  std::string how;       ///< empty: automatic ("m-n", or "m-f" once RFID-corrected)
  std::string team;      ///< <__group name=...>: a TAK team colour; empty: no __group
  std::string role;      ///< <__group role=...>: e.g. "Team Member"
  int64_t stale_us = 10'000'000;
};

struct CotPose {
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  int64_t time_unix_us = 0;  ///< UTC, microseconds since the epoch
  double lat_deg = 0.0;
  double lon_deg = 0.0;
  double hae_m = kNaN;                 ///< height above the WGS-84 ellipsoid; NaN: unknown
  Mat2 cov_en = Mat2::Constant(kNaN);  ///< position covariance, m^2, east/north; NaN: unknown
  double heading_deg = kNaN;           ///< CCW from east; NaN: no <track>
  double speed_mps = kNaN;      ///< m/s; NaN: unknown (sent as 0, the track schema needs one)
  bool rfid_corrected = false;  ///< a tag has corrected the estimate at least once
};

/// The stale time of events sent at rate_hz: after kStaleEvents missed events, never sooner than
/// kMinStaleUs (a TAK map greys a marker out at stale; a firefighter who paused must not vanish).
inline constexpr int kStaleEvents = 5;
inline constexpr int64_t kMinStaleUs = 10'000'000;
int64_t cot_stale_us(double rate_hz);

/// The `how` that will be sent for this pose.
const char* cot_how(const CotIdentity& id, const CotPose& pose);

/// Writes one complete event (XML declaration included) into buf, NUL-terminated. Returns its
/// length, or 0 when it does not fit in `cap`. No heap allocation (base::TextWriter into buf).
std::size_t format_cot_event(const CotIdentity& id, const CotPose& pose, char* buf,
                             std::size_t cap);

}  // namespace hips::exports
