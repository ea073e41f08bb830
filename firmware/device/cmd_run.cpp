#include "firmware/device/cmd_run.hpp"

#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "base/command_line.hpp"
#include "base/text_writer.hpp"
#include "drivers/imu/imu_unit.hpp"
#include "firmware/app/nav_setup.hpp"
#include "firmware/app/track.hpp"
#include "firmware/device/board.hpp"
#include "firmware/device/device_config.hpp"
#include "firmware/device/device_loop.hpp"
#include "firmware/device/realtime.hpp"
#include "firmware/device/udp_retry.hpp"
#include "firmware/version.hpp"
#include "hal/linux/serial/termios_stream.hpp"

namespace hips::device {
namespace {

volatile std::sig_atomic_t g_stop = 0;
extern "C" void on_stop_signal(int) { g_stop = 1; }

using base::kExitInput;
using base::kExitOk;

constexpr const char* kDescription =
    "Runs the unit: IMU loop, recording, track, pose stream (docs/device.md).";
constexpr base::Range kSimSpeed{
    "simulation speed", 0.0, 1e6, false, "", "1 = real time, 0 = as fast as possible"};

/// Every digit of v ("%.17g"): the text reads back to the same double, so a replay of the
/// recording uses the very values the unit ran with.
std::string exact_text(double v) { return base::format_string("%.17g", v); }

int fail(const std::string& why) {
  std::fprintf(stderr, "hips run: %s\n", why.c_str());
  return kExitInput;
}

/// The command line of `hips run`.
struct RunArgs {
  std::string config_path, log_dir, sim_path;
  double sim_speed = 1.0;
  bool no_rt = false, no_resume = false;
};

/// Parses the command line into `a`; an exit code when the command ends here (help, usage error).
std::optional<int> parse_args(int argc, char** argv, RunArgs& a) {
  base::CommandLine cl("run", kDescription);
  cl.option("--config", a.config_path, "FILE", "the unit's configuration (TOML)")->required();
  cl.option("--log-dir", a.log_dir, "DIR", "where recordings and tracks go");
  cl.option("--simulate", a.sim_path, "RECORDING",
            "feed RECORDING (- for stdin) through the simulated LSM6DSOX/LIS3MDL, not the buses");
  cl.number("--sim-speed", a.sim_speed, kSimSpeed, "1 = real time, 0 = as fast as possible");
  cl.flag("--no-realtime", a.no_rt, "no real-time scheduling or memory locking");
  cl.flag("--no-resume", a.no_resume, "start from the configured pose, not the saved state");
  if (const std::optional<int> done = cl.parse(argc, argv)) return done;
  if (!a.sim_path.empty()) a.sim_path = base::input_path(a.sim_path);
  return std::nullopt;
}

/// The mission's last line on stderr (the journal under systemd).
void print_summary(uint64_t ticks, const LoopHealth& h, BackgroundIo& io) {
  std::fprintf(stderr,
               "hips run: stopped%s after %llu ticks: %llu IMU samples, %llu missed in %llu gaps, "
               "%llu overruns, %llu tags; recording %s: %llu rows, %llu lost, %llu write errors; "
               "%llu state saves, %llu errors\n",
               g_stop ? " by signal" : "", static_cast<unsigned long long>(ticks),
               static_cast<unsigned long long>(h.samples),
               static_cast<unsigned long long>(h.missed), static_cast<unsigned long long>(h.gaps),
               static_cast<unsigned long long>(h.overruns), static_cast<unsigned long long>(h.tags),
               io.recording().path().c_str(),
               static_cast<unsigned long long>(io.recording().stats().rows.load()),
               static_cast<unsigned long long>(io.recording().stats().overflow_rows.load()),
               static_cast<unsigned long long>(io.recording().stats().write_errors.load()),
               static_cast<unsigned long long>(io.state_writes()),
               static_cast<unsigned long long>(io.state_errors()));
}

void install_stop_handlers() {
  // Before anything else: a SIGTERM during start-up also ends in a clean (if short) mission.
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;  // no SA_RESTART: a blocking wait returns at once
  ::sigaction(SIGTERM, &sa, nullptr);
  ::sigaction(SIGINT, &sa, nullptr);
  std::signal(SIGPIPE, SIG_IGN);
}

/// The configuration file, with --log-dir in place of its log folder. False with *err.
bool load_run_config(const RunArgs& a, UnitConfig& uc, std::string* err) {
  if (!load_unit_config(a.config_path, uc, err)) return false;
  DeviceConfig& dc = uc.device;
  if (!a.log_dir.empty()) {
    const bool default_state = dc.state_file == dc.log_dir + "/state.txt";
    dc.log_dir = a.log_dir;
    if (default_state) dc.state_file = a.log_dir + "/state.txt";
  }
  return true;
}

LoopSettings loop_settings(const DeviceConfig& dc) {
  LoopSettings ls;
  ls.unit_id = dc.unit_id;
  ls.imu_rate_hz = dc.imu_odr_hz;
  ls.pose_rate_hz = dc.pose_rate_hz;
  ls.health_period_us = static_cast<int64_t>(dc.health_period_s * 1e6);
  ls.state_period_us = static_cast<int64_t>(dc.state_period_s * 1e6);
  ls.watchdog_imu_timeout_us = static_cast<int64_t>(dc.watchdog_imu_timeout_s * 1e6);
  return ls;
}

/// Restart: resume from the saved pose, its uncertainty grown by the time the unit was down.
/// Returns the recording the saved pose came from (empty: not resumed).
std::string resume_from_state(const DeviceConfig& dc, app::Pipeline& p, LoopSettings& ls) {
  std::string serr;
  if (auto saved = load_pose(dc.state_file, &serr)) {
    const ResumeDecision d =
        decide_resume(*saved, wall_clock_ns(), {dc.walk_speed_mps, dc.max_downtime_s});
    std::fprintf(stderr, "hips run: %s\n", d.why.c_str());
    if (!d.resume) return "";
    app::StartPose start;
    start.p = Vec2(saved->x, saved->y);
    if (saved->heading_valid) start.heading_rad = saved->heading_deg * kDegToRad;
    start.sigma_m = d.sigma_m;
    p.start_at(start, d.sigma_m);
    ls.resumed = true;
    return saved->recording;
  }
  if (errno != ENOENT) std::fprintf(stderr, "hips run: not resuming: %s\n", serr.c_str());
  return "";
}

/// The board: the simulated chips with --simulate, else the Linux buses. nullptr with *err.
std::unique_ptr<Board> open_board(const RunArgs& a, const DeviceConfig& dc,
                                  SimulatedBoardMaker simulated, std::string* err) {
  if (a.sim_path.empty()) return open_linux_board(dc, err);
  if (!simulated) {
    *err = "--simulate: this program has no simulated board";
    return nullptr;
  }
  return simulated(a.sim_path, a.sim_speed, dc, err);
}

/// The IMU chips' drivers over the board, as one unit.
struct Chips {
  Chips(const DeviceConfig& dc, Board& board)
      : lsm(board.imu_bus(), board.clock(), lsm_config(dc)) {
    if (board.mag_bus() && dc.mag_enabled) lis.emplace(*board.mag_bus(), board.clock());
    unit.emplace(lsm, lis ? &*lis : nullptr, board.imu_data_ready(), board.clock());
    if (lis) unit->set_mag_data_ready(board.mag_data_ready());
  }
  static drivers::imu::Lsm6dsoxConfig lsm_config(const DeviceConfig& dc) {
    int odr_code = 4;
    lsm6dsox_odr_from_hz(dc.imu_odr_hz, &odr_code);
    drivers::imu::Lsm6dsoxConfig c;
    c.odr = static_cast<drivers::imu::lsm6dsox::Odr>(odr_code);
    c.spi_only = dc.imu_bus == "spi";
    c.fifo_watermark_samples = static_cast<uint16_t>(imu_fifo_watermark(dc));
    return c;
  }
  drivers::imu::Lsm6dsox lsm;
  std::optional<drivers::imu::Lis3mdl> lis;
  std::optional<drivers::imu::ImuUnit> unit;  ///< emplaced once lis is
};

/// The new recording's metadata: what a replay needs to reproduce the unit's track.
std::vector<std::pair<std::string, std::string>> recording_metadata(
    const RunArgs& a, const UnitConfig& uc, const app::Pipeline& p, const Board& board,
    const std::string& resumed_from) {
  const app::Config& cfg = uc.app;
  const DeviceConfig& dc = uc.device;
  const app::StartPose& start = p.nav.start;
  std::vector<std::pair<std::string, std::string>> meta = {
      {"device", "hips run, unit " + dc.unit_id + board.description(dc)},
      {"mount",
       cfg.mount_set ? "configured: mount-rpy-deg" : "waist, sensor x forward, z up when standing"},
      {"step-k", exact_text(p.nav.settings.step_k)},
      {"declination-deg", exact_text(p.choice.declination_deg)},
      {"calibration", cfg.calibration_path.empty() ? "none" : cfg.calibration_path},
      {"imu-odr-hz", exact_text(dc.imu_odr_hz)},
      {"config", a.config_path},
      {"version", kVersion}};
  if (const auto& m = cfg.mount_rpy_deg)
    meta.push_back({"mount-rpy-deg",
                    exact_text((*m)[0]) + "," + exact_text((*m)[1]) + "," + exact_text((*m)[2])});
  if (!cfg.tags_path.empty()) meta.push_back({"tags", cfg.tags_path});
  if (!resumed_from.empty()) {
    meta.push_back({"resumed-from", resumed_from});
    meta.push_back(
        {"start", exact_text(start.p.x()) + "," + exact_text(start.p.y()) +
                      (start.heading_rad ? "," + exact_text(*start.heading_rad * kRadToDeg) : "")});
    meta.push_back({"start-sigma-m", exact_text(start.sigma_m)});
  }
  return meta;
}

/// The pose outputs of [output]: UDP, a serial line, Cursor-on-Target. Each retries what it
/// cannot reach (a name that does not resolve yet, an unplugged line): never fatal.
struct PoseOutputs {
  PoseOutputs(const UnitConfig& uc, DeviceLoop& loop) {
    const DeviceConfig& dc = uc.device;
    if (!uc.app.pose_udp.empty()) {
      udp.emplace(uc.app.pose_udp, stderr);
      loop.add_output(&*udp);
    }
    if (!dc.serial.empty()) {
      hal::SerialSettings ss;
      ss.path = dc.serial;
      ss.baud = dc.serial_baud;
      ss.write_timeout_ms = 0;  // never wait for room: a line that does not fit is dropped, counted
      serial = std::make_unique<hal::TermiosStream>(ss);
      if (!serial->reopen())
        std::fprintf(stderr, "hips run: warning: %s: %s (retrying)\n", dc.serial.c_str(),
                     serial->last_error());
      serial_out = std::make_unique<StreamPoseOutput>(*serial);
      loop.add_output(serial_out.get());
    }
    if (!uc.cot.target.empty()) {
      cot = std::make_unique<RetryingCotOutput>(uc.cot, dc.unit_id, dc.pose_rate_hz, stderr);
      loop.add_output(cot.get());
    }
  }
  std::optional<RetryingUdpOutput> udp;
  std::unique_ptr<hal::TermiosStream> serial;
  std::unique_ptr<StreamPoseOutput> serial_out;
  std::unique_ptr<RetryingCotOutput> cot;
};

}  // namespace

int cmd_run(int argc, char** argv, SimulatedBoardMaker simulated) {
  RunArgs a;
  if (const std::optional<int> done = parse_args(argc, argv, a)) return *done;
  install_stop_handlers();
  std::string err;
  UnitConfig uc;
  if (!load_run_config(a, uc, &err)) return fail(err);
  const DeviceConfig& dc = uc.device;
  // The navigator, the tag map and the RFID link as replay builds them
  // (firmware/app/nav_setup.hpp), minus the command line and the metadata (the values used are
  // written into the new recording).
  app::Pipeline p;
  app::PipelineRequest req;
  req.warning_prefix = "hips run: ";
  if (!app::build_pipeline(uc.app, req, p, &err)) return fail(err);
  LoopSettings ls = loop_settings(dc);
  const std::string resumed_from = dc.resume && !a.no_resume ? resume_from_state(dc, p, ls) : "";

  const std::unique_ptr<Board> board = open_board(a, dc, simulated, &err);
  if (!board) return fail(err);
  Chips chips(dc, *board);
  const hal::Status ist = chips.unit->init();
  if (ist != hal::Status::kOk)  // not fatal: the unit retries with backoff, the loop counts it
    std::fprintf(stderr, "hips run: warning: IMU init: %s (retrying in the loop)\n",
                 hal::to_string(ist));
  if (!board->open_reader(dc, !uc.app.tags_path.empty(), &err))
    return fail(a.config_path + ": reader: " + err);

  // Logs (a new recording every start, never an overwrite, and the track): written by the I/O
  // thread, which creates the folder and the files when the first row arrives and rides a
  // failing disk through (retries with back-off, reports).
  BackgroundIo io(true, nullptr, stderr);
  io.set_logs({dc.log_dir, dc.unit_id, recording_metadata(a, uc, p, *board, resumed_from), dc.track,
               dc.log_policy});
  io.set_state_target(dc.state_file, dc.unit_id);
  io.start();
  std::optional<ChannelTrackSink> track;
  if (io.track()) track.emplace(*io.track());

  DeviceLoop loop(ls, p.nav, *chips.unit, board->clock());
  loop.set_io(&io);
  if (track) loop.set_track(&*track);
  if (TickHook* hook = board->tick_hook()) loop.set_hook(hook);
  if (drivers::rfid::TagReader* reader = board->tag_reader()) loop.set_reader(reader, false);
  PoseOutputs outputs(uc, loop);
  SdNotifier notifier;
  loop.set_notifier(&notifier);

  if (dc.realtime && !a.no_rt) {
    const RealtimeResult rt = setup_realtime(dc.rt_priority);
    if (!rt.warnings.empty()) std::fprintf(stderr, "hips run: warning: %s", rt.warnings.c_str());
  }
  const uint64_t ticks = loop.run(&g_stop);
  board->stop_reader();
  print_summary(ticks, loop.health(), io);
  return kExitOk;
}

}  // namespace hips::device
