#include "firmware/device/cmd_run.hpp"

#include <sys/stat.h>

#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "drivers/imu/imu_unit.hpp"
#include "drivers/imu/sim/sim_imu_rig.hpp"
#include "drivers/rfid/reader_factory.hpp"
#include "drivers/rfid/threaded_tag_reader.hpp"
#include "firmware/app/config.hpp"
#include "firmware/app/nav_setup.hpp"
#include "firmware/app/rfid_link.hpp"
#include "firmware/app/track.hpp"
#include "firmware/calibration/calibration_file.hpp"
#include "firmware/device/device_config.hpp"
#include "firmware/device/device_loop.hpp"
#include "firmware/device/realtime.hpp"
#include "firmware/device/sim_feed.hpp"
#include "firmware/device/udp_retry.hpp"
#include "firmware/rfid/tag_map.hpp"
#include "firmware/version.hpp"
#include "hal/linux/serial/reader_stream.hpp"
#include "hal/linux/serial/termios_stream.hpp"
#include "hal/playback/recording_reader.hpp"
#if HIPS_DEVICE_LINUX_BUS
#include "hal/linux/bus/i2c_register_bus.hpp"
#include "hal/linux/bus/spi_register_bus.hpp"
#if HIPS_HAVE_GPIOD
#include "hal/linux/bus/gpiod_data_ready.hpp"
#endif
#endif

namespace hips::device {
namespace {

volatile std::sig_atomic_t g_stop = 0;
extern "C" void on_stop_signal(int) { g_stop = 1; }

constexpr int kExitOk = 0, kExitInput = 1, kExitUsage = 2;

void usage(std::FILE* f) {
  std::fputs(
      "usage: hips run --config FILE [--log-dir DIR] [--simulate RECORDING [--sim-speed X]]\n"
      "                [--no-realtime] [--no-resume]\n"
      "Runs the unit: IMU loop, recording, track, pose stream (docs/device.md).\n"
      "  --simulate REC  feed REC through the simulated LSM6DSOX/LIS3MDL instead of the buses\n"
      "  --sim-speed X   1 = real time, 0 = as fast as possible (default 1)\n",
      f);
}

bool opt(int argc, char** argv, int& i, const char* name, std::string& out) {
  const std::size_t n = std::strlen(name);
  if (!std::strcmp(argv[i], name)) {
    if (i + 1 >= argc) return false;
    out = argv[++i];
    return true;
  }
  if (!std::strncmp(argv[i], name, n) && argv[i][n] == '=') {
    out = argv[i] + n + 1;
    return true;
  }
  return false;
}

std::string g17(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

int fail(const std::string& why, int code = kExitInput) {
  std::fprintf(stderr, "hips run: %s\n", why.c_str());
  return code;
}

/// The command line of `hips run`.
struct RunArgs {
  std::string config_path, log_dir, sim_path;
  double sim_speed = 1.0;
  bool no_rt = false, no_resume = false;
};

/// Parses the command line into `a`; an exit code when the command ends here (help, usage error).
std::optional<int> parse_args(int argc, char** argv, RunArgs& a) {
  std::string sim_speed_s = "1";
  for (int i = 1; i < argc; ++i) {
    std::string v;
    if (!std::strcmp(argv[i], "-h") || !std::strcmp(argv[i], "--help")) {
      usage(stdout);
      return kExitOk;
    } else if (opt(argc, argv, i, "--config", v)) {
      a.config_path = v;
    } else if (opt(argc, argv, i, "--log-dir", v)) {
      a.log_dir = v;
    } else if (opt(argc, argv, i, "--simulate", v)) {
      a.sim_path = v;
    } else if (opt(argc, argv, i, "--sim-speed", v)) {
      sim_speed_s = v;
    } else if (!std::strcmp(argv[i], "--no-realtime")) {
      a.no_rt = true;
    } else if (!std::strcmp(argv[i], "--no-resume")) {
      a.no_resume = true;
    } else {
      usage(stderr);
      return fail(std::string("unknown argument '") + argv[i] + "'", kExitUsage);
    }
  }
  if (a.config_path.empty()) {
    usage(stderr);
    return fail("--config is required", kExitUsage);
  }
  char* end = nullptr;
  a.sim_speed = std::strtod(sim_speed_s.c_str(), &end);
  if (!end || *end || a.sim_speed < 0) return fail("--sim-speed: expected a number >= 0", kExitUsage);
  return std::nullopt;
}

/// The mission's last line on stderr (the journal under systemd).
void print_summary(uint64_t ticks, const LoopHealth& h, BackgroundIo& io) {
  std::fprintf(stderr,
               "hips run: stopped%s after %llu ticks: %llu IMU samples, %llu missed in %llu gaps, "
               "%llu overruns, %llu tags; recording %s: %llu rows, %llu lost, %llu write errors; "
               "%llu state saves, %llu errors\n",
               g_stop ? " by signal" : "", static_cast<unsigned long long>(ticks),
               static_cast<unsigned long long>(h.samples), static_cast<unsigned long long>(h.missed),
               static_cast<unsigned long long>(h.gaps), static_cast<unsigned long long>(h.overruns),
               static_cast<unsigned long long>(h.tags), io.recording().path().c_str(),
               static_cast<unsigned long long>(io.recording().stats().rows.load()),
               static_cast<unsigned long long>(io.recording().stats().overflow_rows.load()),
               static_cast<unsigned long long>(io.recording().stats().write_errors.load()),
               static_cast<unsigned long long>(io.state_writes()),
               static_cast<unsigned long long>(io.state_errors()));
}

#if HIPS_DEVICE_LINUX_BUS
/// The unit's chips on Linux: their buses and data-ready lines.
struct LinuxImu {
  std::unique_ptr<hal::RegisterBus> lsm_bus, lis_bus;
  std::unique_ptr<hal::DataReadyLine> drdy, mag_drdy;
};

/// A data-ready line (`what` names its keys), or nullptr after a warning saying what the unit
/// does without it (`instead`): a line that cannot be opened degrades the unit, never stops it.
std::unique_ptr<hal::DataReadyLine> open_data_ready(const char* what, const std::string& chip, int line,
                                                    const char* consumer, const char* instead) {
  if (line < 0) return nullptr;
#if HIPS_HAVE_GPIOD
  auto g = std::make_unique<hal::linux_bus::GpiodDataReady>();
  const hal::Status s = g->open(chip.c_str(), static_cast<unsigned>(line), consumer);
  if (s == hal::Status::kOk) return g;
  std::fprintf(stderr, "hips run: warning: %s: %s line %d: cannot open (%s: %s), %s\n", what, chip.c_str(),
               line, hal::to_string(s), std::strerror(g->stats().last_errno), instead);
#else
  (void)consumer;
  std::fprintf(stderr, "hips run: warning: %s: %s line %d: built without libgpiod, %s\n", what, chip.c_str(),
               line, instead);
#endif
  return nullptr;
}

/// One chip's bus: i2c-dev at its address, or its own spidev node. nullptr with *err naming the
/// device when it cannot be opened.
std::unique_ptr<hal::RegisterBus> open_chip_bus(const DeviceConfig& dc, bool mag, std::string* err) {
  using namespace hal::linux_bus;
  const std::string& dev = mag ? dc.mag_device : dc.imu_device;
  const bool spi = dc.imu_bus == "spi";
  hal::Status s = hal::Status::kNotReady;
  std::unique_ptr<hal::RegisterBus> bus;
  if (!spi) {
    const auto addr = static_cast<uint16_t>(mag ? dc.mag_address : dc.imu_address);
    auto b = std::make_unique<I2cRegisterBus>(addr, mag ? hal::address_policy::kLis3mdlI2c
                                                        : hal::address_policy::kLsm6dsoxI2c);
    s = b->open(dev.c_str());
    bus = std::move(b);
  } else {
    SpiSettings ss;
    ss.speed_hz = static_cast<uint32_t>(dc.imu_spi_hz);
    auto b = std::make_unique<SpiRegisterBus>(mag ? hal::address_policy::kLis3mdlSpi
                                                  : hal::address_policy::kLsm6dsoxSpi, ss);
    s = b->open(dev.c_str());
    bus = std::move(b);
  }
  if (s == hal::Status::kOk) return bus;
  *err = dev + ": cannot open " + (mag ? "the magnetometer" : "the IMU") + (spi ? " SPI device" : " bus");
  return nullptr;
}

/// Opens the lines (a warning each when one fails), then the buses (false with *err when one
/// fails: the unit cannot run without them).
bool open_linux_imu(const DeviceConfig& dc, LinuxImu& out, std::string* err) {
  out.drdy = open_data_ready("imu.drdy", dc.drdy_chip, dc.drdy_line, "hips-imu-drdy", "polling the FIFO instead");
  if (dc.mag_enabled)
    out.mag_drdy = open_data_ready("mag.drdy", dc.mag_drdy_chip, dc.mag_drdy_line, "hips-mag-drdy",
                                   "magnetometer samples stamped at read time");
  out.lsm_bus = open_chip_bus(dc, false, err);
  if (!out.lsm_bus) return false;
  if (!dc.mag_enabled) return true;
  out.lis_bus = open_chip_bus(dc, true, err);
  return out.lis_bus != nullptr;
}
#endif

}  // namespace

int cmd_run(int argc, char** argv) {
  RunArgs a;
  if (const std::optional<int> done = parse_args(argc, argv, a)) return *done;
  const std::string& config_path = a.config_path;
  const std::string& log_dir = a.log_dir;
  const std::string& sim_path = a.sim_path;
  const double sim_speed = a.sim_speed;
  const bool no_rt = a.no_rt, no_resume = a.no_resume;

  // Handlers first: a SIGTERM during start-up also ends in a clean (if short) mission.
  struct sigaction sa{};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;  // no SA_RESTART: a blocking wait returns at once
  ::sigaction(SIGTERM, &sa, nullptr);
  ::sigaction(SIGINT, &sa, nullptr);
  std::signal(SIGPIPE, SIG_IGN);

  std::string err;
  UnitConfig unit_cfg;
  if (!load_unit_config(config_path, unit_cfg, &err)) return fail(err);
  const app::Config& cfg = unit_cfg.app;
  DeviceConfig& dc = unit_cfg.device;
  const exports::CotOutputSettings& cot = unit_cfg.cot;
  if (!log_dir.empty()) {
    const bool default_state = dc.state_file == dc.log_dir + "/state.txt";
    dc.log_dir = log_dir;
    if (default_state) dc.state_file = log_dir + "/state.txt";
  }

  // The navigator: the precedence replay uses too (firmware/app/nav_setup.hpp), minus the
  // command line and the metadata (the values used are written into the new recording).
  NavSetup nav;
  calib::Calibration calibration;
  if (!cfg.calibration_path.empty()) {
    if (!calib::read_calibration(cfg.calibration_path, &calibration, &err)) return fail(err);
    nav.calibration = calibration;
  }
  const app::NavChoice choice = app::choose_navigator(cfg, calibration);
  nav.settings = choice.settings;
  const double decl = choice.declination_deg;
  nav.kind = cfg.attitude;
  nav.q_bs = choice.q_bs;

  rfid::TagMap map;
  std::optional<app::RfidLink> link;
  if (!cfg.tags_path.empty()) {
    std::vector<std::string> warnings;
    if (!rfid::load_tag_map(cfg.tags_path, map, &err, &warnings)) return fail(err);
    for (const auto& w : warnings) std::fprintf(stderr, "hips run: %s\n", w.c_str());
    link.emplace(map, app::unit_rfid_config());
    nav.corrector = &*link;
  }

  // Restart: resume from the saved pose, its uncertainty grown by the time the unit was down.
  LoopSettings ls;
  std::string resumed_from;
  if (dc.resume && !no_resume) {
    std::string serr;
    if (auto saved = load_pose(dc.state_file, &serr)) {
      const ResumeDecision d = decide_resume(*saved, wall_clock_ns(), {dc.walk_speed_mps, dc.max_downtime_s});
      std::fprintf(stderr, "hips run: %s\n", d.why.c_str());
      if (d.resume) {
        nav.start.p = Vec2(saved->x, saved->y);
        if (saved->heading_valid) nav.start.heading_rad = saved->heading_deg * kDegToRad;
        nav.start.sigma_m = d.sigma_m;
        if (link) link->seed(nav.start.p, d.sigma_m);
        ls.resumed = true;
        resumed_from = saved->recording;
      }
    } else if (errno != ENOENT) {
      std::fprintf(stderr, "hips run: not resuming: %s\n", serr.c_str());
    }
  }

  ls.unit_id = dc.unit_id;
  ls.imu_rate_hz = dc.imu_odr_hz;
  ls.pose_rate_hz = dc.pose_rate_hz;
  ls.health_period_us = static_cast<int64_t>(dc.health_period_s * 1e6);
  ls.state_period_us = static_cast<int64_t>(dc.state_period_s * 1e6);
  ls.watchdog_imu_timeout_us = static_cast<int64_t>(dc.watchdog_imu_timeout_s * 1e6);

  // IMU: the Linux buses, or the simulated chips fed from a recording.
  int odr_code = 4;
  lsm6dsox_odr_from_hz(dc.imu_odr_hz, &odr_code);
  drivers::imu::Lsm6dsoxConfig lcfg;
  lcfg.odr = static_cast<drivers::imu::lsm6dsox::Odr>(odr_code);
  lcfg.spi_only = dc.imu_bus == "spi";
  lcfg.fifo_watermark_samples = static_cast<uint16_t>(imu_fifo_watermark(dc));
  std::unique_ptr<drivers::imu::sim::SimImuRig> rig;
  std::unique_ptr<hal::RecordingReader> sim_rec;
  std::unique_ptr<SimFeed> feed;
#if HIPS_DEVICE_LINUX_BUS
  LinuxImu linux_imu;
#endif
  std::unique_ptr<drivers::imu::Timebase> tb;
  drivers::imu::Timebase* clock = nullptr;
  if (!sim_path.empty()) {
    sim_rec = std::make_unique<hal::RecordingReader>(sim_path, stderr);
    if (!sim_rec->ok()) return fail(sim_rec->error());
    rig = std::make_unique<drivers::imu::sim::SimImuRig>(hal::BusKind::kI2c, 1'000'000'000);
    rig->lsm.set_logging(false);
    rig->lis.set_logging(false);
    feed = std::make_unique<SimFeed>(*sim_rec, *rig, sim_speed);
    clock = &rig->clock;
  } else {
#if HIPS_DEVICE_LINUX_BUS
    if (!open_linux_imu(dc, linux_imu, &err)) return fail(err);
    tb = std::make_unique<drivers::imu::SystemTimebase>();
    clock = tb.get();
#else
    return fail("this build has no Linux bus support (HIPS_WITH_LINUX_HAL=OFF): use --simulate");
#endif
  }
  hal::RegisterBus* lb = nullptr;
  hal::RegisterBus* mb = nullptr;
  hal::DataReadyLine* line = nullptr;
  hal::DataReadyLine* mag_line = nullptr;
  if (rig) {
    // The simulated chips' lines: INT1 always, the LIS3MDL's DRDY where the configuration wires it.
    lb = &rig->lsm_bus;
    mb = &rig->lis_bus;
    line = &rig->int1;
    if (dc.mag_drdy_line >= 0) mag_line = &rig->mag_drdy;
  } else {
#if HIPS_DEVICE_LINUX_BUS
    lb = linux_imu.lsm_bus.get();
    mb = linux_imu.lis_bus.get();
    line = linux_imu.drdy.get();
    mag_line = linux_imu.mag_drdy.get();
#endif
  }
  drivers::imu::Lsm6dsox lsm(*lb, *clock, lcfg);
  std::optional<drivers::imu::Lis3mdl> lis;
  if (mb && dc.mag_enabled) lis.emplace(*mb, *clock);
  drivers::imu::ImuUnit unit(lsm, lis ? &*lis : nullptr, line, *clock);
  if (lis) unit.set_mag_data_ready(mag_line);
  const hal::Status ist = unit.init();
  if (ist != hal::Status::kOk)  // not fatal: the unit retries with backoff, the loop counts it
    std::fprintf(stderr, "hips run: warning: IMU init: %s (retrying in the loop)\n", hal::to_string(ist));

  // Reader: its own I/O thread; the loop only pops reads.
  std::unique_ptr<readers::ThreadedTagReader> reader;
  auto clock_us = [clock] { return clock->now_ns() / 1000; };
  if (dc.reader_enabled && !feed) {
    auto stream = hal::make_reader_stream(dc.reader.protocol, dc.reader_device, dc.reader_baud, err);
    if (!stream) return fail(config_path + ": reader: " + err);
    auto inner = readers::make_tag_reader(dc.reader, std::move(stream), clock_us, err);
    if (!inner) return fail(config_path + ": reader: " + err);
    reader = std::make_unique<readers::ThreadedTagReader>(std::move(inner), clock_us);
    reader->start();
  }

  // Recording (a new file every start, never an overwrite) and track.
  std::vector<std::pair<std::string, std::string>> meta = {
      {"device", std::string("hips run, unit ") + dc.unit_id + (feed ? " (simulated chips: " + sim_path + ")" : ", LSM6DSOX + LIS3MDL on " + dc.imu_device)},
      {"mount", cfg.mount_set ? "configured: mount-rpy-deg" : "waist, sensor x forward, z up when standing"},
      {"step-k", g17(nav.settings.step_k)},
      {"declination-deg", g17(decl)},
      {"calibration", cfg.calibration_path.empty() ? "none" : cfg.calibration_path},
      {"imu-odr-hz", g17(dc.imu_odr_hz)},
      {"config", config_path},
      {"version", kVersion}};
  if (cfg.mount_rpy_deg)
    meta.push_back({"mount-rpy-deg", g17((*cfg.mount_rpy_deg)[0]) + "," + g17((*cfg.mount_rpy_deg)[1]) + "," + g17((*cfg.mount_rpy_deg)[2])});
  if (!cfg.tags_path.empty()) meta.push_back({"tags", cfg.tags_path});
  if (ls.resumed) {
    meta.push_back({"resumed-from", resumed_from});
    meta.push_back({"start", g17(nav.start.p.x()) + "," + g17(nav.start.p.y()) +
                                 (nav.start.heading_rad ? "," + g17(*nav.start.heading_rad * kRadToDeg) : "")});
    meta.push_back({"start-sigma-m", g17(nav.start.sigma_m)});
  }
  // Logs: written by the I/O thread, which creates the folder and the files when the first
  // row arrives and rides a failing disk through (retries with back-off, reports).
  BackgroundIo io(true, nullptr, stderr);
  io.set_logs({dc.log_dir, dc.unit_id, meta, dc.track, dc.log_policy});
  io.set_state_target(dc.state_file, dc.unit_id);
  io.start();
  std::optional<ChannelTrackSink> track;
  if (io.track()) track.emplace(*io.track());

  DeviceLoop loop(ls, nav, unit, *clock);
  loop.set_io(&io);
  if (track) loop.set_track(&*track);
  if (feed) {
    loop.set_hook(feed.get());
    if (!cfg.tags_path.empty()) loop.set_reader(feed.get(), false);
  } else if (reader) {
    loop.set_reader(reader.get(), false);
  }
  // A bad or unreachable address is retried (its own thread resolves the name), not fatal.
  std::optional<RetryingUdpOutput> udp;
  if (!cfg.pose_udp.empty()) {
    udp.emplace(cfg.pose_udp, stderr);
    loop.add_output(&*udp);
  }
  std::unique_ptr<hal::TermiosStream> serial;
  std::unique_ptr<StreamPoseOutput> serial_out;
  if (!dc.serial.empty()) {
    hal::SerialSettings ss;
    ss.path = dc.serial;
    ss.baud = dc.serial_baud;
    ss.write_timeout_ms = 0;  // never wait for room: a line that does not fit is dropped, counted
    serial = std::make_unique<hal::TermiosStream>(ss);
    if (!serial->reopen())
      std::fprintf(stderr, "hips run: warning: %s: %s (retrying)\n", dc.serial.c_str(), serial->last_error());
    serial_out = std::make_unique<StreamPoseOutput>(*serial);
    loop.add_output(serial_out.get());
  }
  // An unreachable TAK server or a name that does not resolve yet is retried, not fatal.
  std::unique_ptr<RetryingCotOutput> cot_out;
  if (!cot.target.empty()) {
    cot_out = std::make_unique<RetryingCotOutput>(cot, dc.unit_id, dc.pose_rate_hz, stderr);
    loop.add_output(cot_out.get());
  }
  SdNotifier notifier;
  loop.set_notifier(&notifier);


  if (dc.realtime && !no_rt) {
    const RealtimeResult rt = setup_realtime(dc.rt_priority);
    if (!rt.warnings.empty()) std::fprintf(stderr, "hips run: warning: %s", rt.warnings.c_str());
  }
  const uint64_t ticks = loop.run(&g_stop);
  if (reader) reader->stop();
  print_summary(ticks, loop.health(), io);
  return kExitOk;
}

}  // namespace hips::device
