// Fuzz targets over the recording format (docs/formats.md section 1): the reader alone, and the
// whole replay path (reader + navigator) as `hips replay` runs it.
#include <cmath>
#include <cstring>

#include "firmware/cli/replay_session.hpp"
#include "fuzz/fuzz_support.hpp"
#include "fuzz/fuzz_targets.hpp"
#include "hal/playback/recording_reader.hpp"

namespace hips::fuzz {
namespace {

bool finite3(const Vec3& v) { return v.allFinite(); }

}  // namespace

int fuzz_recording(const uint8_t* data, std::size_t size) {
  static const char* const kT = "recording";
  InputFile& in = InputFile::instance();
  if (!in.write(data, size)) return 0;
  hal::RecordingReader reader(in.path(), nullptr);
  if (!reader.ok()) {
    check(!reader.error().empty(), kT, "a failed open says why");
    return 0;
  }
  long imu = 0, mag = 0, tag = 0, note = 0;
  bool have_t = false;
  int64_t prev_t = 0;
  hal::InputEvent e;
  while (reader.next(e)) {
    const int64_t t = e.t_us();
    // Merging acc/gyr rows may emit the IMU sample of time t after a mag row of the same t,
    // never after a later row.
    check(!have_t || t >= prev_t, kT, "events come in non-decreasing time order");
    have_t = true;
    prev_t = t;
    switch (e.kind) {
      case hal::EventKind::kImu:
        ++imu;
        check(e.imu.has_acc || e.imu.has_gyr, kT, "an IMU sample carries acc or gyr");
        check(!e.imu.has_acc || finite3(e.imu.acc), kT, "acc is finite");
        check(!e.imu.has_gyr || finite3(e.imu.gyr), kT, "gyr is finite");
        break;
      case hal::EventKind::kMag:
        ++mag;
        check(finite3(e.mag.mag), kT, "mag is finite");
        break;
      case hal::EventKind::kTag:
        ++tag;
        check(valid_epc_hex(e.tag.epc.view()), kT, "a tag EPC is 1..124 upper-case hex digits");
        check(std::isnan(e.tag.rssi_dbm) || std::isfinite(e.tag.rssi_dbm), kT,
              "RSSI finite or NaN");
        check(e.tag.antenna >= -1 && e.tag.antenna <= 255, kT, "antenna -1..255");
        break;
      case hal::EventKind::kAnnotation:
        ++note;
        check(e.note.view().size() <= Annotation::kMaxLabel, kT, "label fits");
        break;
    }
  }
  const hal::RecordingStats& s = reader.stats();
  check(s.rows_ok == s.acc_rows + s.gyr_rows + s.mag_rows + s.tag_rows + s.evt_rows + s.tmp_rows,
        kT, "accepted rows = sum of the per-kind counters");
  check(imu == s.imu_samples, kT, "IMU events = imu_samples");
  check(mag == s.mag_rows && tag == s.tag_rows && note == s.evt_rows, kT,
        "mag/tag/evt events = their row counters");
  check(2 * s.imu_samples >= s.acc_rows + s.gyr_rows && s.imu_samples <= s.acc_rows + s.gyr_rows,
        kT, "each IMU sample merges one or two acc/gyr rows");
  long lines = 1;
  for (std::size_t i = 0; i < size; ++i) lines += data[i] == '\n';
  check(s.rows_ok + s.rows_bad + s.rows_backwards + s.rows_unknown_kind <= lines, kT,
        "no more rows counted than there are lines");
  check(s.rows_ok == 0 || s.first_t_us <= s.last_t_us, kT, "first_t_us <= last_t_us");
  // A NUL byte or an overlong row is a bad row, never a power cut (docs/faults.md, finding 3).
  check(!s.truncated_last_line || (size > 0 && data[size - 1] != '\n'), kT,
        "truncated_last_line only when the file does not end in a newline");
  const double pr = reader.progress();
  check(pr >= 0.0 && pr <= 1.0, kT, "progress in [0, 1]");
  return 0;
}

int fuzz_replay(const uint8_t* data, std::size_t size) {
  static const char* const kT = "replay";
  // Long inputs only slow the search down; the reader's row logic is covered by `recording`.
  if (size > 16384) return 0;
  InputFile& in = InputFile::instance();
  if (!in.write(data, size)) return 0;
  cli::ReplayOptions o;
  o.recording = in.path();
  o.diag = nullptr;
  cli::ReplayResult r;
  std::string err;
  const int rc = cli::run_replay(o, nullptr, &r, &err);
  if (rc != 0) {
    check(!err.empty(), kT, "a failed replay says why");
    return 0;
  }
  check(r.nav.imu > 0, kT, "success means at least one IMU sample");
  check(r.p.allFinite() && r.P.allFinite(), kT, "final position and covariance finite");
  check(std::isfinite(r.heading_deg), kT, "final heading finite");
  check(r.nav.steps >= 0 && std::isfinite(r.nav.distance_m) && r.nav.distance_m >= 0.0, kT,
        "steps and distance sane");
  check(r.rec.rows_ok <= static_cast<long>(size), kT, "rows read bounded by the input");
  return 0;
}

}  // namespace hips::fuzz
