#include "firmware/app/track.hpp"

#include <cmath>

#include "base/text_writer.hpp"

namespace hips::app {

namespace {
// Negative zero would make otherwise identical tracks differ in text.
double no_negative_zero(double v) { return v == 0.0 ? 0.0 : v; }

bool write_all(std::FILE* f, const base::TextWriter& w) {
  return w.ok() && w.size() > 0 && std::fwrite(w.data(), 1, w.size(), f) == w.size();
}
}  // namespace

std::size_t format_track_row(const TrackRow& r, char* buf, std::size_t size) {
  base::TextWriter w(buf, size);
  w.integer(r.t_us).put(',').fixed(no_negative_zero(r.x), 3).put(',');
  w.fixed(no_negative_zero(r.y), 3).put(',').fixed(no_negative_zero(r.z), 3).put(',');
  w.fixed(no_negative_zero(r.heading_deg), 2).put(',').fixed(no_negative_zero(r.var_x), 5);
  w.put(',').fixed(no_negative_zero(r.cov_xy), 5).put(',').fixed(no_negative_zero(r.var_y), 5);
  w.put(',').put(est::activity_name(r.activity)).put(',').integer(r.steps).put(',');
  if (std::isfinite(r.step_len_m)) w.fixed(r.step_len_m, 3);
  w.put(',').put(track_event_name(r.event)).put('\n');
  return w.ok() ? w.size() : 0;
}

CsvTrackWriter::CsvTrackWriter(std::FILE* track, std::FILE* attitude)
    : track_(track), attitude_(attitude) {
  if (track_ && std::fputs(kTrackHeader, track_) < 0) failed_ = true;
  if (attitude_ && std::fputs("t_us,qw,qx,qy,qz\n", attitude_) < 0) failed_ = true;
}

void CsvTrackWriter::on_row(const TrackRow& row) {
  if (!track_) return;
  char buf[kTrackRowMax];
  const std::size_t n = format_track_row(row, buf, sizeof buf);
  if (n == 0 || std::fwrite(buf, 1, n, track_) != n) failed_ = true;
  ++rows_;
}

void CsvTrackWriter::on_attitude(int64_t t_us, const Quat& q_in) {
  if (!attitude_) return;
  Quat q = q_in;
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();  // one sign convention: w >= 0
  char buf[128];
  base::TextWriter w(buf);
  w.integer(t_us).put(',').fixed(q.w(), 7).put(',').fixed(q.x(), 7).put(',').fixed(q.y(), 7);
  w.put(',').fixed(q.z(), 7).put('\n');
  if (!write_all(attitude_, w)) failed_ = true;
}

}  // namespace hips::app
