#include "firmware/app/track.hpp"

#include "base/text_writer.hpp"

namespace hips::app {

namespace {
bool write_all(std::FILE* f, const base::TextWriter& w) {
  return w.ok() && w.size() > 0 && std::fwrite(w.data(), 1, w.size(), f) == w.size();
}
}  // namespace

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
