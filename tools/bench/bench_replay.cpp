// hips-bench: the estimator's cost per IMU sample, the replay throughput in x real time, and the
// heap allocations per sample after start-up (must be 0). A benchmark prints figures; it asserts
// nothing (timings on a shared machine are noisy: run it twice, compare on the same machine).
// Usage: hips-bench [RECORDING]   (default: a simulated 500 m ring walk)
#include <atomic>

#include "tests/support/alloc_counter.hpp"
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <new>
#include <string>
#include <vector>

#include "firmware/app/navigator.hpp"
#include "firmware/cli/replay_session.hpp"
#include "hal/playback/recording_reader.hpp"
#include "tools/sim/sim.hpp"


namespace {

class NullSink final : public hips::app::TrackSink {
 public:
  void on_row(const hips::app::TrackRow& r) override { last_x += r.x; }
  void on_attitude(int64_t, const hips::Quat& q) override { last_x += q.w() * 1e-12; }
  double last_x = 0.0;
};

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

int main(int argc, char** argv) {
  std::string path;
  if (argc > 1) {
    path = argv[1];
  } else {
    path = "/tmp/hips_bench_ring";
    std::string cmd = "mkdir -p " + path;
    if (std::system(cmd.c_str()) != 0) return 1;
    hips::sim::ScenarioOptions opt;
    opt.scenario = hips::sim::Scenario::kRingCorridor;
    opt.seed = 7;
    hips::sim::WalkResult res;
    std::string err;
    if (!hips::sim::write_walk(opt, path, &res, &err)) {
      std::fprintf(stderr, "hips-bench: %s\n", err.c_str());
      return 1;
    }
    path += "/recording.csv";
  }
  // 1. Whole replay (parse + estimate + format the track), as `hips replay` runs it.
  hips::cli::ReplayOptions o;
  o.recording = path;
  o.diag = nullptr;
  hips::cli::ReplayResult rr;
  std::string err;
  NullSink sink;
  const auto t0 = std::chrono::steady_clock::now();
  if (hips::cli::run_replay(o, &sink, &rr, &err) != 0) {
    std::fprintf(stderr, "hips-bench: %s\n", err.c_str());
    return 1;
  }
  const double wall = seconds_since(t0);
  const double rec_s = static_cast<double>(rr.nav.last_t_us - rr.nav.first_t_us) * 1e-6;

  // 2. The estimator alone, over events already in memory.
  std::vector<hips::hal::InputEvent> events;
  {
    hips::hal::RecordingReader reader(path, nullptr);
    hips::hal::InputEvent e;
    while (reader.next(e)) events.push_back(e);
  }
  hips::est::NavigatorSettings s;
  hips::app::StartPose start;
  start.heading_rad = 0.0;
  hips::app::Navigator nav(s, hips::app::AttitudeKind::kEkf, hips::Quat::Identity(), start, &sink);
  const std::size_t warm = std::min<std::size_t>(events.size(), 2000);
  for (std::size_t i = 0; i < warm; ++i) nav.on_event(events[i]);
  long imu = 0;
  for (std::size_t i = warm; i < events.size(); ++i)
    imu += events[i].kind == hips::hal::EventKind::kImu ? 1 : 0;
  const long allocs_before = hips::test::heap_allocations();
  const auto t1 = std::chrono::steady_clock::now();
  for (std::size_t i = warm; i < events.size(); ++i) nav.on_event(events[i]);
  const double est_wall = seconds_since(t1);
  const long allocs = hips::test::heap_allocations() - allocs_before;

  std::printf("recording: %s (%.0f s, %ld IMU samples, %ld magnetometer samples)\n", path.c_str(),
              rec_s, rr.nav.imu, rr.nav.mag);
  std::printf("replay (parse + estimate + track): %.3f s wall = %.0fx real time\n", wall,
              rec_s / wall);
  std::printf("estimator per IMU sample (with its share of magnetometer updates): %.2f us\n",
              1e6 * est_wall / static_cast<double>(imu));
  std::printf("heap allocations per IMU sample after start-up: %.4f (%ld in %ld samples)\n",
              static_cast<double>(allocs) / static_cast<double>(imu), allocs, imu);
  return 0;
}
