#include "firmware/exports/commands.hpp"

#include <time.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "base/command_line.hpp"
#include "base/parse.hpp"
#include "base/text_file.hpp"
#include "firmware/exports/cot.hpp"
#include "firmware/exports/cot_sender.hpp"
#include "firmware/exports/geodetic.hpp"
#include "firmware/exports/iso_time.hpp"
#include "firmware/exports/map_formats.hpp"
#include "firmware/exports/track.hpp"

namespace hips::exports {
namespace {

constexpr std::size_t kStreamBufferBytes = 1 << 20;

constexpr const char* kExportDescription =
    "Writes the track as WGS-84 map data around the site origin (stdout without -o).\n"
    "TRACK may be - (stdin): it is copied to a temporary file first, as the track is read once\n"
    "per pass.";

constexpr const char* kCotDescription =
    "Replays the track as Cursor-on-Target events over UDP, --rate events per second of\n"
    "track time, in real time or --speedup X faster. TAK's SA multicast group is\n"
    "239.2.3.1:6969. --dry-run prints the events to stdout instead, without waiting.\n"
    "TRACK may be - (stdin): it is copied to a temporary file first.";

constexpr const char* kExportCommand = "hips export";
constexpr const char* kCotCommand = "hips cot-send";

// The ranges of cot-send's numbers: its schedule is computed in int64 microseconds from them.
constexpr base::Range kRateHz{"event rate", 0.001, 1000.0, false, "Hz", "events per second"};
constexpr base::Range kSpeedup{"speed-up", 1e-3, 1e6, false, "", "of the track's time"};
constexpr base::Range kStaleS{"stale time", 1e-3, 86400.0, false, "s", "at most a day"};

bool load_track(const std::string& path, Track& track) {
  TrackReadReport rep;
  const bool ok = read_track_csv(path, track, rep);
  for (const std::string& e : rep.errors) std::cerr << kCotCommand << ": warning: " << e << "\n";
  if (rep.rows_bad > static_cast<long>(rep.errors.size())) {
    std::cerr << kCotCommand << ": warning: " << path << ": " << rep.rows_bad
              << " bad rows in all\n";
  }
  if (!ok) std::cerr << kCotCommand << ": " << rep.fatal << "\n";
  return ok;
}

/// A track file read again for each pass of a writer; its warnings are printed by check().
class FileRows final : public TrackRows {
 public:
  explicit FileRows(std::string path) : path_(std::move(path)) {}
  /// The first pass: reads every row, prints the warnings; false (and the reason) when the
  /// file is unusable, before anything is written.
  bool check() const {
    TrackReadReport rep;
    const bool ok = pass([](const TrackRow&) {}, rep);
    for (const std::string& e : rep.errors)
      std::cerr << kExportCommand << ": warning: " << e << "\n";
    if (rep.rows_bad > static_cast<long>(rep.errors.size()))
      std::cerr << kExportCommand << ": warning: " << path_ << ": " << rep.rows_bad
                << " bad rows in all\n";
    if (!ok) std::cerr << kExportCommand << ": " << rep.fatal << "\n";
    return ok;
  }
  bool for_each(const std::function<void(const TrackRow&)>& fn) const override {
    TrackReadReport rep;
    return pass(fn, rep);
  }

 private:
  bool pass(const std::function<void(const TrackRow&)>& fn, TrackReadReport& rep) const {
    std::vector<char> buf(kStreamBufferBytes);  // the track is read once per pass: few syscalls
    std::ifstream in;
    in.rdbuf()->pubsetbuf(buf.data(), static_cast<std::streamsize>(buf.size()));
    in.open(path_, std::ios::binary);
    std::string why;
    if (!in || !base::is_regular_file(path_, &why)) {
      rep.fatal = why.empty() ? path_ + ": cannot open for reading"
                              : why + " (export reads the track once per pass: give a file)";
      return false;
    }
    Track header;
    return read_track_csv_rows(in, path_, header, fn, rep, 50);
  }
  std::string path_;
};

void sleep_until_monotonic_us(int64_t t_us) {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(t_us / 1000000);
  ts.tv_nsec = static_cast<long>((t_us % 1000000) * 1000);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) != 0) {
  }
}

/// Speed over ground at row `idx`: path length of the rows in the last `window_us`, where a
/// segment ending in an RFID correction is a jump of the estimate, not motion, and is skipped.
double speed_at(const std::vector<TrackRow>& rows, std::size_t idx, int64_t window_us) {
  if (rows[idx].activity == Activity::kStill) return 0.0;
  const int64_t t_now = rows[idx].t_us;
  double dist = 0.0;
  std::size_t j = idx;
  while (j > 0 && rows[j - 1].t_us >= t_now - window_us) {
    if (rows[j].event != TrackEvent::kTag) {
      dist += std::hypot(rows[j].x - rows[j - 1].x, rows[j].y - rows[j - 1].y);
    }
    --j;
  }
  const int64_t span = t_now - rows[j].t_us;
  if (span <= 0) return 0.0;
  return dist / (static_cast<double>(span) * 1e-6);
}

}  // namespace

int cmd_export(int argc, char** argv) {
  std::string track_path, origin_text, format_text, start_time, out_path;
  MapExportOptions opt;
  base::CommandLine cl("export", kExportDescription);
  cl.input("TRACK", track_path, "the track, CSV as hips replay writes it");
  cl.option("--origin", origin_text, "LAT,LON[,ALT]", "the site origin in deg, deg, m")->required();
  cl.option("--format", format_text, "geojson|gpx|csv", "the map format")->required();
  cl.output("-o,--output", out_path, "the map");
  cl.option("--start-time", start_time, "ISO8601",
            "UTC time of the track's first row (then times are written)");
  cl.option("--name", opt.name, "NAME", "the track's name in the map");
  if (const std::optional<int> done = cl.parse(argc, argv)) return *done;
  Geodetic origin;
  std::string err;
  if (!parse_origin(origin_text, origin, err)) return cl.usage_error(err);
  MapFormat fmt;
  if (!parse_map_format(format_text, fmt))
    return cl.usage_error("--format '" + format_text + "': expected geojson, gpx or csv");
  if (!start_time.empty()) {
    if (!parse_iso8601_utc(start_time, opt.start_unix_us))
      return cl.usage_error("--start-time '" + start_time +
                            "': expected e.g. 2026-12-13T10:00:00Z");
    opt.has_start_time = true;
  }
  base::StdinCopy stdin_copy;
  const std::string path = stdin_copy.path_for(track_path, &err);
  if (path.empty()) return cl.input_error(err);

  // Streamed: the track is read once to check it, then again by each pass of the writer, so
  // memory stays flat however long the track is.
  const FileRows rows(path);
  if (!rows.check()) return base::kExitInput;
  const EnuFrame frame(origin);
  if (out_path.empty() || out_path == "-") {
    const bool ok = write_map(fmt, std::cout, rows, frame, opt);
    std::cout.flush();
    if (!ok || !std::cout) {
      std::cerr << kExportCommand << ": writing to stdout failed\n";
      return 1;
    }
    return 0;
  }
  std::vector<char> buf(kStreamBufferBytes);  // a map is several times the track's size
  std::ofstream f;
  f.rdbuf()->pubsetbuf(buf.data(), static_cast<std::streamsize>(buf.size()));
  f.open(out_path, std::ios::binary);
  if (!f) {
    std::cerr << kExportCommand << ": " << out_path << ": cannot open for writing\n";
    return 1;
  }
  const bool ok = write_map(fmt, f, rows, frame, opt);
  f.close();
  if (!ok || !f) {
    std::cerr << kExportCommand << ": " << out_path << ": write failed\n";
    base::remove_partial_output(out_path);  // no half-written map left behind
    return 1;
  }
  return 0;
}

namespace {

/// What `hips cot-send` was asked to do.
struct CotSendOptions {
  std::string track_path;
  std::string to;  ///< HOST:PORT as given (for messages)
  bool dry_run = false;
  Geodetic origin;
  UdpTarget target;
  double rate_hz = 1.0;
  double speedup = 1.0;
  bool replay_clock = false;  ///< --start-time: event times follow the track, not the clock
  int64_t start_unix_us = 0;
  CotIdentity id;
};

constexpr int kParsed = -1;  ///< parse_cot_options: go on (otherwise the exit code)

/// The command line of `hips cot-send` into `o`: kParsed, or the exit code (help, usage error).
int parse_cot_options(int argc, char** argv, CotSendOptions& o) {
  base::CommandLine cl("cot-send", kCotDescription);
  std::string origin_text, start_time;
  std::optional<double> stale_s;
  int ttl = -1;
  cl.input("TRACK", o.track_path, "the track, CSV as hips replay writes it");
  cl.option("--origin", origin_text, "LAT,LON[,ALT]", "the site origin in deg, deg, m")->required();
  cl.option("--to", o.to, "HOST:PORT", "where the events go (required without --dry-run)");
  cl.number("--rate", o.rate_hz, kRateHz, "events per second of track time (default 1)");
  cl.option("--uid", o.id.uid, "ID", "the event's uid");
  cl.option("--callsign", o.id.callsign, "NAME", "the callsign shown on the map");
  cl.option("--type", o.id.type, "COT_TYPE", "the CoT type");
  cl.option("--how", o.id.how, "HOW", "the CoT how");
  cl.number("--stale", stale_s, kStaleS, "how long an event stays valid (default: from the rate)");
  cl.number("--speedup", o.speedup, kSpeedup, "play X times faster than the track's time");
  cl.option("--ttl", ttl, "HOPS", "the multicast time-to-live")->check(CLI::Range(0, 255));
  cl.option("--start-time", start_time, "ISO8601",
            "UTC time of the track's first row: event times follow the track, not the clock");
  cl.flag("--dry-run", o.dry_run, "print the events to stdout instead of sending them");
  if (const std::optional<int> done = cl.parse(argc, argv)) return *done;
  if (!o.dry_run && o.to.empty()) return cl.usage_error("--to HOST:PORT is required");
  std::string err;
  if (!parse_origin(origin_text, o.origin, err)) return cl.usage_error(err);
  if (!o.to.empty() && !parse_host_port(o.to, o.target.host, o.target.port, err))
    return cl.usage_error(err);
  if (ttl >= 0) o.target.multicast_ttl = ttl;
  if (!start_time.empty()) {
    if (!parse_iso8601_utc(start_time, o.start_unix_us))
      return cl.usage_error("--start-time '" + start_time + "': not ISO 8601 UTC");
    o.replay_clock = true;
  }
  if (o.id.uid.empty() || o.id.type.empty())
    return cl.usage_error("--uid and --type must not be empty");
  o.id.stale_us =
      stale_s ? static_cast<int64_t>(std::llround(*stale_s * 1e6)) : cot_stale_us(o.rate_hz);
  return kParsed;
}

/// Sends (or, dry, prints) CoT events from a track on a fixed schedule of track time.
class CotStreamer {
 public:
  CotStreamer(const CotSendOptions& o, const Track& track, CotUdpSender& sender)
      : o_(o),
        rows_(track.rows),
        sender_(sender),
        frame_(o.origin),
        out_(CotUdpSender::kMaxDatagram) {}

  /// 0, or 1 after an event that does not fit a datagram.
  int run() {
    const int64_t t0 = rows_.front().t_us, t_end = rows_.back().t_us;
    const double period_us = 1e6 / o_.rate_hz;
    const int64_t wall0 = monotonic_now_us();
    corrected_ = rows_[0].event == TrackEvent::kTag;
    for (long k = 0;; ++k) {
      // Ticks keep the rate exactly; the end row goes out on the first tick at or after it
      // (not early), so the last two events are never closer than one period.
      const int64_t tick =
          t0 + static_cast<int64_t>(std::llround(static_cast<double>(k) * period_us));
      const bool last = tick >= t_end;
      advance_to(tick);
      const int64_t due =
          wall0 + static_cast<int64_t>(std::llround(static_cast<double>(tick - t0) / o_.speedup));
      if (!o_.dry_run) sleep_until_monotonic_us(due);
      const CotPose pose = pose_now(tick - t0);
      if (!(o_.dry_run ? print(pose) : send(pose, due))) return 1;
      if (last) break;
    }
    return 0;
  }
  long events_printed() const { return events_; }

 private:
  // The row in effect at `tick`; an RFID correction on the way marks the track corrected.
  void advance_to(int64_t tick) {
    while (idx_ + 1 < rows_.size() && rows_[idx_ + 1].t_us <= tick) {
      ++idx_;
      if (rows_[idx_].event == TrackEvent::kTag) corrected_ = true;
    }
  }
  CotPose pose_now(int64_t since_t0_us) const {
    const TrackRow& r = rows_[idx_];
    const Geodetic g = frame_.to_geodetic(Vec3(r.x, r.y, std::isfinite(r.z) ? r.z : 0.0));
    CotPose pose;
    pose.time_unix_us = o_.replay_clock ? o_.start_unix_us + since_t0_us : utc_now_us();
    pose.lat_deg = g.lat_deg;
    pose.lon_deg = g.lon_deg;
    pose.hae_m = g.alt_m;
    pose.cov_en = r.cov();
    pose.heading_deg = r.heading_deg;
    pose.speed_mps = speed_at(rows_, idx_, 2'000'000);
    pose.rfid_corrected = corrected_;
    return pose;
  }
  bool print(const CotPose& pose) {
    const std::size_t n = format_cot_event(o_.id, pose, out_.data(), out_.size());
    if (n == 0) {
      std::cerr << kCotCommand << ": event does not fit " << out_.size()
                << " bytes (uid too long?)\n";
      return false;
    }
    std::fwrite(out_.data(), 1, n, stdout);
    std::fputc('\n', stdout);
    ++events_;
    return true;
  }
  bool send(const CotPose& pose, int64_t due_us) {
    // The limiter is given the schedule, not the wake-up time: a late wake-up (a loaded
    // machine) must not make the next, punctual event look like a burst.
    if (sender_.send_pose(o_.id, pose, due_us) != SendStatus::kTooLarge) return true;
    std::cerr << kCotCommand << ": event does not fit " << CotUdpSender::kMaxDatagram << " bytes\n";
    return false;
  }

  const CotSendOptions& o_;
  const std::vector<TrackRow>& rows_;
  CotUdpSender& sender_;
  const EnuFrame frame_;
  std::vector<char> out_;
  std::size_t idx_ = 0;
  bool corrected_ = false;
  long events_ = 0;
};

}  // namespace

int cmd_cot_send(int argc, char** argv) {
  CotSendOptions o;
  if (const int rc = parse_cot_options(argc, argv, o); rc != kParsed) return rc;
  std::string err;
  base::StdinCopy stdin_copy;
  const std::string path = stdin_copy.path_for(o.track_path, &err);
  if (path.empty()) {
    std::cerr << kCotCommand << ": " << err << "\n";
    return base::kExitInput;
  }
  Track track;
  if (!load_track(path, track)) return 1;

  CotUdpSender sender;
  if (!o.dry_run) {
    // The limiter is a safety net against floods: twice the planned wall-clock rate.
    o.target.max_rate_hz = 2.0 * o.rate_hz * o.speedup;
    if (!sender.open(o.target, err)) {
      std::cerr << kCotCommand << ": " << o.to << ": " << err << "\n";
      return 1;
    }
  }
  CotStreamer streamer(o, track, sender);
  if (streamer.run() != 0) return 1;
  if (o.dry_run) {
    std::fflush(stdout);
    std::cerr << "cot-send: " << streamer.events_printed() << " events (dry run)\n";
    return 0;
  }
  const SenderCounters& c = sender.counters();
  std::cerr << "cot-send: sent " << c.sent << ", rate-limited " << c.rate_limited
            << ", dropped (would block) " << c.would_block << ", errors " << c.errors;
  if (c.errors > 0) std::cerr << " (last: " << std::strerror(c.last_errno) << ")";
  std::cerr << "\n";
  return c.sent > 0 ? 0 : 1;
}

}  // namespace hips::exports
