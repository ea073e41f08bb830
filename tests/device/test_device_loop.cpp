// The device loop over the simulated chips (register level), fed from a recorded walk:
// live track == replay of the live log, byte for byte; faults leave it running and counted;
// power-cut safety of the log; logging failures stop logging, not the loop; UDP pose stream on
// loopback; watchdog only while the loop runs; allocation-free per sample; `hips run` end to
// end in a child process: SIGTERM, restart resume with grown uncertainty, a new recording.
#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <memory>
#include <new>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "drivers/imu/imu_unit.hpp"
#include "drivers/imu/sim/sim_imu_rig.hpp"
#include "firmware/app/rfid_link.hpp"
#include "firmware/app/track.hpp"
#include "firmware/cli/replay_session.hpp"
#include "firmware/device/cmd_run.hpp"
#include "firmware/device/device_loop.hpp"
#include "firmware/device/sim/sim_feed.hpp"
#include "firmware/rfid/tag_map.hpp"
#include "hal/playback/recording_reader.hpp"
#include "tests/device/live_fixture.hpp"
#include "tests/device/notify_socket.hpp"
#include "tests/support/alloc_counter.hpp"
#include "tests/support/scratch.hpp"

namespace hips::device {
namespace {

using drivers::imu::ImuUnit;
using drivers::imu::Lis3mdl;
using drivers::imu::Lsm6dsox;

using namespace test_support;

TEST(DeviceLoop, LiveTrackEqualsTheReplayOfItsLogByteForByte) {
  const std::string d = hips::test::fresh_dir("device_replay");
  Live live(d, true);
  std::vector<hal::InputEvent> fed;
  fed.reserve(60000);
  live.loop->set_event_tap(&collect, &fed);
  live.loop->run(nullptr);
  {
    // The log holds exactly what the navigator was fed, event for event.
    hal::RecordingReader r(live.rec_path(), nullptr);
    hal::InputEvent e;
    std::size_t i = 0;
    std::string why;
    while (r.next(e)) {
      ASSERT_LT(i, fed.size());
      ASSERT_TRUE(same_event(fed[i], e, &why)) << "event " << i << ": " << why;
      ++i;
    }
    EXPECT_EQ(i, fed.size());
  }
  const LoopHealth& h = live.loop->health();
  EXPECT_GT(h.samples, 15000u);  // the bundled walk is minutes long at 104 Hz
  EXPECT_GT(h.tags, 0u);
  EXPECT_EQ(live.rec_stats().write_errors.load(), 0u);
  const std::string live_track = hips::test::slurp(live.track_path());
  const std::string replayed = replay_track(live.rec_path(), kTags, d + "/replay.track.csv");
  EXPECT_GT(count_lines_with(live_track, ",step,"), 100);
  EXPECT_GT(count_lines_with(live_track, ",end,"), 0);
  EXPECT_EQ(live_track.size(), replayed.size());
  EXPECT_TRUE(live_track == replayed) << "live and replayed tracks differ";

  // Power cut: a copy of the log cut at any byte still replays (the cut row is skipped).
  const std::string log = hips::test::slurp(live.rec_path());
  for (double frac : {0.05, 0.31, 0.5, 0.77, 0.999}) {
    const std::size_t cut = static_cast<std::size_t>(static_cast<double>(log.size()) * frac);
    const std::string p = d + "/cut.csv";
    {
      std::ofstream f(p, std::ios::binary);
      f.write(log.data(), static_cast<std::streamsize>(cut));
    }
    hal::RecordingReader r(p, nullptr);
    ASSERT_TRUE(r.ok()) << "cut at " << cut << ": " << r.error();
    hal::InputEvent e;
    long n = 0;
    while (r.next(e)) ++n;
    EXPECT_GT(n, 0) << "cut at " << cut;
    EXPECT_LE(r.stats().rows_bad, 1) << "cut at " << cut;
    const std::string t = replay_track(p, kTags, d + "/cut.track.csv");
    EXPECT_NE(t.find(",end,"), std::string::npos);
    // The cut log replays to a prefix of the live track (same rows up to the cut).
    const std::size_t last_step = t.rfind(",step,");
    if (last_step != std::string::npos) {
      const std::string prefix = t.substr(0, last_step);
      EXPECT_EQ(live_track.compare(0, prefix.size(), prefix), 0) << "cut at " << cut;
    }
  }
}

TEST(DeviceLoop, ChipTemperaturesAreLoggedOnceASecondInTimeOrder) {
  const std::string d = hips::test::fresh_dir("device_tmp");
  Live live(d, false, {}, {}, 1040);  // 10 s
  live.loop->run(nullptr);
  std::istringstream in(hips::test::slurp(live.rec_path()));
  std::string line;
  long imu = 0, mag = 0;
  int64_t last_t = INT64_MIN;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#' || line[0] == 't') continue;
    const int64_t t = std::stoll(line.substr(0, line.find(',')));
    EXPECT_GE(t, last_t) << line;
    last_t = t;
    if (line.find(",tmp,") == std::string::npos) continue;
    const double c = std::stod(line.substr(line.find(",tmp,") + 9));
    EXPECT_GT(c, -40.0) << line;
    EXPECT_LT(c, 85.0) << line;
    EXPECT_EQ(line.back(), ',') << line;
    (line.find(",tmp,imu,") != std::string::npos ? imu : mag) += 1;
  }
  EXPECT_GE(imu, 8);
  EXPECT_LE(imu, 11);
  EXPECT_LE(mag, 11);
  EXPECT_TRUE(hips::test::slurp(live.track_path()) ==
              replay_track(live.rec_path(), "", d + "/r.csv"));
}

TEST(DeviceLoop, TheLogOnDiskIsAtMostAboutOneSecondBehind) {
  const std::string d = hips::test::fresh_dir("device_flush");
  int checks = 0;
  Live* lp = nullptr;
  Live live(
      d, false, {},
      [&](long k) {
        if (k < 700 || k % 500 != 0) return;
        // What another reader (or the disk after a power cut) sees now.
        hal::RecordingReader r(lp->rec_path(), nullptr);
        hal::InputEvent e;
        int64_t last = 0;
        while (r.next(e)) last = e.t_us();
        const int64_t now_us = lp->rig.clock.now_ns() / 1000;
        EXPECT_GE(last, now_us - 1'100'000) << "tick " << k;
        ++checks;
      },
      3000);
  lp = &live;
  live.loop->run(nullptr);
  EXPECT_GE(checks, 4);
  EXPECT_GE(live.rec_stats().syncs.load(), 25u);
}

TEST(DeviceLoop, FaultsLeaveTheLoopRunningCountedAndReported) {
  const std::string d = hips::test::fresh_dir("device_faults");
  Live* lp = nullptr;
  uint64_t samples_at[8] = {};
  Live live(
      d, true, {},
      [&](long k) {
        Live& l = *lp;
        if (k == 400)
          l.rig.lsm.fail_reads_of(drivers::imu::lsm6dsox::reg::FIFO_DATA_OUT_TAG);  // bus error
        if (k == 430) l.rig.lsm.clear_faults();
        if (k == 800) l.rig.lsm.reset_to_defaults();       // brown-out: configuration lost
        if (k == 1200) l.rig.int1.set_disconnected(true);  // silent data-ready line
        if (k == 1600) l.rig.int1.set_disconnected(false);
        if (k == 2000) l.feed.drop_next_samples(10);  // the chip skipped 10 samples
        if (k == 2400) l.feed.set_reader_gone(true);  // reader unplugged
        if (k % 400 == 399) samples_at[k / 400] = l.loop->health().samples;
      },
      3200);
  lp = &live;
  live.loop->run(nullptr);
  const LoopHealth& h = live.loop->health();
  const auto& ih = live.unit.health();
  EXPECT_EQ(h.ticks, 3200u);
  EXPECT_GT(h.imu_errors, 0u);
  EXPECT_GE(live.lsm.health().check_mismatches + live.lsm.health().reinit_count, 1u);
  EXPECT_GT(ih.drdy_timeouts, 0u);
  EXPECT_GE(ih.poll_mode_entries, 1u);
  EXPECT_GE(h.gaps, 2u);  // the bus error and the dropped samples
  EXPECT_GE(h.missed, 10u + 20u);
  // Samples kept coming in every phase (each 400-tick window delivered most of its ticks).
  for (int i = 1; i < 7; ++i) EXPECT_GT(samples_at[i] - samples_at[i - 1], 300u) << "window " << i;
  const PoseReport p = live.loop->current_pose(0);
  EXPECT_TRUE(p.flags & kFlagReaderDown);
  const HealthReport hr = live.loop->current_health(0);
  EXPECT_TRUE(hr.reader_down);
  EXPECT_EQ(hr.samples, h.samples);
  // The log still replays to the live track despite all of it.
  EXPECT_TRUE(hips::test::slurp(live.track_path()) ==
              replay_track(live.rec_path(), kTags, d + "/r.csv"));
}

TEST(DeviceLoop, UdpPoseStreamIsReceivedOnLoopbackAndParses) {
  const std::string d = hips::test::fresh_dir("device_udp");
  UdpReceiver rx;
  UdpPoseOutput out;
  std::string err;
  ASSERT_TRUE(out.open("127.0.0.1:" + std::to_string(rx.port), &err)) << err;
  LoopSettings ls;
  ls.unit_id = "ff-07";
  ls.pose_rate_hz = 2.0;
  Live live(d, false, ls, {}, 1040);  // 10 s at 104 Hz
  live.loop->add_output(&out);
  live.loop->run(nullptr);
  long poses = 0, health = 0;
  int64_t last_t = -1;
  for (const std::string& line : rx.drain()) {
    if (line.rfind("$PHIPH,", 0) == 0) {
      ++health;
      continue;
    }
    std::string unit;
    PoseReport p;
    ASSERT_TRUE(parse_pose(line, &unit, &p, &err)) << err << ": " << line;
    EXPECT_EQ(unit, "ff-07");
    EXPECT_GE(p.t_us, last_t);
    last_t = p.t_us;
    ++poses;
  }
  EXPECT_GE(poses, 19);  // 2 Hz over 10 s (+ the final pose)
  EXPECT_LE(poses, 22);
  EXPECT_GE(health, 9);
  EXPECT_EQ(out.errors(), 0u);
}

TEST(DeviceLoop, ResumedStartCarriesTheFlagAndTheGrownUncertainty) {
  const std::string d = hips::test::fresh_dir("device_resume");
  app::StartPose start;
  start.p = Vec2(10.0, -4.0);
  start.heading_rad = 0.5;
  start.sigma_m = 16.0;  // e.g. 1 m saved + 1.5 m/s x 10 s down
  LoopSettings ls;
  ls.resumed = true;
  Live live(d, false, ls, {}, 300, start);
  live.io.set_state_target(d + "/state.txt", "u1");
  live.loop->run(nullptr);
  const PoseReport p = live.loop->current_pose(0);
  EXPECT_TRUE(p.flags & kFlagResumed);
  EXPECT_GE(p.sigma_m, 16.0);
  // Saved at the end: the next restart resumes from here.
  std::string err;
  auto saved = load_pose(d + "/state.txt", &err);
  ASSERT_TRUE(saved) << err;
  EXPECT_NEAR(saved->x, p.x, 1e-9);
  EXPECT_GE(saved->sigma_m, 16.0);
}

TEST(DeviceLoop, NoHeapAllocationPerSample) {
  const std::string d = hips::test::fresh_dir("device_alloc");
  UdpReceiver rx;
  UdpPoseOutput out;
  std::string err;
  ASSERT_TRUE(out.open("127.0.0.1:" + std::to_string(rx.port), &err)) << err;
  long before = 0, after = 0;
  LoopSettings ls;
  ls.pose_rate_hz = 5.0;
  ls.state_period_us = 0;  // the state file is written on the I/O thread (it builds strings)
  Live live(
      d, true, ls,
      [&](long k) {
        if (k == 2000) before = hips::test::heap_allocations();
        if (k == 6000) after = hips::test::heap_allocations();
      },
      6001);
  live.loop->add_output(&out);
  live.loop->run(nullptr);
  EXPECT_GT(live.loop->health().poses_sent, 150u);
  EXPECT_GT(live.loop->health().tags, 0u);
  EXPECT_EQ(after - before, 0) << "operator new calls in 4000 ticks";
}

using test_support::NotifySocket;

TEST(DeviceLoop, WatchdogIsFedOnlyWhileTheLoopRuns) {
  const std::string d = hips::test::fresh_dir("device_watchdog");
  NotifySocket sock("/tmp/hips-wd-" + std::to_string(::getpid()));
  SdNotifier n(sock.path, 200'000);  // WatchdogSec=0.2 s: a ping every 0.1 s
  LoopSettings ls;
  ls.watchdog_imu_timeout_us = 1'000'000;
  Live* lp = nullptr;
  uint64_t pings_at_fault = 0, pings_at_1500 = 0;
  std::string msgs;  // drained every tick: a datagram socket queues only ~10 messages
  Live live(
      d, false, ls,
      [&](long k) {
        msgs += sock.drain();
        if (k == 1000) {
          pings_at_fault = lp->loop->health().watchdog_pings;
          lp->rig.lsm.fail_everything(true);  // the IMU is gone: no more samples
        }
        if (k == 1500) pings_at_1500 = lp->loop->health().watchdog_pings;
      },
      2500);
  lp = &live;
  live.loop->set_notifier(&n);
  const std::string none_yet = sock.drain();
  EXPECT_EQ(count_lines_with(none_yet, "WATCHDOG=1"), 0);  // nothing before run()
  live.loop->run(nullptr);
  msgs += sock.drain();
  EXPECT_EQ(msgs.rfind("READY=1\n", 0), 0u) << msgs.substr(0, 40);
  EXPECT_NE(msgs.find("STATUS=samples "), std::string::npos);
  // ~9.6 s of samples before the fault: one ping per 0.1 s.
  EXPECT_GE(pings_at_fault, 85u);
  EXPECT_LE(pings_at_fault, 100u);
  // After the IMU died the pings stop once the timeout (1 s) passed; the loop kept ticking.
  EXPECT_LE(live.loop->health().watchdog_pings - pings_at_fault, 12u);
  EXPECT_EQ(live.loop->health().watchdog_pings, pings_at_1500);
  EXPECT_EQ(live.loop->health().ticks, 2500u);
  EXPECT_EQ(static_cast<uint64_t>(count_lines_with(msgs, "WATCHDOG=1")),
            live.loop->health().watchdog_pings);
  // Stopped: STOPPING=1 last, nothing after the loop ended.
  EXPECT_EQ(msgs.substr(msgs.size() - 11), "STOPPING=1\n") << msgs.substr(msgs.size() - 60);
  EXPECT_EQ(sock.drain(), "");
}

// `hips run` end to end in a child process: SIGTERM, clean close, restart resume.
/// Waits (up to 60 s: qemu, loaded CI machines) until `path` holds at least `bytes`.
bool wait_for_file(const std::string& path, long bytes) {
  for (int i = 0; i < 600; ++i) {
    struct stat st {};
    if (::stat(path.c_str(), &st) == 0 && st.st_size >= bytes) return true;
    ::usleep(100'000);
  }
  return false;
}

TEST(HipsRun, SigtermClosesCleanlyAndARestartResumesIntoANewRecording) {
#ifdef HIPS_TEST_UNDER_EMULATOR
  GTEST_SKIP() << "fork() under qemu-user: the child never starts; run natively";
#endif
  const std::string d = hips::test::fresh_dir("device_run");
  UdpReceiver rx;
  const std::string cfg = d + "/hips.toml";
  {
    std::ofstream f(cfg);
    f << "[site]\ntags = \"" << kTags << "\"\n\n[device]\nunit_id = \"t1\"\nlog_dir = \"" << d
      << "/log\"\nstate_period_s = 0.5\nrealtime = false\nhealth_period_s = 0.5\n\n"
      << "[output]\npose_rate_hz = 5\nudp = \"127.0.0.1:" << rx.port << "\"\n";
  }
  // Run 1: 8x real time, stopped by SIGTERM mid-walk.
  pid_t pid = spawn_run(cfg, kRecording, "8", d + "/err1.txt");
  // Stop it mid-mission: once the log on disk holds a few seconds (the 1 s flush shows them).
  EXPECT_TRUE(wait_for_file(d + "/log/t1-0001.csv", 300'000));
  ASSERT_EQ(::kill(pid, SIGTERM), 0);
  EXPECT_EQ(wait_exit(pid), 0) << hips::test::slurp(d + "/err1.txt");
  const std::string err1 = hips::test::slurp(d + "/err1.txt");
  EXPECT_NE(err1.find("stopped by signal"), std::string::npos) << err1;
  const std::string rec1 = d + "/log/t1-0001.csv", track1 = d + "/log/t1-0001.track.csv";
  const std::string live1 = hips::test::slurp(track1);
  ASSERT_FALSE(live1.empty()) << err1;
  // The end row was written and the log is complete: its replay (same config) is the track.
  EXPECT_NE(live1.find(",end,"), std::string::npos);
  {
    hal::RecordingReader r(rec1, nullptr);
    ASSERT_TRUE(r.ok());
    hal::InputEvent e;
    while (r.next(e)) {
    }
    EXPECT_FALSE(r.stats().truncated_last_line);
    EXPECT_EQ(r.stats().rows_bad, 0);
    EXPECT_GT(r.stats().imu_samples, 2000);  // >= 300 kB of log
  }
  EXPECT_TRUE(live1 == replay_track(rec1, "", d + "/replay1.csv", cfg));
  auto saved = load_pose(d + "/log/state.txt", nullptr);
  ASSERT_TRUE(saved);
  EXPECT_EQ(saved->recording, rec1);
  std::vector<std::string> lines1 = rx.drain();
  EXPECT_GE(lines1.size(), 10u);
  for (const auto& l : lines1) {
    PoseReport p;
    if (l.rfind("$PHIPS,", 0) == 0 && parse_pose(l, nullptr, &p, nullptr)) {
      EXPECT_FALSE(p.flags & kFlagResumed);
    }
  }

  const std::string rec1_bytes = hips::test::slurp(rec1);
  // Run 2: a restart. Resumes from the saved pose, says so, logs into a new file.
  ::usleep(300'000);
  pid = spawn_run(cfg, kRecording, "8", d + "/err2.txt");
  EXPECT_TRUE(wait_for_file(d + "/log/t1-0002.csv", 150'000));
  ASSERT_EQ(::kill(pid, SIGTERM), 0);
  EXPECT_EQ(wait_exit(pid), 0);
  const std::string err2 = hips::test::slurp(d + "/err2.txt");
  EXPECT_NE(err2.find("resuming from"), std::string::npos) << err2;
  EXPECT_EQ(rec1_bytes, hips::test::slurp(rec1));
  EXPECT_EQ(live1, hips::test::slurp(track1));  // the first mission's files are untouched
  const std::string rec2 = d + "/log/t1-0002.csv";
  hal::RecordingReader r2(rec2, nullptr);
  ASSERT_TRUE(r2.ok()) << r2.error();
  ASSERT_NE(r2.meta("resumed-from"), nullptr);
  EXPECT_EQ(*r2.meta("resumed-from"), rec1);
  ASSERT_NE(r2.meta("start-sigma-m"), nullptr);
  EXPECT_GE(std::stod(*r2.meta("start-sigma-m")), saved->sigma_m + 1.5 * 0.2);  // >= 0.2 s down
  // The resumed mission replays to the unit's own track too: replay reads the start it wrote.
  const std::string live2 = hips::test::slurp(d + "/log/t1-0002.track.csv");
  ASSERT_FALSE(live2.empty());
  EXPECT_TRUE(live2 == replay_track(rec2, "", d + "/replay2.csv", cfg))
      << "the resumed recording does not replay to the unit's track";
  long resumed = 0;
  for (const auto& l : rx.drain()) {
    PoseReport p;
    if (l.rfind("$PHIPS,", 0) == 0 && parse_pose(l, nullptr, &p, nullptr)) {
      EXPECT_TRUE(p.flags & kFlagResumed) << l;
      // The first pose carries the grown start uncertainty (tags may shrink it later).
      if (resumed == 0) {
        EXPECT_GE(p.sigma_m, saved->sigma_m + 0.3) << l;
      }
      ++resumed;
    }
  }
  EXPECT_GE(resumed, 3);
}

}  // namespace
}  // namespace hips::device
