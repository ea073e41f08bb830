// Fuzz targets that drive the whole path from an input to a written output (issue 14): a
// recording replayed with the track sink on, the track read back by the export reader and
// written as GeoJSON; a state file loaded, resumed and sent as a pose sentence.
#include <cmath>
#include <cstdio>
#include <cstring>
#include <sstream>
#include <string>

#include "firmware/app/track.hpp"
#include "firmware/cli/replay_session.hpp"
#include "firmware/device/pose_stream.hpp"
#include "firmware/device/state_file.hpp"
#include "firmware/exports/map_formats.hpp"
#include "firmware/exports/track.hpp"
#include "fuzz/fuzz_support.hpp"
#include "fuzz/fuzz_targets.hpp"

namespace hips::fuzz {
namespace {

std::string contents(std::FILE* f) {
  std::string out;
  std::rewind(f);
  char buf[4096];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) out.append(buf, n);
  return out;
}

void check_track_text(const std::string& text, const char* kT) {
  check(text.rfind(app::kTrackHeader, 0) == 0, kT, "the track starts with its header");
  check(text.find('\0') == std::string::npos, kT, "no NUL byte in the track");
  check(text.empty() || text.back() == '\n', kT, "the track ends with a whole line");
  const std::string_view header(app::kTrackHeader);
  const auto separators = std::count(header.begin(), header.end(), ',');
  std::size_t start = 0;
  while (start < text.size()) {
    const std::size_t nl = text.find('\n', start);
    const std::string_view line(text.data() + start, nl - start);
    check(std::count(line.begin(), line.end(), ',') == separators, kT,
          "every track line has the header's fields");
    check(line.find("nan") == std::string_view::npos && line.find("inf") == std::string_view::npos,
          kT, "no NaN or infinity in the track");
    start = nl + 1;
  }
}

}  // namespace

int fuzz_replay_track(const uint8_t* data, std::size_t size) {
  static const char* const kT = "replay_track";
  if (size > 16384) return 0;  // as `replay`: the reader's row logic is `recording`'s
  InputFile& in = InputFile::instance();
  if (!in.write(data, size)) return 0;
  std::FILE* track = std::tmpfile();
  if (!track) return 0;
  app::CsvTrackWriter writer(track, nullptr);
  cli::ReplayOptions o;
  o.recording = in.path();
  o.diag = nullptr;
  cli::ReplayResult r;
  std::string err;
  const int rc = cli::run_replay(o, &writer, &r, &err);
  const std::string text = contents(track);
  std::fclose(track);
  if (rc != 0) {
    check(!err.empty(), kT, "a failed replay says why");
    return 0;
  }
  check(!writer.failed(), kT, "the track writer never fails on a replay's rows");
  check_track_text(text, kT);
  // What the unit writes, the export reads back whole, and writes as map data without a NaN.
  std::istringstream is(text);
  exports::Track t;
  exports::TrackReadReport rep;
  check(exports::read_track_csv(is, "track", t, rep), kT, "the export reads the track");
  check(rep.rows_bad == 0, kT, "the export accepts every row the replay wrote");
  std::ostringstream geo;
  check(exports::write_geojson(geo, t, exports::EnuFrame({48.1, 11.5, 520.0}), {}), kT,
        "GeoJSON of the track is written");
  check(geo.str().find("nan") == std::string::npos, kT, "no NaN in the GeoJSON");
  return 0;
}

int fuzz_state_pose(const uint8_t* data, std::size_t size) {
  static const char* const kT = "state_pose";
  InputFile& in = InputFile::instance();
  if (!in.write(data, size)) return 0;
  std::string err;
  const auto s = device::load_pose(in.path(), &err);
  if (!s) {
    check(!err.empty(), kT, "a refused state file says why");
    check(err.size() < 400, kT, "the reason quotes at most a few dozen characters of the file");
    return 0;
  }
  const device::ResumeDecision d = device::decide_resume(*s, 1'700'000'000'000'000'000, {});
  check(std::isfinite(d.downtime_s) && d.downtime_s >= 0.0, kT, "downtime finite and >= 0");
  check(!d.resume || (std::isfinite(d.sigma_m) && d.sigma_m >= s->sigma_m), kT,
        "a resume never shrinks the uncertainty");
  device::PoseReport p;
  p.t_us = s->t_us;
  p.x = s->x;
  p.y = s->y;
  p.heading_deg = s->heading_deg;
  p.sigma_m = d.resume ? d.sigma_m : s->sigma_m;
  p.steps = s->steps;
  char line[160];
  const std::size_t n = device::format_pose("u1", p, line, sizeof line);
  check(n > 0, kT, "an accepted state always gives a pose sentence (incident command sees it)");
  device::PoseReport back;
  std::string perr;
  check(device::parse_pose(std::string(line, n), nullptr, &back, &perr), kT,
        "the pose sentence parses back");
  check(std::fabs(back.x - p.x) <= 0.006 && std::fabs(back.y - p.y) <= 0.006, kT,
        "the sentence carries the resumed position");
  return 0;
}

}  // namespace hips::fuzz
