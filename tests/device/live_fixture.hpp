// The device loop over the simulated chips fed from the bundled walk, shared by the device tests:
// recording -> simulated chips (register level) -> drivers -> DeviceLoop -> BackgroundIo -> logs.
#pragma once

#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <functional>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "drivers/imu/imu_unit.hpp"
#include "drivers/imu/sim/sim_imu_rig.hpp"
#include "firmware/app/rfid_link.hpp"
#include "firmware/app/track.hpp"
#include "firmware/cli/replay_session.hpp"
#include "firmware/device/device_loop.hpp"
#include "firmware/device/recorder.hpp"
#include "firmware/device/sim/sim_board.hpp"
#include "firmware/device/sim/sim_feed.hpp"
#include "firmware/rfid/tag_map.hpp"
#include "hal/playback/recording_reader.hpp"
#include "tests/support/scratch.hpp"

namespace hips::device::test_support {

inline const std::string kRecording = std::string(HIPS_SOURCE_DIR) + "/data/bundled/recording.csv";
inline const std::string kTags = std::string(HIPS_SOURCE_DIR) + "/data/bundled/tags.csv";

/// Calls `fn(tick)` before the SimFeed (fault injection, checks) and ends after max_ticks.
class FaultHook final : public TickHook {
 public:
  FaultHook(sim::SimFeed& f, std::function<void(long)> fn, long max_ticks)
      : feed_(f), fn_(std::move(fn)), max_(max_ticks) {}
  bool before_tick() override {
    if (max_ > 0 && k_ >= max_) return false;
    if (fn_) fn_(k_);
    ++k_;
    return feed_.before_tick();
  }
  long k() const { return k_; }

 private:
  sim::SimFeed& feed_;
  std::function<void(long)> fn_;
  long max_;
  long k_ = 0;
};

/// How a Live run logs (defaults: inline I/O on the real file system, the folder given).
struct LiveLogs {
  LogFs* fs = nullptr;
  bool threaded = false;
  std::FILE* journal = nullptr;
  LogPolicy policy{};
  std::string dir;  ///< empty: the test's folder
};

/// One live run: recording -> simulated chips -> drivers -> DeviceLoop -> log + track files.
struct Live {
  hal::RecordingReader src;
  drivers::imu::sim::SimImuRig rig{hal::BusKind::kI2c, 1'000'000'000};
  drivers::imu::Lsm6dsox lsm{rig.lsm_bus, rig.clock};
  drivers::imu::Lis3mdl lis{rig.lis_bus, rig.clock};
  drivers::imu::ImuUnit unit{lsm, &lis, &rig.int1, rig.clock};
  sim::SimFeed feed{src, rig};
  BackgroundIo io;
  std::optional<ChannelTrackSink> track;
  rfid::TagMap map;
  std::optional<app::RfidLink> link;
  std::unique_ptr<FaultHook> hook;
  std::unique_ptr<DeviceLoop> loop;
  std::string dir;

  Live(const std::string& d, bool tags, LoopSettings ls = {}, std::function<void(long)> fn = {},
       long max_ticks = 0, const app::StartPose& start = {}, const LiveLogs& logs = {})
      : src(kRecording, nullptr),
        io(logs.threaded, logs.fs, logs.journal),
        dir(logs.dir.empty() ? d : logs.dir) {
    rig.lsm.set_logging(false);
    rig.lis.set_logging(false);
    EXPECT_EQ(unit.init(), hal::Status::kOk);
    NavSetup nav;
    nav.settings.step_k = nav.settings.step.k_default;
    nav.start = start;
    std::string err;
    if (tags) {
      EXPECT_TRUE(rfid::load_tag_map(kTags, map, &err, nullptr)) << err;
      link.emplace(map, app::unit_rfid_config());  // as app::build_pipeline makes it
      nav.corrector = &*link;
    }
    char k[40];
    std::snprintf(k, sizeof k, "%.17g", nav.settings.step_k);
    const std::vector<std::pair<std::string, std::string>> meta = {
        {"device", "tests/device simulated chips"}, {"step-k", k}, {"declination-deg", "0"}};
    io.set_logs({dir, "live", meta, true, logs.policy});
    io.start();
    track.emplace(*io.track());
    loop = std::make_unique<DeviceLoop>(ls, nav, unit, rig.clock);
    hook = std::make_unique<FaultHook>(feed, std::move(fn), max_ticks);
    loop->set_hook(hook.get());
    loop->set_io(&io);
    loop->set_track(&*track);
    loop->set_log(nullptr);
    if (tags) loop->set_reader(&feed, false);
  }
  std::string rec_path() const { return const_cast<BackgroundIo&>(io).recording().path(); }
  std::string track_path() const { return const_cast<BackgroundIo&>(io).track()->path(); }
  const LogStats& rec_stats() { return io.recording().stats(); }
};

/// A UDP socket on the loopback (IPv4 or IPv6) at a free port; fd -1 when the family is not
/// available here.
struct UdpReceiver {
  int fd = -1;
  int port = 0;
  explicit UdpReceiver(int family = AF_INET) {
    fd = ::socket(family, SOCK_DGRAM | SOCK_NONBLOCK, 0);
    sockaddr_storage ss{};
    socklen_t len = 0;
    if (family == AF_INET6) {
      auto* a = reinterpret_cast<sockaddr_in6*>(&ss);
      a->sin6_family = AF_INET6;
      a->sin6_addr = in6addr_loopback;
      len = sizeof *a;
    } else {
      auto* a = reinterpret_cast<sockaddr_in*>(&ss);
      a->sin_family = AF_INET;
      a->sin_addr.s_addr = htonl(INADDR_LOOPBACK);
      len = sizeof *a;
    }
    if (fd < 0 || ::bind(fd, reinterpret_cast<sockaddr*>(&ss), len) != 0) {
      if (fd >= 0) ::close(fd);
      fd = -1;
      return;
    }
    ::getsockname(fd, reinterpret_cast<sockaddr*>(&ss), &len);
    port = ntohs(family == AF_INET6 ? reinterpret_cast<sockaddr_in6*>(&ss)->sin6_port
                                    : reinterpret_cast<sockaddr_in*>(&ss)->sin_port);
  }
  ~UdpReceiver() {
    if (fd >= 0) ::close(fd);
  }
  UdpReceiver(const UdpReceiver&) = delete;
  UdpReceiver& operator=(const UdpReceiver&) = delete;
  std::vector<std::string> drain() {
    std::vector<std::string> out;
    char buf[512];
    ssize_t n;
    while ((n = ::recv(fd, buf, sizeof buf, 0)) > 0)
      out.emplace_back(buf, static_cast<std::size_t>(n));
    return out;
  }
};

inline std::string replay_track(const std::string& rec, const std::string& tags,
                                const std::string& out, const std::string& config = "") {
  cli::ReplayOptions o;
  o.recording = rec;
  o.tags_path = tags;
  o.config_path = config;
  o.diag = nullptr;
  std::FILE* f = std::fopen(out.c_str(), "wb");
  EXPECT_NE(f, nullptr);
  int rc = 0;
  std::string err;
  {
    app::CsvTrackWriter w(f, nullptr);
    cli::ReplayResult r;
    rc = cli::run_replay(o, &w, &r, &err);
  }
  std::fclose(f);
  EXPECT_EQ(rc, 0) << err;
  return hips::test::slurp(out);
}

inline long count_lines_with(const std::string& text, const std::string& what) {
  long n = 0;
  std::size_t p = 0;
  while ((p = text.find(what, p)) != std::string::npos) {
    ++n;
    p += what.size();
  }
  return n;
}

inline void collect(const hal::InputEvent& e, void* ctx) {
  static_cast<std::vector<hal::InputEvent>*>(ctx)->push_back(e);
}

inline bool same_event(const hal::InputEvent& a, const hal::InputEvent& b, std::string* why) {
  std::ostringstream os;
  if (a.kind != b.kind || a.t_us() != b.t_us()) {
    os << "kind/time " << static_cast<int>(a.kind) << "@" << a.t_us() << " vs "
       << static_cast<int>(b.kind) << "@" << b.t_us();
  } else if (a.kind == hal::EventKind::kImu &&
             (a.imu.acc != b.imu.acc || a.imu.gyr != b.imu.gyr || a.imu.has_acc != b.imu.has_acc ||
              a.imu.has_gyr != b.imu.has_gyr)) {
    os << "imu values @" << a.t_us();
  } else if (a.kind == hal::EventKind::kMag && a.mag.mag != b.mag.mag) {
    os << "mag values @" << a.t_us();
  } else if (a.kind == hal::EventKind::kTag &&
             (!(a.tag.epc == b.tag.epc) || a.tag.antenna != b.tag.antenna ||
              !(a.tag.rssi_dbm == b.tag.rssi_dbm ||
                (std::isnan(a.tag.rssi_dbm) && std::isnan(b.tag.rssi_dbm))))) {
    os << "tag fields @" << a.t_us() << " rssi " << a.tag.rssi_dbm << " vs " << b.tag.rssi_dbm
       << " antenna " << a.tag.antenna << " vs " << b.tag.antenna;
  } else {
    return true;
  }
  *why = os.str();
  return false;
}

/// `hips run --simulate SIM --sim-speed SPEED` in a child process, its stderr in err_path.
inline pid_t spawn_run(const std::string& config, const std::string& sim, const std::string& speed,
                       const std::string& err_path) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    std::FILE* e = std::freopen(err_path.c_str(), "w", stderr);
    (void)e;
    std::vector<std::string> args = {"run", "--config",    config, "--simulate",
                                     sim,   "--sim-speed", speed,  "--no-realtime"};
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    const int rc = sim::cmd_run(static_cast<int>(args.size()), argv.data());
    std::fflush(stderr);
    ::_exit(rc);
  }
  return pid;
}

inline int wait_exit(pid_t pid) {
  int status = 0;
  EXPECT_EQ(::waitpid(pid, &status, 0), pid);
  EXPECT_TRUE(WIFEXITED(status)) << "status " << status;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace hips::device::test_support
