// The unit rides faults through (issue 11, 13): a stalled writer delays no sample and loses none;
// every logging failure (folder missing or not creatable, read-only, full at start or mid-mission,
// not a folder, a path through a file, an I/O error) leaves navigation and the pose stream
// running, is reported and retried with back-off, and what was logged still replays to the
// track; rotation, retention and the free-space floor; a bad output host; IPv6; a dead IMU for
// 5 minutes; the recording rows for any double.
#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>
#include <utime.h>

#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "firmware/device/cmd_run.hpp"
#include "firmware/device/device_config.hpp"
#include "firmware/device/udp_retry.hpp"
#include "hal/playback/recording_writer.hpp"
#include "tests/device/faulty_fs.hpp"
#include "tests/device/live_fixture.hpp"
#include "tests/device/notify_socket.hpp"

namespace hips::device {
namespace {

using namespace test_support;

/// Counts the sentences the loop hands over (the pose stream).
class CountingOutput final : public PoseOutput {
 public:
  bool send(const char* line, std::size_t) override {
    if (std::strncmp(line, "$HIPSH", 6) != 0) ++poses;
    ++sent_;
    return true;
  }
  const char* name() const override { return "count"; }
  long poses = 0;
};

std::string journal_text(std::FILE* f) {
  std::fflush(f);
  std::rewind(f);
  std::string s;
  char buf[4096];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) s.append(buf, n);
  return s;
}

long files_in(const std::string& dir, const std::string& suffix) {
  std::vector<LogFs::Entry> e;
  PosixLogFs fs;
  if (fs.list(dir, &e) != 0) return 0;
  long n = 0;
  for (const auto& f : e)
    if (f.name.size() >= suffix.size() &&
        f.name.compare(f.name.size() - suffix.size(), suffix.size(), suffix) == 0 &&
        (suffix != ".csv" || f.name.find(".track.") == std::string::npos))
      ++n;
  return n;
}

struct LatencyTap {
  Live* live = nullptr;
  int64_t max_ns = 0;
  long imu = 0;
};

void measure_latency(const hal::InputEvent& e, void* ctx) {
  auto* t = static_cast<LatencyTap*>(ctx);
  if (e.kind != hal::EventKind::kImu) return;
  ++t->imu;
  t->max_ns = std::max(t->max_ns, t->live->rig.clock.now_ns() - e.imu.t_us * 1000);
}

TEST(DeviceLogs, AWriterStalledFor2sLosesNoSampleAndDelaysNone) {
  const std::string d = hips::test::fresh_dir("device_stall");
  FaultyFs fs;
  LiveLogs logs;
  logs.fs = &fs;
  logs.threaded = true;  // the real arrangement: the loop here, the writer on its own thread
  Live* lp = nullptr;
  int64_t stall_from_ns = -1;
  long stall_ticks = 0;
  bool entered = false, released = false;
  Live live(
      d, true, {},
      [&](long k) {
        // Were the loop itself to write, the stall would cost it 2 s of its own time.
        if (k == 0)
          fs.guard_thread(std::this_thread::get_id(),
                          [&] { lp->rig.clock.advance_ns(2'000'000'000); });
        // The stall starts when the writer next writes (it may have nothing to write at tick 1000
        // when it keeps up) and lasts 2 s of loop time. Until then the hook (not the loop: its
        // clock stands still meanwhile) gives the writer thread, which a loaded machine may not
        // schedule for the rest of the run, a few ms of wall time per tick to get there.
        if (k == 1000) fs.stall();
        if (k >= 1000 && !entered && fs.wait_entered(5)) {
          entered = true;  // the writer is now held inside a write
          stall_from_ns = lp->rig.clock.now_ns();
        }
        if (stall_from_ns >= 0 && !released) {
          if (lp->rig.clock.now_ns() - stall_from_ns >= 2'000'000'000) {
            fs.release();  // 2 s of the loop's time later
            released = true;
          } else {
            ++stall_ticks;
          }
        }
      },
      3000, {}, logs);
  lp = &live;
  LatencyTap tap;
  tap.live = &live;
  live.loop->set_event_tap(&measure_latency, &tap);
  live.loop->run(nullptr);
  ASSERT_TRUE(entered) << "the writer never reached a write";
  EXPECT_TRUE(released);
  EXPECT_EQ(fs.calls_from_guarded_thread.load(), 0) << "the loop thread touched the file system";
  EXPECT_GE(stall_ticks, 200);  // ~2 s at 104 Hz went by while the writer was held
  const LoopHealth& h = live.loop->health();
  std::printf(
      "stall: %ld ticks during the 2 s stall, max latency edge->navigator %.3f ms (loop time), "
      "max edge->end of tick %.3f ms\n",
      stall_ticks, static_cast<double>(tap.max_ns) / 1e6,
      static_cast<double>(h.max_latency_ns) / 1e6);
  EXPECT_EQ(h.samples, static_cast<uint64_t>(live.feed.fed_imu()));  // nothing lost
  EXPECT_EQ(tap.imu, live.feed.fed_imu());
  EXPECT_EQ(h.overruns, 0u);
  EXPECT_LE(tap.max_ns, 2'000'000)
      << "a sample reached the navigator more than 2 ms after its time";
  EXPECT_EQ(live.rec_stats().overflow_rows.load(), 0u);
  EXPECT_EQ(live.rec_stats().write_errors.load(), 0u);
  // Everything reached the disk after the stall: the log replays to the unit's track.
  EXPECT_TRUE(hips::test::slurp(live.track_path()) ==
              replay_track(live.rec_path(), kTags, d + "/r.csv"));
}

/// One logging failure: put in at tick 300 (~3 s), taken away at tick 1300 (~13 s).
struct LogFault {
  const char* name;
  std::string subdir;  ///< log folder under the test's folder
  std::function<void(FaultyFs&, const std::string&)> on, off;
  bool at_start;  ///< on() before the first row
  bool one_file;  ///< nothing lost: one file, replays
};

void expect_ridden_through(const LogFault& f) {
  SCOPED_TRACE(f.name);
  const std::string d = hips::test::fresh_dir(std::string("device_logfault_") + f.name);
  const std::string dir = d + "/" + f.subdir;
  FaultyFs fs;
  std::FILE* journal = std::tmpfile();
  ASSERT_NE(journal, nullptr);
  LiveLogs logs;
  logs.fs = &fs;
  logs.journal = journal;
  logs.dir = dir;
  if (f.at_start) f.on(fs, dir);
  Live* lp = nullptr;
  uint32_t flags_during = 0;
  HealthReport health_during;
  long poses_at_on = 0, poses_at_off = 0;
  CountingOutput out;
  LoopSettings ls;
  Live live(
      d, true, ls,
      [&](long k) {
        if (k == 300) {
          if (!f.at_start) f.on(fs, dir);
          poses_at_on = out.poses;
        }
        if (k == 1290) {
          flags_during = lp->loop->current_pose(0).flags;
          health_during = lp->loop->current_health(0);
        }
        if (k == 1300) {
          f.off(fs, dir);
          poses_at_off = out.poses;
        }
      },
      4000, {}, logs);
  lp = &live;
  live.loop->add_output(&out);
  live.loop->run(nullptr);
  const LoopHealth& h = live.loop->health();
  EXPECT_EQ(h.samples, 4000u);               // navigation went on
  EXPECT_GE(poses_at_off - poses_at_on, 9);  // so did the pose stream (1 Hz over ~10 s)
  EXPECT_TRUE(flags_during & kFlagLogStopped) << std::hex << flags_during;
  EXPECT_GT(health_during.log_errors, 0u);
  const std::string j = journal_text(journal);
  EXPECT_NE(j.find("retrying in"), std::string::npos) << j;
  EXPECT_NE(j.find("writing again"), std::string::npos) << j;
  // Back-off: 1, 2, 4, 8 s ... over ~10 s of failure, a handful of attempts, not one per tick.
  EXPECT_LE(live.rec_stats().write_errors.load(), 6u);
  EXPECT_FALSE(live.rec_stats().failing.load());
  EXPECT_EQ(live.rec_stats().overflow_rows.load(), 0u);
  if (f.one_file) {
    EXPECT_EQ(files_in(dir, ".csv"), 1);
    EXPECT_EQ(files_in(dir, ".track.csv"), 1);
    EXPECT_TRUE(hips::test::slurp(live.track_path()) ==
                replay_track(live.rec_path(), kTags, d + "/r.csv"))
        << "the log held in memory during the failure did not replay to the track";
  } else {
    EXPECT_LE(files_in(dir, ".csv"), 3);
  }
  std::fclose(journal);
}

TEST(DeviceLogs, EveryLoggingFailureIsRiddenThroughReportedAndRetried) {
  auto nothing = [](FaultyFs&, const std::string&) {};
  const std::vector<LogFault> faults = {
      {"folder_not_creatable", "logs",
       [](FaultyFs& fs, const std::string&) { fs.mkdir_errno = EACCES; },
       [](FaultyFs& fs, const std::string&) { fs.mkdir_errno = 0; }, true, true},
      {"read_only", "logs", [](FaultyFs& fs, const std::string&) { fs.create_errno = EROFS; },
       [](FaultyFs& fs, const std::string&) { fs.create_errno = 0; }, true, true},
      {"full_at_start", "logs", [](FaultyFs& fs, const std::string&) { fs.space_left = 0; },
       [](FaultyFs& fs, const std::string&) { fs.space_left = -1; }, true, true},
      {"full_mid_mission", "logs", [](FaultyFs& fs, const std::string&) { fs.space_left = 1000; },
       [](FaultyFs& fs, const std::string&) { fs.space_left = -1; }, false, true},
      {"not_a_folder", "logs",
       [](FaultyFs&, const std::string& dir) {
         std::ofstream(dir) << "a file where the folder should be\n";
       },
       [](FaultyFs&, const std::string& dir) { ::unlink(dir.c_str()); }, true, true},
      {"path_through_a_file", "blocker/logs",
       [](FaultyFs&, const std::string& dir) {
         std::ofstream(dir.substr(0, dir.size() - 5)) << "x\n";
       },
       [](FaultyFs&, const std::string& dir) { ::unlink(dir.substr(0, dir.size() - 5).c_str()); },
       true, true},
      {"io_error_mid_mission", "logs",
       [](FaultyFs& fs, const std::string&) { fs.write_errno = EIO; },
       [](FaultyFs& fs, const std::string&) { fs.write_errno = 0; }, false, false},
  };
  for (const auto& f : faults) expect_ridden_through(f);
  (void)nothing;
}

TEST(DeviceLogs, AMissingFolderIsCreated) {
  const std::string d = hips::test::fresh_dir("device_logmissing");
  LiveLogs logs;
  logs.dir = d + "/not/there/yet";
  Live live(d, false, {}, {}, 500, {}, logs);
  live.loop->run(nullptr);
  EXPECT_EQ(files_in(logs.dir, ".csv"), 1);
  EXPECT_EQ(live.rec_stats().write_errors.load(), 0u);
}

TEST(DeviceLogs, NumberedFilesNeverOverwriteAndAreCreatedOnlyForRows) {
  const std::string d = hips::test::fresh_dir("device_numbered");
  std::ofstream(d + "/live-0001.csv") << "first\n";
  {
    Live idle(d, false, {}, [](long) {}, 0, {}, {});
    // No row, no file: finish() before any tick.
    idle.loop->finish();
  }
  EXPECT_EQ(files_in(d, ".csv"), 1);
  Live live(d, false, {}, {}, 300, {}, {});
  live.loop->run(nullptr);
  EXPECT_EQ(live.rec_path(), d + "/live-0002.csv");
  EXPECT_EQ(live.track_path(), d + "/live-0002.track.csv");
  EXPECT_EQ(hips::test::slurp(d + "/live-0001.csv"), "first\n");
}

TEST(DeviceLogs, RotationBySizeContinuesInTheNextNumberRowForRow) {
  const std::string d = hips::test::fresh_dir("device_rotate");
  LiveLogs logs;
  logs.policy.max_file_bytes = 100'000;
  std::vector<hal::InputEvent> fed;
  fed.reserve(8000);
  Live live(d, false, {}, {}, 3000, {}, logs);
  live.loop->set_event_tap(&collect, &fed);
  live.loop->run(nullptr);
  const long parts = files_in(d, ".csv");
  EXPECT_GE(parts, 3);
  // Part n+1 names part n; the parts read one after the other are what the navigator was fed.
  std::size_t i = 0;
  std::string why;
  for (int n = 1; n <= parts; ++n) {
    char name[64];
    std::snprintf(name, sizeof name, "/live-%04d.csv", n);
    hal::RecordingReader r(d + name, nullptr);
    ASSERT_TRUE(r.ok()) << r.error();
    if (n > 1) {
      char prev[64];
      std::snprintf(prev, sizeof prev, "/live-%04d.csv", n - 1);
      ASSERT_NE(r.meta("continues"), nullptr);
      EXPECT_EQ(*r.meta("continues"), d + prev);
    }
    hal::InputEvent e;
    while (r.next(e)) {
      ASSERT_LT(i, fed.size());
      ASSERT_TRUE(same_event(fed[i], e, &why)) << "part " << n << " event " << i << ": " << why;
      ++i;
    }
    EXPECT_EQ(r.stats().rows_bad, 0);
  }
  EXPECT_EQ(i, fed.size());
}

void make_old_log(const std::string& path, int64_t mtime_s) {
  std::ofstream(path) << "old\n";
  utimbuf t{static_cast<time_t>(mtime_s), static_cast<time_t>(mtime_s)};
  ASSERT_EQ(::utime(path.c_str(), &t), 0);
}

TEST(DeviceLogs, RetentionByAgeAndTheFreeSpaceFloor) {
  const std::string d = hips::test::fresh_dir("device_retention");
  FaultyFs fs;
  const int64_t now = fs.now;
  make_old_log(d + "/live-0001.csv", now - 40 * 86400);
  make_old_log(d + "/live-0001.track.csv", now - 40 * 86400);
  make_old_log(d + "/live-0002.csv", now - 2 * 86400);
  make_old_log(d + "/other.csv", now - 400 * 86400);  // not one of the unit's logs
  std::FILE* journal = std::tmpfile();
  LiveLogs logs;
  logs.fs = &fs;
  logs.journal = journal;
  logs.policy.retention_days = 30;
  logs.policy.min_free_bytes = 100 << 20;
  bool young_kept_at_first = false;
  Live* lp = nullptr;
  Live live(
      d, true, {},
      [&](long k) {
        if (k == 300) young_kept_at_first = ::access((d + "/live-0002.csv").c_str(), F_OK) == 0;
        if (k == 400) fs.free = 10 << 20;  // the card fills up (something else wrote to it)
        if (k == 1500) fs.free = -1;       // room again
        (void)lp;
      },
      3000, {}, logs);
  lp = &live;
  live.loop->run(nullptr);
  EXPECT_NE(::access((d + "/live-0001.csv").c_str(), F_OK), 0);  // 40 days old: gone
  EXPECT_NE(::access((d + "/live-0001.track.csv").c_str(), F_OK), 0);
  EXPECT_TRUE(young_kept_at_first);                              // 2 days: kept at first
  EXPECT_NE(::access((d + "/live-0002.csv").c_str(), F_OK), 0);  // then below the floor
  EXPECT_EQ(::access((d + "/other.csv").c_str(), F_OK), 0);      // never ours to delete
  EXPECT_EQ(live.rec_stats().files_removed.load(), 3u);
  const std::string j = journal_text(journal);
  std::fclose(journal);
  EXPECT_GE(live.rec_stats().write_errors.load(), 1u) << j;  // paused at the floor
  EXPECT_NE(j.find("free-space floor failed"), std::string::npos) << j;
  // The current mission was kept whole (held in memory while paused).
  EXPECT_EQ(live.rec_path(), d + "/live-0003.csv");
  EXPECT_TRUE(hips::test::slurp(live.track_path()) ==
              replay_track(live.rec_path(), kTags, d + "/r.csv"));
}

TEST(DeviceLogs, ARingThatOverflowsDropsRowsCountsThemAndTheLoopGoesOn) {
  const std::string d = hips::test::fresh_dir("device_overflow");
  FaultyFs fs;
  fs.mkdir_errno = EACCES;  // never writable
  LiveLogs logs;
  logs.fs = &fs;
  logs.policy.recording_ring_bytes = 64 << 10;
  Live live(d, false, {}, {}, 3000, {}, logs);
  live.loop->run(nullptr);
  EXPECT_EQ(live.loop->health().samples, 3000u);
  EXPECT_GT(live.rec_stats().overflow_rows.load(), 1000u);
  EXPECT_GT(live.loop->current_health(0).log_errors, 1000u);
  EXPECT_EQ(fs.creates.load(), 0);
}

bool wait_until(const std::function<bool()>& ok) {
  for (int i = 0; i < 1000 && !ok(); ++i) ::usleep(10'000);  // at most 10 s
  return ok();
}

TEST(DeviceOutput, ABadHostIsRetriedWhileTheLoopGoesOn) {
  const std::string d = hips::test::fresh_dir("device_badhost");
  std::FILE* journal = std::tmpfile();
  RetryingUdpOutput out("no-such-host.invalid:5000", journal, 5, 20);
  LoopSettings ls;
  ls.pose_rate_hz = 5;
  Live live(d, false, ls, {}, 1040, {}, {});
  live.loop->add_output(&out);
  live.loop->run(nullptr);
  EXPECT_EQ(live.loop->health().samples, 1040u);
  EXPECT_GT(live.loop->health().output_errors, 40u);
  EXPECT_TRUE(wait_until([&] { return out.attempts() >= 3; })) << "not retried";
  EXPECT_FALSE(out.ready());
  EXPECT_NE(journal_text(journal).find("retrying"), std::string::npos);
  std::fclose(journal);
}

TEST(DeviceOutput, AnUnreachableCotServerIsRetriedNotFatal) {
  std::FILE* journal = std::tmpfile();
  exports::CotOutputSettings cs;
  cs.target = "tcp://no-such-host.invalid:8087";
  cs.origin = exports::Geodetic{48.8583, 2.2945, 35.0};
  std::string why;
  ASSERT_TRUE(exports::check_cot_settings(cs, &why)) << why;
  RetryingCotOutput out(cs, "u1", 1.0, journal, 5, 20);
  PoseReport p;
  EXPECT_FALSE(out.send_pose(p, "", 0));  // dropped and counted, never blocking
  EXPECT_TRUE(wait_until([&] { return out.attempts() >= 3; })) << "not retried";
  EXPECT_FALSE(out.ready());
  EXPECT_NE(journal_text(journal).find("output.cot"), std::string::npos);
  std::fclose(journal);
  // A literal multicast address (the SA default) opens at once.
  cs.target = "239.2.3.1:6969";
  RetryingCotOutput sa(cs, "u1", 1.0, nullptr, 5, 20);
  EXPECT_TRUE(sa.ready());
}

TEST(DeviceOutput, Ipv6UdpIsReceived) {
  UdpReceiver rx(AF_INET6);
  if (rx.fd < 0) GTEST_SKIP() << "no IPv6 loopback here";
  RetryingUdpOutput out("[::1]:" + std::to_string(rx.port), nullptr, 5, 20);
  ASSERT_TRUE(wait_until([&] { return out.ready(); }));
  const char line[] = "$HIPS,x*00\r\n";
  EXPECT_TRUE(out.send(line, sizeof line - 1));
  char buf[64];
  ssize_t n = -1;
  wait_until([&] {
    if (n <= 0) n = ::recv(rx.fd, buf, sizeof buf, 0);
    return n > 0;
  });
  ASSERT_EQ(n, static_cast<ssize_t>(sizeof line - 1));
  EXPECT_EQ(std::string(buf, static_cast<std::size_t>(n)), line);
}

TEST(DeviceOutput, ALiteralAddressSendsFromTheFirstPose) {
  // No name to look up: nothing of the first (burst of) poses may be dropped while a resolver
  // thread starts.
  RetryingUdpOutput v4("127.0.0.1:9", nullptr, 5, 20);
  EXPECT_TRUE(v4.ready());
  RetryingUdpOutput named("no-such-host.invalid:5000", nullptr, 5, 20);
  EXPECT_FALSE(named.ready());
}

TEST(DeviceImu, ADeadImuFor5MinutesIsReportedRetriedAndCreatesNoNewFiles) {
  const std::string d = hips::test::fresh_dir("device_deadimu");
  test_support::NotifySocket sock("/tmp/hips-dead-" + std::to_string(::getpid()));
  SdNotifier n(sock.path, 2'000'000);
  CountingOutput out;
  Live* lp = nullptr;
  int64_t dead_from_ns = -1, dead_until_ns = -1;
  long poses_at_death = 0, poses_at_revival = 0;
  uint64_t pings_at_death = 0, pings_at_revival = 0;
  uint32_t flags_dead = 0;
  long revived_at = -1;
  LoopSettings ls;  // the defaults: the watchdog does not give up on the IMU
  Live live(d, true, ls,
            [&](long k) {
              Live& l = *lp;
              sock.drain();
              const int64_t t = l.rig.clock.now_ns();
              if (k == 1000) {
                l.rig.lsm.fail_everything(true);
                dead_from_ns = t;
                poses_at_death = out.poses;
                pings_at_death = l.loop->health().watchdog_pings;
              }
              if (dead_from_ns >= 0 && revived_at < 0) {
                if (t - dead_from_ns >= 300'000'000'000) {
                  l.rig.lsm.fail_everything(false);
                  dead_until_ns = t;
                  revived_at = k;
                  poses_at_revival = out.poses;
                  pings_at_revival = l.loop->health().watchdog_pings;
                } else {
                  l.feed.hold(1);  // a dead chip: no sample, the wait times out (the walk pauses)
                  if (t - dead_from_ns > 200'000'000'000)
                    flags_dead = l.loop->current_pose(0).flags;
                }
              }
            },
            400'000, {}, {});  // a bound, should the loop's time stop while the chip is dead
  lp = &live;
  live.loop->set_notifier(&n);
  live.loop->add_output(&out);
  // Until the walk ends (the hook's max is 0): the IMU is revived after 5 minutes of loop time.
  live.loop->run(nullptr);
  ASSERT_GE(revived_at, 0) << "the 5 minutes never passed";
  const LoopHealth& h = live.loop->health();
  std::printf("dead IMU: %ld ticks over %.0f s, %llu IMU errors, %llu not ready, %ld poses\n",
              revived_at - 1000, static_cast<double>(dead_until_ns - dead_from_ns) / 1e9,
              static_cast<unsigned long long>(h.imu_errors),
              static_cast<unsigned long long>(h.not_ready), poses_at_revival - poses_at_death);
  EXPECT_GE(poses_at_revival - poses_at_death, 295);   // 1 Hz for 300 s: the stream went on
  EXPECT_GE(pings_at_revival - pings_at_death, 290u);  // the watchdog was fed: no restart
  EXPECT_TRUE(flags_dead & kFlagImuFault);
  EXPECT_GT(live.unit.health().imu_errors + h.imu_errors + h.not_ready, 0u);
  EXPECT_GT(h.samples, 15000u);  // and the walk went on after the revival
  EXPECT_EQ(files_in(d, ".csv"), 1);
  EXPECT_EQ(files_in(d, ".track.csv"), 1);
  EXPECT_TRUE(hips::test::slurp(live.track_path()) ==
              replay_track(live.rec_path(), kTags, d + "/r.csv"));
}

TEST(DeviceConfig, SpiNeedsMagDeviceAndLogKeysParse) {
  const std::string d = hips::test::fresh_dir("device_cfg_spi");
  const std::string p = d + "/hips.toml";
  std::ofstream(p)
      << "[device]\nlog_max_file_mb = 16\nlog_retention_days = 7\nlog_min_free_mb = 50\n\n"
         "[imu]\nbus = \"spi\"\ndevice = \"/dev/spidev0.0\"\n";
  UnitConfig c;
  std::string err;
  EXPECT_FALSE(load_unit_config(p, c, &err));
  EXPECT_NE(err.find(p + ":7: mag.device: required when imu.bus = \"spi\""), std::string::npos)
      << err;
  std::ofstream(p, std::ios::app) << "\n[mag]\ndevice = \"/dev/spidev0.1\"\n";
  UnitConfig u2;
  ASSERT_TRUE(load_unit_config(p, u2, &err)) << err;
  const DeviceConfig& c2 = u2.device;
  EXPECT_EQ(c2.mag_device, "/dev/spidev0.1");
  EXPECT_EQ(c2.log_policy.max_file_bytes, 16 << 20);
  EXPECT_DOUBLE_EQ(c2.log_policy.retention_days, 7.0);
  EXPECT_EQ(c2.log_policy.min_free_bytes, 50 << 20);
  EXPECT_EQ(c2.watchdog_imu_timeout_s, 0.0);
}

TEST(RecordingRows, AnyFiniteDoubleIsWrittenAndReadsBackAsDenotedNonFiniteIsRefused) {
  char buf[hal::kMaxRowBytes];
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> mant(-1.0, 1.0);
  std::uniform_int_distribution<int> expo(-12, 308);
  for (int i = 0; i < 200000; ++i) {
    const double v = std::ldexp(mant(rng), 0) * std::pow(10.0, expo(rng) % 309);
    if (!std::isfinite(v)) continue;
    for (int dec : {1, 2, 3, 5, 6}) {
      double denoted = 0;
      const std::size_t n = hal::format_fixed(v, dec, buf, sizeof buf, &denoted);
      ASSERT_GT(n, 0u) << v;
      double parsed = 0;
      ASSERT_EQ(std::from_chars(buf, buf + n, parsed).ec, std::errc()) << std::string(buf, n);
      ASSERT_EQ(parsed, denoted) << std::string(buf, n);
      ASSERT_LE(std::fabs(denoted - v),
                0.5 * std::pow(10.0, -dec) * (1 + 1e-9) + std::fabs(v) * 1e-15);
      ASSERT_EQ(std::signbit(parsed), std::signbit(denoted)) << std::string(buf, n);
    }
  }
  // The same text as printf("%.*f") (recordings made before keep their bytes), ties and
  // small negative values ("-0.000") included.
  char ref[400];
  std::uniform_real_distribution<double> small(-20.0, 20.0);
  for (int i = 0; i < 300000; ++i) {
    const int dec = 1 + i % 6;
    double v = small(rng);
    if (i % 3 == 0) v = std::round(v * std::pow(10.0, dec + 1)) / std::pow(10.0, dec + 1);  // ties
    if (i % 7 == 0) v *= 1e-7;
    const std::size_t n = hal::format_fixed(v, dec, buf, sizeof buf, nullptr);
    const int m = std::snprintf(ref, sizeof ref, "%.*f", dec, v);
    ASSERT_EQ(std::string(buf, n), std::string(ref, static_cast<std::size_t>(m))) << v;
  }
  for (double bad :
       {std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity(),
        std::numeric_limits<double>::quiet_NaN()})
    EXPECT_EQ(hal::format_fixed(bad, 5, buf, sizeof buf, nullptr), 0u);
  // The largest values fit a row; a buffer too small is refused, never overrun.
  ImuSample s;
  s.t_us = 1;
  s.has_acc = s.has_gyr = true;
  s.acc = Vec3(-1.7976931348623157e308, 1e308, -1e80);
  s.gyr = Vec3(1e300, -1e200, 3.0);
  ImuSample q;
  const std::size_t n = hal::format_imu_rows(s, buf, sizeof buf, &q);
  ASSERT_GT(n, 900u);
  EXPECT_EQ(q.acc, s.acc);  // integers that big are written exactly
  EXPECT_EQ(hal::format_imu_rows(s, buf, 400, &q), 0u);
  s.acc.x() = std::nan("");
  EXPECT_EQ(hal::format_imu_rows(s, buf, sizeof buf, &q), 0u);
  // The shared row of chip temperatures.
  const std::size_t t = hal::format_temperature_row(12000, "imu", 31.25, buf, sizeof buf);
  EXPECT_EQ(std::string(buf, t), "12000,tmp,imu,31.25,\n");
}

// `hips run` end to end: a log folder that is a file and an unresolvable output host are
// ridden through (exit 0, the journal says so), not fatal.
TEST(HipsRun, ALogFolderThatIsAFileAndABadHostAreNotFatal) {
#ifdef HIPS_TEST_UNDER_EMULATOR
  GTEST_SKIP() << "fork() under qemu-user: the child never starts; run natively";
#endif
  const std::string d = hips::test::fresh_dir("device_run_faults");
  std::ofstream(d + "/log") << "not a folder\n";
  const std::string cfg = d + "/hips.toml";
  std::ofstream(cfg) << "[device]\nunit_id = \"t1\"\nlog_dir = \"" << d
                     << "/log\"\nrealtime = false\n\n"
                     << "[output]\nudp = \"no-such-host.invalid:5000\"\n";
  const pid_t pid = spawn_run(cfg, kRecording, "0", d + "/err.txt");
  const int rc = wait_exit(pid);
  const std::string err = hips::test::slurp(d + "/err.txt");
  EXPECT_EQ(rc, 0) << err;
  EXPECT_NE(err.find("log folder failed"), std::string::npos) << err;
  EXPECT_NE(err.find("output.udp"), std::string::npos) << err;
  EXPECT_NE(err.find("stopped after"), std::string::npos) << err;
}

}  // namespace
}  // namespace hips::device
