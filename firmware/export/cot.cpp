#include "firmware/export/cot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <string_view>

#include "firmware/export/geodetic.hpp"
#include "firmware/export/iso_time.hpp"
#include "firmware/export/uncertainty.hpp"

namespace hips::exports {
namespace {

/// Appends into a fixed buffer; remembers overflow instead of growing.
class Buf {
 public:
  Buf(char* b, std::size_t cap) : b_(b), cap_(cap) {
    if (cap_ > 0) b_[0] = '\0';
  }
  __attribute__((format(printf, 2, 3))) void f(const char* fmt, ...) {
    if (over_) return;
    va_list ap;
    va_start(ap, fmt);
    const int n = std::vsnprintf(b_ + len_, cap_ - len_, fmt, ap);
    va_end(ap);
    if (n < 0 || static_cast<std::size_t>(n) >= cap_ - len_) {
      over_ = true;
      return;
    }
    len_ += static_cast<std::size_t>(n);
  }
  void esc(std::string_view s) {
    for (const char c : s) {
      switch (c) {
        case '&': put("&amp;"); break;
        case '<': put("&lt;"); break;
        case '>': put("&gt;"); break;
        case '"': put("&quot;"); break;
        case '\'': put("&apos;"); break;
        default:
          if (static_cast<unsigned char>(c) >= 0x20) put_char(c);  // control bytes dropped
      }
    }
  }
  void put(const char* s) {
    for (; *s; ++s) put_char(*s);
  }
  void put_char(char c) {
    if (over_ || len_ + 1 >= cap_) {
      over_ = true;
      return;
    }
    b_[len_++] = c;
    b_[len_] = '\0';
  }
  char* tail() { return b_ + len_; }
  std::size_t room() const { return cap_ - len_; }
  void advance(std::size_t n) { len_ += n; }
  std::size_t done() const { return over_ ? 0 : len_; }
  bool over() const { return over_; }
  void set_over() { over_ = true; }

 private:
  char* b_;
  std::size_t cap_;
  std::size_t len_ = 0;
  bool over_ = false;
};

void put_time(Buf& b, int64_t unix_us) {
  const std::size_t n = format_iso8601_utc(unix_us, 3, b.tail(), b.room());
  if (n == 0) {
    b.set_over();
    return;
  }
  b.advance(n);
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
  Buf b(buf, cap);
  b.put("<?xml version=\"1.0\" encoding=\"UTF-8\" standalone=\"yes\"?>\n");
  b.put("<event version=\"2.0\" uid=\"");
  b.esc(id.uid);
  b.put("\" type=\"");
  b.esc(id.type);
  b.put("\" how=\"");
  b.esc(cot_how(id, pose));
  b.put("\" time=\"");
  put_time(b, pose.time_unix_us);
  b.put("\" start=\"");
  put_time(b, pose.time_unix_us);
  b.put("\" stale=\"");
  put_time(b, pose.time_unix_us + id.stale_us);
  // Rounded up to the 0.01 m printed: a printed ce is never below the 1-sigma it stands for.
  const double ce = std::ceil(circular_sigma(pose.cov_en) * 100.0 - 1e-9) / 100.0;
  b.f("\"><point lat=\"%.7f\" lon=\"%.7f\" hae=\"%.2f\" ce=\"%.2f\" le=\"%.1f\"/>", pose.lat_deg,
      pose.lon_deg, std::isfinite(pose.hae_m) ? pose.hae_m : kCotUnknown,
      std::isfinite(ce) ? ce : kCotUnknown, kCotUnknown);
  b.put("<detail><contact callsign=\"");
  b.esc(id.callsign.empty() ? id.uid : id.callsign);
  b.put("\"/>");
  if (!id.team.empty()) {
    b.put("<__group name=\"");
    b.esc(id.team);
    b.put("\" role=\"");
    b.esc(id.role);
    b.put("\"/>");
  }
  if (std::isfinite(pose.heading_deg)) {
    double course = compass_course_deg(pose.heading_deg);
    if (course >= 359.995) course = 0.0;  // would print as "360.00" at 2 decimals
    // The track schema requires both attributes; an unknown speed is sent as 0.
    const double speed = std::isfinite(pose.speed_mps) ? pose.speed_mps : 0.0;
    b.f("<track course=\"%.2f\" speed=\"%.2f\"/>", course, speed);
  }
  b.put("</detail></event>");
  return b.done();
}

}  // namespace hips::exports
