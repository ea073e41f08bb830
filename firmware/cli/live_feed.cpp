#include "firmware/cli/live_feed.hpp"

#include <thread>

namespace hips::cli {

LiveFeed::LiveFeed(const LiveOptions& o, app::TrackSink* next)
    : o_(o), next_(next), frame_(o.origin) {
  id_.uid = o.uid;
}

bool LiveFeed::open(std::string* err) {
  exports::UdpTarget t;
  std::string e;
  if (!exports::parse_host_port(o_.target, t.host, t.port, e)) {
    *err = "--live: " + e;
    return false;
  }
  t.max_rate_hz = 0.0;  // the feed limits the rate itself, in recording time (on_row)
  if (!sender_.open(t, e)) {
    *err = "--live " + o_.target + ": " + e;
    return false;
  }
  return true;
}

void LiveFeed::on_row(const app::TrackRow& r) {
  if (next_) next_->on_row(r);
  const auto now = std::chrono::steady_clock::now();
  if (!started_) {
    started_ = true;
    t0_us_ = r.t_us;
    wall0_ = now;
  }
  // Pace to the recording's clock: the row is sent when it would have been live.
  const double due_s = static_cast<double>(r.t_us - t0_us_) * 1e-6 / o_.speedup;
  const auto due = wall0_ + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                std::chrono::duration<double>(due_s));
  if (due > now) std::this_thread::sleep_until(due);
  if (r.event == app::TrackEvent::kTag) corrected_ = true;
  // At most rate_hz events per second of the recording, whatever the replay speed.
  const auto min_gap_us = static_cast<int64_t>(1e6 / o_.rate_hz);
  if (have_sent_ && r.t_us - last_sent_us_ < min_gap_us) return;
  exports::CotPose p;
  const exports::Geodetic g = frame_.to_geodetic(Vec3(r.x, r.y, r.z));
  p.time_unix_us = std::chrono::duration_cast<std::chrono::microseconds>(
                       std::chrono::system_clock::now().time_since_epoch())
                       .count();
  p.lat_deg = g.lat_deg;
  p.lon_deg = g.lon_deg;
  p.hae_m = g.alt_m;
  p.cov_en << r.var_x, r.cov_xy, r.cov_xy, r.var_y;
  p.heading_deg = r.heading_deg;
  p.rfid_corrected = corrected_;
  const int64_t mono_us = std::chrono::duration_cast<std::chrono::microseconds>(
                              std::chrono::steady_clock::now().time_since_epoch())
                              .count();
  if (sender_.send_pose(id_, p, mono_us) == exports::SendStatus::kSent) {
    ++sent_;
    have_sent_ = true;
    last_sent_us_ = r.t_us;
  }
}

}  // namespace hips::cli
