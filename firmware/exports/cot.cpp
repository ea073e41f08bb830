#include "firmware/exports/cot.hpp"

#include <algorithm>
#include <cmath>
#include <string_view>

#include "base/checked_int.hpp"
#include "base/text_writer.hpp"
#include "firmware/exports/geodetic.hpp"
#include "firmware/exports/iso_time.hpp"
#include "firmware/exports/uncertainty.hpp"

namespace hips::exports {
namespace {

/// XML text into the bounded writer (base/text_writer.hpp): escaped, control bytes dropped.
void put_escaped(base::TextWriter& w, std::string_view s) {
  for (const char c : s) {
    switch (c) {
      case '&': w.put("&amp;"); break;
      case '<': w.put("&lt;"); break;
      case '>': w.put("&gt;"); break;
      case '"': w.put("&quot;"); break;
      case '\'': w.put("&apos;"); break;
      default:
        if (static_cast<unsigned char>(c) >= 0x20) w.put(c);  // control bytes dropped
    }
  }
}

void put_time(base::TextWriter& w, int64_t unix_us) {
  char t[48];
  const std::size_t n = format_iso8601_utc(unix_us, 3, t, sizeof t);
  if (n == 0)
    w.fail();
  else
    w.put(std::string_view(t, n));
}

}  // namespace

int64_t cot_stale_us(double rate_hz) {
  const int64_t interval_us = rate_hz > 0.0 ? static_cast<int64_t>(std::llround(1e6 / rate_hz)) : 0;
  return std::max<int64_t>(kMinStaleUs, kStaleEvents * interval_us);
}

const char* cot_how(const CotIdentity& id, const CotPose& pose) {
  if (!id.how.empty()) return id.how.c_str();
  return pose.rfid_corrected ? "m-f" : "m-n";
}

std::size_t format_cot_event(const CotIdentity& id, const CotPose& pose, char* buf,
                             std::size_t cap) {
  base::TextWriter w(buf, cap);
  w.put("<?xml version=\"1.0\" encoding=\"UTF-8\" standalone=\"yes\"?>\n");
  w.put("<event version=\"2.0\" uid=\"");
  put_escaped(w, id.uid);
  w.put("\" type=\"");
  put_escaped(w, id.type);
  w.put("\" how=\"");
  put_escaped(w, cot_how(id, pose));
  w.put("\" time=\"");
  put_time(w, pose.time_unix_us);
  w.put("\" start=\"");
  put_time(w, pose.time_unix_us);
  w.put("\" stale=\"");
  put_time(w, base::saturating_add(pose.time_unix_us, id.stale_us));
  // Rounded up to the 0.01 m printed: a printed ce is never below the 1-sigma it stands for.
  const double ce = std::ceil(circular_sigma(pose.cov_en) * 100.0 - 1e-9) / 100.0;
  w.put("\"><point lat=\"").fixed(pose.lat_deg, 7).put("\" lon=\"").fixed(pose.lon_deg, 7);
  w.put("\" hae=\"").fixed(std::isfinite(pose.hae_m) ? pose.hae_m : kCotUnknown, 2);
  w.put("\" ce=\"").fixed(std::isfinite(ce) ? ce : kCotUnknown, 2);
  w.put("\" le=\"").fixed(kCotUnknown, 1).put("\"/>");
  w.put("<detail><contact callsign=\"");
  put_escaped(w, id.callsign.empty() ? id.uid : id.callsign);
  w.put("\"/>");
  if (!id.team.empty()) {
    w.put("<__group name=\"");
    put_escaped(w, id.team);
    w.put("\" role=\"");
    put_escaped(w, id.role);
    w.put("\"/>");
  }
  if (std::isfinite(pose.heading_deg)) {
    double course = compass_course_deg(pose.heading_deg);
    if (course >= 359.995) course = 0.0;  // would print as "360.00" at 2 decimals
    // The track schema requires both attributes; an unknown speed is sent as 0.
    const double speed = std::isfinite(pose.speed_mps) ? pose.speed_mps : 0.0;
    w.put("<track course=\"").fixed(course, 2).put("\" speed=\"").fixed(speed, 2).put("\"/>");
  }
  w.put("</detail></event>");
  return w.ok() ? w.size() : 0;
}

}  // namespace hips::exports
