// hips replay RECORDING [--tags TAGS] [--start X,Y[,HEADING_DEG]] [--step-k K] [--config FILE]
//             [-o TRACK] [--attitude-out FILE] [--attitude ekf|complementary] [--no-mag]
//             [--calibration FILE] [--quiet]
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <optional>
#include <string>

#include "base/ranges.hpp"
#include "firmware/app/track.hpp"
#include "firmware/cli/cli_util.hpp"
#include "firmware/cli/commands.hpp"
#include "firmware/cli/live_feed.hpp"
#include "firmware/cli/replay_session.hpp"

namespace hips::cli {
namespace {

constexpr const char* kUsage =
    "usage: hips replay RECORDING [--tags TAGS] [--start X,Y[,HEADING_DEG]] [--step-k K]\n"
    "                   [--config FILE] [-o TRACK] [--attitude-out FILE]\n"
    "                   [--attitude ekf|complementary] [--no-mag] [--calibration FILE] [--quiet]\n"
    "                   [--diagnostics] [--ulog-out FILE.ulg]\n"
    "                   [--live HOST:PORT --origin LAT,LON[,ALT] [--speedup X]]\n"
    "Plays a recording through the estimator and writes the track (stdout without -o).\n"
    "Use --start=X,Y,H when X is negative.\n";

}  // namespace

/// Parses the options replay and calibrate-step share. Returns -1 when argv[i] is not one.
int parse_replay_option(int argc, char** argv, int& i, ReplayOptions& o) {
  std::string v;
  std::vector<double> nums;
  const std::string_view a = argv[i];
  if (is_option(a, "--start")) {
    if (!option_value(argc, argv, i, "--start", v) || !parse_list(v, nums) || nums.size() < 2 ||
        nums.size() > 3) {
      std::fprintf(stderr, "hips replay: --start expects X,Y or X,Y,HEADING_DEG (numbers)\n");
      return kExitUsage;
    }
    std::string why = base::range_error(base::ranges::kPositionXY, nums[0]);
    if (why.empty()) why = base::range_error(base::ranges::kPositionXY, nums[1]);
    if (why.empty() && nums.size() == 3) why = base::range_error(base::ranges::kHeadingDeg, nums[2]);
    if (!why.empty()) {
      std::fprintf(stderr, "hips replay: --start: %s\n", why.c_str());
      return kExitUsage;
    }
    o.start_p = Vec2(nums[0], nums[1]);
    if (nums.size() == 3) o.start_heading_deg = nums[2];
    return 0;
  }
  if (is_option(a, "--step-k")) {
    double k;
    if (!option_value(argc, argv, i, "--step-k", v) || !parse_double(v, k) ||
        !base::in_range(base::ranges::kStepK, k)) {
      std::fprintf(stderr, "hips replay: --step-k expects a number in (0, 2]\n");
      return kExitUsage;
    }
    o.step_k = k;
    return 0;
  }
  if (const int r = string_option(argc, argv, i,
                                  {{"--config", &o.config_path},
                                   {"--tags", &o.tags_path},
                                   {"--calibration", &o.calibration_path},
                                   {"--ulog-out", &o.ulog_path}});
      r != 0) {
    if (r > 0) return 0;
    std::fprintf(stderr, "hips replay: %s expects a value\n", argv[i]);
    return kExitUsage;
  }
  if (is_option(a, "--attitude")) {
    if (!option_value(argc, argv, i, "--attitude", v) || (v != "ekf" && v != "complementary")) {
      std::fprintf(stderr, "hips replay: --attitude expects ekf or complementary\n");
      return kExitUsage;
    }
    o.attitude = v == "ekf" ? app::AttitudeKind::kEkf : app::AttitudeKind::kComplementary;
    return 0;
  }
  if (a == "--diagnostics") {
    o.diagnostics = true;
    return 0;
  }
  if (a == "--no-mag") {
    o.no_mag = true;
    return 0;
  }
  return -1;
}

namespace {

/// After a successful run: the outputs flushed, the summary printed, stdout checked. Returns the
/// exit code; *err holds the reason of a failed write (empty when finish_stdout reported it).
int finish_replay(const ReplayOptions& o, const ReplayResult& res, bool quiet,
                  const app::CsvTrackWriter& writer, const OutputFile& track, const OutputFile& att,
                  std::string* err) {
  if (writer.failed() || std::fflush(track.get()) != 0 ||
      (att.get() && std::fflush(att.get()) != 0)) {
    *err = std::string("writing the output failed: ") + std::strerror(errno);
    return kExitInput;
  }
  if (!quiet) std::fputs(replay_summary(o, res).c_str(), track.on_stdout() ? stderr : stdout);
  return finish_stdout("hips replay");
}

}  // namespace

namespace {

/// The command line of `hips replay`.
struct ReplayArgs {
  ReplayOptions o;
  std::string track_path, att_path, live_target, origin_text, speedup_text;
  bool quiet = false;
};

/// Parses the command line into `a`; an exit code when the command ends here (help, usage error).
std::optional<int> parse_replay_args(int argc, char** argv, ReplayArgs& a) {
  ReplayOptions& o = a.o;
  for (int i = 1; i < argc; ++i) {
    const std::string_view arg = argv[i];
    const int r = parse_replay_option(argc, argv, i, o);
    if (r > 0) return r;
    if (r == 0) continue;
    if (arg == "-o") {
      if (i + 1 >= argc) return std::fputs(kUsage, stderr), kExitUsage;
      a.track_path = argv[++i];
    } else if (const int s = string_option(argc, argv, i,
                                           {{"--output", &a.track_path},
                                            {"--attitude-out", &a.att_path},
                                            {"--live", &a.live_target},
                                            {"--origin", &a.origin_text},
                                            {"--speedup", &a.speedup_text}});
               s != 0) {
      if (s < 0) return std::fputs(kUsage, stderr), kExitUsage;
    } else if (arg == "--quiet" || arg == "-q") {
      a.quiet = true;
    } else if (arg == "-h" || arg == "--help") {
      std::fputs(kUsage, stdout);
      return kExitOk;
    } else if (!arg.empty() && arg[0] == '-' && arg != "-") {
      std::fprintf(stderr, "hips replay: unknown option '%s'\n%s", argv[i], kUsage);
      return kExitUsage;
    } else if (o.recording.empty()) {
      o.recording = argv[i];
    } else {
      std::fprintf(stderr, "hips replay: one recording only ('%s')\n", argv[i]);
      return kExitUsage;
    }
  }
  if (o.recording.empty()) return std::fputs(kUsage, stderr), kExitUsage;
  return std::nullopt;
}

/// --live: the track rows also sent as Cursor-on-Target events. An exit code when it cannot be.
std::optional<int> open_live(const ReplayArgs& a, app::TrackSink* writer, std::optional<LiveFeed>& live) {
  LiveOptions lo;
  lo.target = a.live_target;
  std::string e;
  if (a.origin_text.empty() || !exports::parse_origin(a.origin_text, lo.origin, e)) {
    std::fprintf(stderr, "hips replay: --live needs --origin LAT,LON[,ALT] (the site origin)%s%s\n",
                 e.empty() ? "" : ": ", e.c_str());
    return kExitUsage;
  }
  if (!a.speedup_text.empty() && (!parse_double(a.speedup_text, lo.speedup) || lo.speedup < 1.0)) {
    std::fprintf(stderr, "hips replay: --speedup expects a number >= 1\n");
    return kExitUsage;
  }
  live.emplace(lo, writer);
  if (!live->open(&e)) {
    std::fprintf(stderr, "hips replay: %s\n", e.c_str());
    return kExitInput;
  }
  return std::nullopt;
}

}  // namespace

int cmd_replay(int argc, char** argv) {
  ReplayArgs a;
  if (const std::optional<int> done = parse_replay_args(argc, argv, a)) return *done;
  ReplayOptions& o = a.o;
  OutputFile track, att;
  std::string err;
  if (!track.open(a.track_path, &err) || (!a.att_path.empty() && !att.open(a.att_path, &err))) {
    std::fprintf(stderr, "hips replay: %s\n", err.c_str());
    return kExitInput;
  }
  o.progress = !a.quiet && !track.on_stdout() && isatty(STDOUT_FILENO);
  app::CsvTrackWriter writer(track.get(), att.get());
  app::TrackSink* sink = &writer;
  std::optional<LiveFeed> live;
  if (!a.live_target.empty()) {
    if (const std::optional<int> failed = open_live(a, &writer, live)) return *failed;
    sink = &*live;
  }
  ReplayResult res;
  const int rc = run_replay(o, sink, &res, &err);
  const int out_rc = rc != kExitOk ? rc : finish_replay(o, res, a.quiet, writer, track, att, &err);
  if (out_rc != kExitOk) {
    if (!err.empty()) std::fprintf(stderr, "hips replay: %s\n", err.c_str());
    if (res.ulog_created) base::remove_partial_output(o.ulog_path);
    return out_rc;
  }
  track.keep();
  att.keep();
  return kExitOk;
}

}  // namespace hips::cli
