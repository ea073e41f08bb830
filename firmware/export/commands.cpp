#include "firmware/export/commands.hpp"

#include <time.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <map>
#include <set>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#include "base/parse.hpp"
#include "base/text_file.hpp"
#include "firmware/export/cot.hpp"
#include "firmware/export/cot_sender.hpp"
#include "firmware/export/geodetic.hpp"
#include "firmware/export/iso_time.hpp"
#include "firmware/export/map_formats.hpp"
#include "firmware/export/track.hpp"

namespace hips::exports {
namespace {

constexpr std::size_t kStreamBufferBytes = 1 << 20;

constexpr const char* kExportUsage =
    "usage: hips export TRACK --origin LAT,LON[,ALT] --format geojson|gpx|csv [-o FILE]\n"
    "                   [--start-time ISO8601] [--name NAME]\n"
    "  Writes the track as WGS-84 map data around the site origin (stdout without -o).\n"
    "  --start-time: UTC time of the track's first row (then times are written).\n";

constexpr const char* kCotUsage =
    "usage: hips cot-send TRACK --origin LAT,LON[,ALT] --to HOST:PORT [--rate HZ] [--uid ID]\n"
    "                     [--callsign NAME] [--type COT_TYPE] [--how HOW] [--stale SECONDS]\n"
    "                     [--speedup X] [--ttl HOPS] [--start-time ISO8601] [--dry-run]\n"
    "  Replays the track as Cursor-on-Target events over UDP, --rate events per second of\n"
    "  track time (default 1), in real time or --speedup X faster. TAK's SA multicast group\n"
    "  is 239.2.3.1:6969. --dry-run prints the events to stdout instead, without waiting.\n";

struct Args {
  std::vector<std::string> positional;
  std::map<std::string, std::string> opts;
  std::set<std::string> flags;
  std::string error;
};

// --name VALUE, --name=VALUE, -o VALUE; `flag_names` take no value.
bool parse_args(int argc, char** argv, const std::set<std::string>& value_names,
                const std::set<std::string>& flag_names, Args& a) {
  for (int i = 1; i < argc; ++i) {
    std::string s = argv[i];
    if (s.size() > 1 && s[0] == '-' && !(s.size() > 1 && (std::isdigit(static_cast<unsigned char>(s[1])) != 0))) {
      std::string name = s, value;
      bool has_value = false;
      const std::size_t eq = s.find('=');
      if (eq != std::string::npos) {
        name = s.substr(0, eq);
        value = s.substr(eq + 1);
        has_value = true;
      }
      if (flag_names.count(name) != 0) {
        if (has_value) {
          a.error = "option " + name + " takes no value";
          return false;
        }
        a.flags.insert(name);
        continue;
      }
      if (value_names.count(name) == 0) {
        a.error = "unknown option " + name;
        return false;
      }
      if (!has_value) {
        if (i + 1 >= argc) {
          a.error = "option " + name + " needs a value";
          return false;
        }
        value = argv[++i];
      }
      if (a.opts.count(name) != 0) {
        a.error = "option " + name + " given twice";
        return false;
      }
      a.opts[name] = value;
    } else {
      a.positional.push_back(s);
    }
  }
  return true;
}

constexpr const char* kExportCommand = "hips export";
constexpr const char* kCotCommand = "hips cot-send";

int usage(const char* command, const char* text, const std::string& why) {
  if (!why.empty()) std::cerr << command << ": " << why << "\n";
  std::cerr << text;
  return 2;
}

/// A number in [min, max]: the cot-send schedule is computed in int64 microseconds from it.
bool parse_positive(const std::string& s, double& v, double min, double max) {
  return base::parse_double(s, v) && v >= min && v <= max;
}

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
  Args a;
  if (!parse_args(argc, argv, {"--origin", "--format", "-o", "--output", "--start-time", "--name"},
                  {"-h", "--help"}, a)) {
    return usage(kExportCommand, kExportUsage, a.error);
  }
  if (a.flags.count("-h") || a.flags.count("--help")) {
    std::cout << kExportUsage;
    return 0;
  }
  if (a.positional.size() != 1)
    return usage(kExportCommand, kExportUsage, "expected exactly one TRACK file");
  if (!a.opts.count("--origin")) return usage(kExportCommand, kExportUsage, "--origin is required");
  if (!a.opts.count("--format")) return usage(kExportCommand, kExportUsage, "--format is required");
  Geodetic origin;
  std::string err;
  if (!parse_origin(a.opts["--origin"], origin, err))
    return usage(kExportCommand, kExportUsage, err);
  MapFormat fmt;
  if (!parse_map_format(a.opts["--format"], fmt)) {
    return usage(kExportCommand, kExportUsage,
                 "--format '" + a.opts["--format"] + "': expected geojson, gpx or csv");
  }
  MapExportOptions opt;
  if (a.opts.count("--start-time")) {
    if (!parse_iso8601_utc(a.opts["--start-time"], opt.start_unix_us)) {
      return usage(
          kExportCommand, kExportUsage,
          "--start-time '" + a.opts["--start-time"] + "': expected e.g. 2026-12-13T10:00:00Z");
    }
    opt.has_start_time = true;
  }
  if (a.opts.count("--name")) opt.name = a.opts["--name"];
  std::string out_path = a.opts.count("-o") ? a.opts["-o"] : (a.opts.count("--output") ? a.opts["--output"] : "");

  // Streamed: the track is read once to check it, then again by each pass of the writer, so
  // memory stays flat however long the track is.
  const FileRows rows(a.positional[0]);
  if (!rows.check()) return 1;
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

/// --rate, --speedup, --stale: each a number in a range. 0 for --stale: derived from the rate.
int parse_cot_numbers(Args& a, CotSendOptions& o, double& stale_s) {
  struct Number {
    const char* name;
    double* value;
    double min, max;
    const char* expected;
  };
  const Number numbers[] = {
      {"--rate", &o.rate_hz, 0.001, 1000.0, "events per second in [0.001, 1000]"},
      {"--speedup", &o.speedup, 1e-3, 1e6, "a number in [0.001, 1e6]"},
      {"--stale", &stale_s, 1e-3, 86400.0, "seconds in [0.001, 86400]"},
  };
  for (const Number& n : numbers) {
    if (a.opts.count(n.name) && !parse_positive(a.opts[n.name], *n.value, n.min, n.max)) {
      return usage(
          kCotCommand, kCotUsage,
          std::string(n.name) + " " + base::quote(a.opts[n.name]) + ": expected " + n.expected);
    }
  }
  if (a.opts.count("--ttl")) {
    const std::string& s = a.opts["--ttl"];
    int ttl = 0;
    const auto r = std::from_chars(s.data(), s.data() + s.size(), ttl);
    if (s.empty() || r.ec != std::errc() || r.ptr != s.data() + s.size() || ttl < 0 || ttl > 255) {
      return usage(kCotCommand, kCotUsage, "--ttl '" + s + "': expected 0..255");
    }
    o.target.multicast_ttl = ttl;
  }
  return kParsed;
}

/// --uid, --callsign, --type, --how over the defaults, and the stale time.
int parse_cot_identity(Args& a, double stale_s, CotSendOptions& o) {
  const std::pair<const char*, std::string*> fields[] = {{"--uid", &o.id.uid},
                                                         {"--callsign", &o.id.callsign},
                                                         {"--type", &o.id.type},
                                                         {"--how", &o.id.how}};
  for (const auto& [name, value] : fields) {
    if (a.opts.count(name)) *value = a.opts[name];
  }
  if (o.id.uid.empty() || o.id.type.empty())
    return usage(kCotCommand, kCotUsage, "--uid and --type must not be empty");
  o.id.stale_us =
      stale_s > 0.0 ? static_cast<int64_t>(std::llround(stale_s * 1e6)) : cot_stale_us(o.rate_hz);
  return kParsed;
}

int parse_cot_options(int argc, char** argv, CotSendOptions& o) {
  Args a;
  if (!parse_args(argc, argv,
                  {"--origin", "--to", "--rate", "--uid", "--callsign", "--type", "--how",
                   "--stale", "--speedup", "--ttl", "--start-time"},
                  {"--dry-run", "-h", "--help"}, a)) {
    return usage(kCotCommand, kCotUsage, a.error);
  }
  if (a.flags.count("-h") || a.flags.count("--help")) {
    std::cout << kCotUsage;
    return 0;
  }
  if (a.positional.size() != 1)
    return usage(kCotCommand, kCotUsage, "expected exactly one TRACK file");
  o.track_path = a.positional[0];
  if (!a.opts.count("--origin")) return usage(kCotCommand, kCotUsage, "--origin is required");
  o.dry_run = a.flags.count("--dry-run") != 0;
  if (!o.dry_run && !a.opts.count("--to"))
    return usage(kCotCommand, kCotUsage, "--to HOST:PORT is required");
  std::string err;
  if (!parse_origin(a.opts["--origin"], o.origin, err)) return usage(kCotCommand, kCotUsage, err);
  if (a.opts.count("--to")) {
    o.to = a.opts["--to"];
    if (!parse_host_port(o.to, o.target.host, o.target.port, err))
      return usage(kCotCommand, kCotUsage, err);
  }
  double stale_s = 0.0;
  if (const int rc = parse_cot_numbers(a, o, stale_s); rc != kParsed) return rc;
  if (a.opts.count("--start-time")) {
    if (!parse_iso8601_utc(a.opts["--start-time"], o.start_unix_us)) {
      return usage(kCotCommand, kCotUsage,
                   "--start-time '" + a.opts["--start-time"] + "': not ISO 8601 UTC");
    }
    o.replay_clock = true;
  }
  return parse_cot_identity(a, stale_s, o);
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
  Track track;
  if (!load_track(o.track_path, track)) return 1;

  CotUdpSender sender;
  if (!o.dry_run) {
    // The limiter is a safety net against floods: twice the planned wall-clock rate.
    o.target.max_rate_hz = 2.0 * o.rate_hz * o.speedup;
    std::string err;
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
