// hips-bench: what a sample costs, stage by stage, in CPU time (not wall time, which moves with
// the machine's load) and, where perf_event_open allows it, in instructions; the replay rate in
// x real time; heap allocations per sample after start-up (must be 0). It prints figures and
// asserts nothing. Instruction counts that do not depend on the machine: tools/bench/anchors.py
// --callgrind (the same samples through VQF and Fusion beside HIPS).
//
// Usage: hips-bench [RECORDING [TAGS]] [--runs N] [--navigator-only]
//   --navigator-only: the estimator stage alone, for a sampling profiler (`perf record -e
//   cpu-clock` needs no hardware counters).
//   default: data/bundled/recording.csv and data/bundled/tags.csv of the source tree.
//
// Stages, each timed alone over the same input (min and median of N runs):
//   parse       the recording reader over the file
//   attitude    the attitude filter over the parsed IMU and magnetometer samples
//   navigator   the whole estimator over the parsed events (attitude, activity, gait/steps,
//               position); gait/steps + position = navigator - attitude
//   replay      run_replay as `hips replay` runs it: without tags, with tags (RFID = the
//               difference), with the CSV track written to /dev/null (track = the difference)
#include <linux/perf_event.h>
#include <sys/ioctl.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <functional>
#include <string>
#include <vector>

#include "firmware/app/navigator.hpp"
#include "firmware/app/track.hpp"
#include "firmware/cli/replay_session.hpp"
#include "firmware/estimation/attitude_filter.hpp"
#include "hal/playback/recording_reader.hpp"
#include "tests/support/alloc_counter.hpp"

namespace {

class NullSink final : public hips::app::TrackSink {
 public:
  void on_row(const hips::app::TrackRow& r) override { sum += r.x; }
  void on_attitude(int64_t, const hips::Quat& q) override { sum += q.w() * 1e-12; }
  double sum = 0.0;
};

double cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

/// User-space instructions of this thread, from the hardware counter; unavailable in many VMs
/// and containers (then why() says so).
class InstructionCounter {
 public:
  InstructionCounter() {
    perf_event_attr a{};
    a.type = PERF_TYPE_HARDWARE;
    a.size = sizeof a;
    a.config = PERF_COUNT_HW_INSTRUCTIONS;
    a.disabled = 1;
    a.exclude_kernel = 1;
    a.exclude_hv = 1;
    fd_ = static_cast<int>(syscall(SYS_perf_event_open, &a, 0, -1, -1, 0));
    if (fd_ < 0) why_ = std::strerror(errno);
  }
  ~InstructionCounter() {
    if (fd_ >= 0) close(fd_);
  }
  bool ok() const { return fd_ >= 0; }
  const std::string& why() const { return why_; }
  void start() {
    if (fd_ < 0) return;
    ioctl(fd_, PERF_EVENT_IOC_RESET, 0);
    ioctl(fd_, PERF_EVENT_IOC_ENABLE, 0);
  }
  double stop() {
    if (fd_ < 0) return 0.0;
    ioctl(fd_, PERF_EVENT_IOC_DISABLE, 0);
    long long n = 0;
    if (read(fd_, &n, sizeof n) != static_cast<ssize_t>(sizeof n)) return 0.0;
    return static_cast<double>(n);
  }

 private:
  int fd_ = -1;
  std::string why_;
};

struct Figures {
  double min_s = 0.0, median_s = 0.0, instructions = 0.0;
};

Figures measure(int runs, InstructionCounter& ic, const std::function<void()>& body) {
  std::vector<double> t;
  double instr = 1e300;
  for (int r = 0; r < runs; ++r) {
    ic.start();
    const double t0 = cpu_seconds();
    body();
    t.push_back(cpu_seconds() - t0);
    instr = std::min(instr, ic.stop());
  }
  std::sort(t.begin(), t.end());
  return {t.front(), t[t.size() / 2], ic.ok() ? instr : 0.0};
}

/// The recording's events held as the loop receives them: each kind in an array of its own
/// struct, handed over one at a time in one reused InputEvent, as the reader hands them to
/// `hips replay` and the drivers to the unit. (A vector of whole InputEvents, 330 bytes each and
/// mostly the tag and annotation fields a sample leaves unused, made the estimator's figure
/// include streaming 11.6 MB through the caches: about 65 ns per sample on the bundled walk.)
class EventFeed {
 public:
  void push(const hips::hal::InputEvent& e) {
    using hips::hal::EventKind;
    switch (e.kind) {
      case EventKind::kImu:
        order_.push_back({e.kind, imu_.size()});
        imu_.push_back(e.imu);
        break;
      case EventKind::kMag:
        order_.push_back({e.kind, mag_.size()});
        mag_.push_back(e.mag);
        break;
      default:
        order_.push_back({e.kind, other_.size()});
        other_.push_back(e);
        break;
    }
  }
  std::size_t size() const { return order_.size(); }
  std::size_t imu_count() const { return imu_.size(); }
  int64_t first_t_us() const { return event(0).t_us(); }
  int64_t last_t_us() const { return event(order_.size() - 1).t_us(); }
  /// f(event) for the events [from, to), in order, all in one InputEvent.
  template <typename F>
  void play(std::size_t from, std::size_t to, F&& f) const {
    hips::hal::InputEvent e;
    for (std::size_t i = from; i < to; ++i) {
      const Slot& s = order_[i];
      switch (s.kind) {
        case hips::hal::EventKind::kImu:
          e.kind = s.kind;
          e.imu = imu_[s.index];
          break;
        case hips::hal::EventKind::kMag:
          e.kind = s.kind;
          e.mag = mag_[s.index];
          break;
        default: e = other_[s.index]; break;
      }
      f(e);
    }
  }

 private:
  struct Slot {
    hips::hal::EventKind kind;
    std::size_t index;  ///< into the kind's array
  };
  hips::hal::InputEvent event(std::size_t i) const {
    hips::hal::InputEvent e;
    play(i, i + 1, [&](const hips::hal::InputEvent& x) { e = x; });
    return e;
  }
  std::vector<Slot> order_;
  std::vector<hips::base::ImuSample> imu_;
  std::vector<hips::base::MagSample> mag_;
  std::vector<hips::hal::InputEvent> other_;
};

EventFeed read_events(const std::string& path) {
  EventFeed events;
  hips::hal::RecordingReader reader(path, nullptr);
  hips::hal::InputEvent e;
  while (reader.next(e)) events.push(e);
  return events;
}

void run_attitude(const EventFeed& events) {
  const hips::estimation::NavigatorSettings s;
  hips::estimation::AttitudeFilter f(s.attitude);
  int64_t last_imu = 0, last_mag = 0;
  events.play(0, events.size(), [&](const hips::hal::InputEvent& e) {
    if (e.kind == hips::hal::EventKind::kImu && !f.initialized() && e.imu.has_acc)
      f.initialize(e.imu.acc, nullptr, nullptr, nullptr);
    if (e.kind == hips::hal::EventKind::kImu) {
      if (last_imu != 0) f.on_imu(e.imu, 1e-6 * static_cast<double>(e.imu.t_us - last_imu));
      last_imu = e.imu.t_us;
    } else if (e.kind == hips::hal::EventKind::kMag) {
      if (last_mag != 0) f.on_mag(e.mag, 1e-6 * static_cast<double>(e.mag.t_us - last_mag));
      last_mag = e.mag.t_us;
    }
  });
}

void run_navigator(const EventFeed& events, std::size_t from, std::size_t to,
                   hips::app::Navigator& nav) {
  events.play(from, to, [&](const hips::hal::InputEvent& e) { nav.on_event(e); });
}

/// The whole estimator over the events, as the navigator stage times it.
void run_estimator(const EventFeed& events) {
  NullSink sink;
  const hips::estimation::NavigatorSettings s;
  hips::app::Navigator n(s, hips::app::AttitudeKind::kEkf, hips::Quat::Identity(), {}, &sink);
  run_navigator(events, 0, events.size(), n);
}

/// Allocations per IMU sample in the navigator after its first 2000 events.
double allocations_per_sample(const EventFeed& events, long* count) {
  NullSink sink;
  const hips::estimation::NavigatorSettings s;
  hips::app::Navigator nav(s, hips::app::AttitudeKind::kEkf, hips::Quat::Identity(), {}, &sink);
  const std::size_t warm = std::min<std::size_t>(events.size(), 2000);
  run_navigator(events, 0, warm, nav);
  long imu = 0;
  events.play(warm, events.size(), [&](const hips::hal::InputEvent& e) {
    imu += e.kind == hips::hal::EventKind::kImu ? 1 : 0;
  });
  const long before = hips::test::heap_allocations();
  run_navigator(events, warm, events.size(), nav);
  *count = hips::test::heap_allocations() - before;
  return imu > 0 ? static_cast<double>(*count) / static_cast<double>(imu) : 0.0;
}

bool replay(const std::string& rec, const std::string& tags, bool write_track) {
  hips::cli::ReplayOptions o;
  o.recording = rec;
  o.tags_path = tags;
  o.diag = nullptr;
  hips::cli::ReplayResult rr;
  std::string err;
  if (!write_track) {
    NullSink sink;
    return hips::cli::run_replay(o, &sink, &rr, &err) == 0;
  }
  std::FILE* null = std::fopen("/dev/null", "w");
  if (!null) return false;
  hips::app::CsvTrackWriter w(null, nullptr);
  const bool ok = hips::cli::run_replay(o, &w, &rr, &err) == 0;
  std::fclose(null);
  return ok;
}

void print_row(const char* stage, const Figures& f, double per, bool instr) {
  std::printf("| %-34s | %9.0f | %9.0f |", stage, 1e9 * f.min_s / per, 1e9 * f.median_s / per);
  if (instr) {
    std::printf(" %10.0f |\n", f.instructions / per);
  } else {
    std::printf(" %10s |\n", "n/a");
  }
}

void print_difference(const char* stage, const Figures& a, const Figures& b, double per,
                      bool instr) {
  print_row(stage, {a.min_s - b.min_s, a.median_s - b.median_s, a.instructions - b.instructions},
            per, instr);
}

}  // namespace

int main(int argc, char** argv) {
  std::string rec = std::string(HIPS_SOURCE_DIR) + "/data/bundled/recording.csv";
  std::string tags = std::string(HIPS_SOURCE_DIR) + "/data/bundled/tags.csv";
  int runs = 7, positional = 0;
  bool navigator_only = false;  // the estimator stage alone (under a profiler)
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--runs" && i + 1 < argc) {
      runs = std::max(1, std::atoi(argv[++i]));
    } else if (a == "--navigator-only") {
      navigator_only = true;
    } else if (positional++ == 0) {
      rec = a;
      tags.clear();
    } else {
      tags = a;
    }
  }
  const EventFeed events = read_events(rec);
  const double imu = static_cast<double>(events.imu_count());
  if (imu == 0.0) {
    std::fprintf(stderr, "hips-bench: %s: no IMU samples\n", rec.c_str());
    return 1;
  }
  const double rec_s = 1e-6 * static_cast<double>(events.last_t_us() - events.first_t_us());
  InstructionCounter ic;
  const bool instr = ic.ok();

  if (navigator_only) {
    print_row("estimator (navigator)", measure(runs, ic, [&] { run_estimator(events); }), imu,
              instr);
    return 0;
  }
  long parsed = 0;
  const Figures parse = measure(runs, ic, [&] {
    hips::hal::RecordingReader reader(rec, nullptr);
    hips::hal::InputEvent e;
    while (reader.next(e)) ++parsed;
  });
  const Figures att = measure(runs, ic, [&] { run_attitude(events); });
  const Figures nav = measure(runs, ic, [&] { run_estimator(events); });
  bool ok = true;
  const Figures r_plain = measure(runs, ic, [&] { ok = replay(rec, "", false) && ok; });
  const Figures r_tags = measure(runs, ic, [&] { ok = replay(rec, tags, false) && ok; });
  const Figures r_track = measure(runs, ic, [&] { ok = replay(rec, tags, true) && ok; });
  if (!ok) {
    std::fprintf(stderr, "hips-bench: a replay of %s failed\n", rec.c_str());
    return 1;
  }
  long allocs = 0;
  const double allocs_per = allocations_per_sample(events, &allocs);

  std::printf("recording: %s (%.0f s, %.0f IMU samples, %zu events), tags: %s; %d runs\n",
              rec.c_str(), rec_s, imu, events.size(), tags.empty() ? "none" : tags.c_str(), runs);
  std::printf("\n| per IMU sample                     | CPU ns min | median | instructions |\n");
  std::printf("|---|---|---|---|\n");
  print_row("parse (recording reader)", parse, imu, instr);
  print_row("attitude (EKF filter)", att, imu, instr);
  print_difference("gait/steps + position (nav - att)", nav, att, imu, instr);
  print_row("estimator (navigator)", nav, imu, instr);
  print_difference("RFID (replay with tags - without)", r_tags, r_plain, imu, instr);
  print_difference("track (CSV to /dev/null)", r_track, r_tags, imu, instr);
  print_row("hips replay (all of it)", r_track, imu, instr);
  if (!instr) {
    std::printf(
        "\ninstructions: n/a here (perf_event_open: %s); callgrind counts them "
        "anywhere: tools/bench/anchors.py --callgrind\n",
        ic.why().c_str());
  }
  std::printf("\nreplay rate: %.0fx real time (CPU time, min of %d)\n", rec_s / r_track.min_s,
              runs);
  struct stat st {};
  if (stat(rec.c_str(), &st) == 0)
    std::printf("recording reader: %.0f MB/s (CPU time, min of %d)\n",
                1e-6 * static_cast<double>(st.st_size) / parse.min_s, runs);
  std::printf("heap allocations per IMU sample after start-up: %.4f (%ld)\n", allocs_per, allocs);
  if (parsed != static_cast<long>(events.size()) * runs) return 1;
  return 0;
}
