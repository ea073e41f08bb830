#include "firmware/app/track.hpp"

#include <cmath>

namespace hips::app {

int format_track_row(const TrackRow& r, char* buf, std::size_t size) {
  char len[32] = "";
  if (std::isfinite(r.step_len_m)) std::snprintf(len, sizeof len, "%.3f", r.step_len_m);
  // Negative zero would make otherwise identical tracks differ in text.
  auto nz = [](double v) { return v == 0.0 ? 0.0 : v; };
  return std::snprintf(buf, size, "%lld,%.3f,%.3f,%.3f,%.2f,%.5f,%.5f,%.5f,%s,%ld,%s,%s\n",
                       static_cast<long long>(r.t_us), nz(r.x), nz(r.y), nz(r.z),
                       nz(r.heading_deg), nz(r.var_x), nz(r.cov_xy), nz(r.var_y),
                       est::activity_name(r.activity), r.steps, len,
                       track_event_name(r.event));
}

CsvTrackWriter::CsvTrackWriter(std::FILE* track, std::FILE* attitude)
    : track_(track), attitude_(attitude) {
  if (track_ && std::fputs(kTrackHeader, track_) < 0) failed_ = true;
  if (attitude_ && std::fputs("t_us,qw,qx,qy,qz\n", attitude_) < 0) failed_ = true;
}

void CsvTrackWriter::on_row(const TrackRow& row) {
  if (!track_) return;
  char buf[256];
  const int n = format_track_row(row, buf, sizeof buf);
  if (n <= 0 || std::fwrite(buf, 1, static_cast<std::size_t>(n), track_) !=
                    static_cast<std::size_t>(n))
    failed_ = true;
  ++rows_;
}

void CsvTrackWriter::on_attitude(int64_t t_us, const Quat& q_in) {
  if (!attitude_) return;
  Quat q = q_in;
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();  // one sign convention: w >= 0
  char buf[128];
  const int n = std::snprintf(buf, sizeof buf, "%lld,%.7f,%.7f,%.7f,%.7f\n",
                              static_cast<long long>(t_us), q.w(), q.x(), q.y(), q.z());
  if (n <= 0 || std::fwrite(buf, 1, static_cast<std::size_t>(n), attitude_) !=
                    static_cast<std::size_t>(n))
    failed_ = true;
}

}  // namespace hips::app
