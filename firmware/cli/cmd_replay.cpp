// hips replay RECORDING [--tags TAGS] [--start X,Y[,HEADING_DEG]] [--step-k K] [--config FILE]
//             [-o TRACK] [--attitude-out FILE] [--attitude ekf|complementary] [--no-mag]
//             [--calibration FILE] [--quiet]
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <optional>
#include <string>
#include <vector>

#include "base/command_line.hpp"
#include "base/parse.hpp"
#include "base/ranges.hpp"
#include "base/text_file.hpp"
#include "firmware/app/track.hpp"
#include "firmware/cli/commands.hpp"
#include "firmware/cli/live_feed.hpp"
#include "firmware/cli/replay_options.hpp"
#include "firmware/cli/replay_session.hpp"

namespace hips::cli {

using base::CommandLine;
using base::input_path;
namespace {

constexpr const char* kDescription =
    "Plays a recording through the estimator and writes the track (stdout without -o).\n"
    "The recording may be - (stdin): it is read in one pass.";

/// X,Y or X,Y,HEADING_DEG, each in its range; empty when it is, else why not.
std::string start_error(const std::string& text, std::vector<double>& nums) {
  if (!base::parse_number_list(text, nums) || nums.size() < 2 || nums.size() > 3)
    return "--start expects X,Y or X,Y,HEADING_DEG (numbers)";
  std::string why = base::range_error(base::ranges::kPositionXY, nums[0]);
  if (why.empty()) why = base::range_error(base::ranges::kPositionXY, nums[1]);
  if (why.empty() && nums.size() == 3) why = base::range_error(base::ranges::kHeadingDeg, nums[2]);
  return why.empty() ? why : "--start: " + why;
}

}  // namespace

void add_replay_options(CommandLine& cl, ReplayOptions& o, ReplayText& t) {
  cl.input("RECORDING", o.recording, "the recording, docs/formats.md section 1");
  cl.option("--tags", o.tags_path, "FILE", "the site's tag map (CSV)");
  cl.option("--start", t.start, "X,Y[,H]",
            "start pose in m, m and deg (--start=X,Y,H when X is negative)");
  cl.number("--step-k", o.step_k, base::ranges::kStepK, "the walker's step constant K");
  cl.option("--config", o.config_path, "FILE", "the unit's configuration (TOML)");
  cl.option("--calibration", o.calibration_path, "FILE", "a calibration file (TOML) to apply");
  cl.option("--attitude", t.attitude, "ekf|complementary", "the attitude filter")
      ->check(CLI::IsMember({"ekf", "complementary"}));
  cl.flag("--no-mag", o.no_mag, "ignore the magnetometer");
  cl.flag("--diagnostics", o.diagnostics, "estimator counters in the summary");
  cl.option("--ulog-out", o.ulog_path, "FILE", "the estimator states as PX4 ULog (FILE.ulg)");
}

std::optional<int> apply_replay_options(const CommandLine& cl, const ReplayText& t,
                                        ReplayOptions& o) {
  o.recording = input_path(o.recording);
  if (!t.start.empty()) {
    std::vector<double> nums;
    if (const std::string why = start_error(t.start, nums); !why.empty())
      return cl.usage_error(why);
    o.start_p = Vec2(nums[0], nums[1]);
    if (nums.size() == 3) o.start_heading_deg = nums[2];
  }
  if (!t.attitude.empty())
    o.attitude = t.attitude == "ekf" ? app::AttitudeKind::kEkf : app::AttitudeKind::kComplementary;
  return std::nullopt;
}

namespace {

/// After a successful run: the outputs flushed, the summary printed, stdout checked. Returns the
/// exit code; *err holds the reason of a failed write (empty when finish_stdout reported it).
int finish_replay(const ReplayOptions& o, const ReplayResult& res, bool quiet,
                  const app::CsvTrackWriter& writer, const base::OutputFile& track,
                  const base::OutputFile& att, std::string* err) {
  if (writer.failed() || std::fflush(track.get()) != 0 ||
      (att.get() && std::fflush(att.get()) != 0)) {
    *err = std::string("writing the output failed: ") + std::strerror(errno);
    return kExitInput;
  }
  if (!quiet) std::fputs(replay_summary(o, res).c_str(), track.on_stdout() ? stderr : stdout);
  return base::finish_stdout("hips replay");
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
std::optional<int> parse_replay_args(int argc, char** argv, CommandLine& cl, ReplayArgs& a) {
  ReplayText text;
  add_replay_options(cl, a.o, text);
  cl.output("-o,--output", a.track_path, "the track (CSV)");
  cl.option("--attitude-out", a.att_path, "FILE", "the attitude at every sample (CSV)");
  cl.option("--live", a.live_target, "HOST:PORT", "also send the track as CoT events to HOST:PORT");
  cl.option("--origin", a.origin_text, "LAT,LON[,ALT]",
            "the site origin LAT,LON[,ALT] in deg, deg, m (for --live)");
  cl.option("--speedup", a.speedup_text, "X",
            "with --live: play X times faster than real time (>= 1)");
  cl.flag("-q,--quiet", a.quiet, "no summary");
  if (const std::optional<int> done = cl.parse(argc, argv)) return done;
  return apply_replay_options(cl, text, a.o);
}

/// --live: the track rows also sent as Cursor-on-Target events. An exit code when it cannot be.
std::optional<int> open_live(const CommandLine& cl, const ReplayArgs& a, app::TrackSink* writer,
                             std::optional<LiveFeed>& live) {
  LiveOptions lo;
  lo.target = a.live_target;
  std::string e;
  if (a.origin_text.empty() || !exports::parse_origin(a.origin_text, lo.origin, e)) {
    return cl.usage_error("--live needs --origin LAT,LON[,ALT] (the site origin)" +
                          (e.empty() ? e : ": " + e));
  }
  if (!a.speedup_text.empty() &&
      (!base::parse_double(a.speedup_text, lo.speedup) || lo.speedup < 1.0))
    return cl.usage_error("--speedup expects a number >= 1");
  live.emplace(lo, writer);
  if (!live->open(&e)) return cl.input_error(e);
  return std::nullopt;
}

}  // namespace

int cmd_replay(int argc, char** argv) {
  ReplayArgs a;
  CommandLine cl("replay", kDescription);
  if (const std::optional<int> done = parse_replay_args(argc, argv, cl, a)) return *done;
  ReplayOptions& o = a.o;
  base::OutputFile track, att;
  std::string err;
  if (!track.open(a.track_path, &err) || (!a.att_path.empty() && !att.open(a.att_path, &err)))
    return cl.input_error(err);
  o.progress = !a.quiet && !track.on_stdout() && isatty(STDOUT_FILENO);
  app::CsvTrackWriter writer(track.get(), att.get());
  app::TrackSink* sink = &writer;
  std::optional<LiveFeed> live;
  if (!a.live_target.empty()) {
    if (const std::optional<int> failed = open_live(cl, a, &writer, live)) return *failed;
    sink = &*live;
  }
  ReplayResult res;
  const int rc = run_replay(o, sink, &res, &err);
  const int out_rc = rc != kExitOk ? rc : finish_replay(o, res, a.quiet, writer, track, att, &err);
  if (out_rc != kExitOk) {
    if (!err.empty()) cl.input_error(err);
    if (res.ulog_created) base::remove_partial_output(o.ulog_path);
    return out_rc;
  }
  track.keep();
  att.keep();
  return kExitOk;
}

}  // namespace hips::cli
