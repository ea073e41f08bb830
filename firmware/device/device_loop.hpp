// The fixed-rate device loop of `hips run`: paced by the IMU's data-ready line (through
// drivers::imu::ImuUnit), it logs every input, feeds the navigator the very (quantized) values it
// logged, polls the tag reader without blocking, streams poses and health, saves the pose for a
// restart and feeds the systemd watchdog. Interfaces only: the simulated chips
// (drivers/imu/sim) drive it in tests exactly as the Linux buses do on the unit.
// No heap allocation per sample (tests/device counts operator new).
#pragma once

#include <csignal>
#include <cstdint>
#include <cstdio>
#include <optional>
#include <string>

#include "drivers/imu/imu_unit.hpp"
#include "drivers/rfid/tag_reader.hpp"
#include "firmware/app/nav_setup.hpp"
#include "firmware/app/navigator.hpp"
#include "firmware/device/pose_stream.hpp"
#include "firmware/device/recorder.hpp"
#include "firmware/device/sd_notify.hpp"
#include "hal/input_event.hpp"
#include "hal/playback/recording_writer.hpp"

namespace hips::device {

struct LoopSettings {
  std::string unit_id = "hips";  ///< [A-Za-z0-9_-]{1,16}, first field of every sentence
  double imu_rate_hz = 104.0;    ///< nominal IMU output rate: the loop period
  double gap_periods = 1.5;      ///< a step above this many periods is a gap (missed samples)
  double pose_rate_hz = 1.0;     ///< pose sentences per second (0 = none)
  int64_t health_period_us = 1'000'000;  ///< health line on the log and in the stream
  int64_t state_period_us = 2'000'000;   ///< pose saved for a restart (0 = never)
  /// The watchdog is fed while ticks run; with a timeout > 0, only while IMU samples arrive
  /// too: after this long without one it is no longer fed, so systemd restarts the unit.
  /// 0 (default): fed whatever the IMU does -- the unit re-initialises a dead IMU itself and a
  /// restart would only add files.
  int64_t watchdog_imu_timeout_us = 0;
  bool resumed = false;       ///< started from a saved pose (kFlagResumed in every pose)
  bool health_to_log = true;  ///< health line on the log FILE* at every health period
  int max_tags_per_tick = 32;
};

using app::NavSetup;  // built by app::build_pipeline (firmware/app/nav_setup.hpp)

/// Counters of the loop, monotonic since start (reported at every health period).
struct LoopHealth {
  uint64_t ticks = 0;
  uint64_t samples = 0;  ///< IMU samples fed to the navigator
  uint64_t mags = 0;
  uint64_t tags = 0;           ///< tag reads fed
  uint64_t tags_retimed = 0;   ///< reads whose stamp was moved into the loop's time order
  uint64_t gaps = 0;           ///< gaps in the IMU timeline
  uint64_t missed = 0;         ///< samples missing in those gaps (dt / period - 1)
  uint64_t overruns = 0;       ///< samples processed later than one period after their edge
  int64_t max_latency_ns = 0;  ///< edge -> end of processing, worst
  uint64_t no_data = 0;        ///< ImuUnit::next() kTimeout
  uint64_t imu_errors = 0;     ///< kIoError
  uint64_t not_ready = 0;      ///< kNotReady (chip being re-initialised)
  uint64_t poses_sent = 0, health_sent = 0, output_errors = 0;
  uint64_t watchdog_pings = 0;
  uint64_t state_posts = 0;
  uint64_t refused = 0;  ///< inputs with a value that cannot be written (not finite)
};

/// Called at the start of every tick (tests and `hips run --simulate` feed the simulated chips
/// here). Returning false ends the loop (end of the simulated input).
class TickHook {
 public:
  virtual ~TickHook() = default;
  virtual bool before_tick() = 0;
};

class DeviceLoop {
 public:
  DeviceLoop(const LoopSettings& s, const NavSetup& nav, drivers::imu::ImuUnit& imu,
             hal::MonotonicClock& clock);
  DeviceLoop(const DeviceLoop&) = delete;
  DeviceLoop& operator=(const DeviceLoop&) = delete;

  /// The tag reader. service_in_loop: call its service() every tick (a reader whose I/O timeout
  /// is 0); false for a ThreadedTagReader, whose own thread does the I/O.
  void set_reader(drivers::rfid::TagReader* r, bool service_in_loop) {
    reader_ = r;
    service_reader_ = service_in_loop;
  }
  /// Receives every track row (a ChannelTrackSink on the I/O thread's track channel).
  void set_track(app::TrackSink* t) {
    track_ = t;
    sink_.next = t;
  }
  bool add_output(PoseOutput* o);
  /// The logs: every input is formatted once into its recording channel (the navigator gets the
  /// values as written), the health line goes to its journal; the thread writes them.
  void set_io(BackgroundIo* io) { io_ = io; }
  void set_notifier(SdNotifier* n) { notify_ = n; }
  void set_hook(TickHook* h) { hook_ = h; }
  /// Without set_io(): where the health line goes (nullptr: nowhere).
  void set_log(std::FILE* f) { log_ = f; }
  /// Every input event exactly as the navigator gets it, in order (tests, a second consumer).
  /// Called on the loop thread: must not block or allocate.
  using EventTap = void (*)(const hal::InputEvent& e, void* ctx);
  void set_event_tap(EventTap fn, void* ctx) {
    tap_ = fn;
    tap_ctx_ = ctx;
  }

  /// One iteration: wait for and process one IMU sample (or the failure of that wait), then the
  /// periodic work. False when the hook ended the input.
  bool tick();
  /// Runs tick() until *stop becomes non-zero (a signal handler sets it) or the hook ends the
  /// input, then finish(). Sends READY=1 first. Returns the number of ticks.
  uint64_t run(const volatile std::sig_atomic_t* stop);
  /// Ends the mission cleanly: the navigator's end row, last pose and health, the recording
  /// and track flushed to disk, the pose saved, STOPPING=1. Idempotent.
  void finish();

  const LoopHealth& health() const { return h_; }
  const app::Navigator& navigator() const { return nav_; }
  PoseReport current_pose(int64_t t_us) const;
  HealthReport current_health(int64_t t_us) const;

 private:
  class Sink final : public app::TrackSink {
   public:
    app::TrackSink* next = nullptr;
    void on_row(const app::TrackRow& row) override {
      if (next) next->on_row(row);
    }
  };
  void feed_tags(int64_t upper_us, int64_t now_us);
  /// Logs the row (n bytes of row_), shows ev_ to the tap, feeds it to the navigator.
  void deliver(std::size_t n);
  void take_mag(const MagSample& mag);
  void take_sample(const ImuSample& raw, int64_t now_us);
  void periodic(int64_t now_us);
  void report_status(const HealthReport& hr);
  /// `tmp` rows of the chips' temperatures (docs/formats.md), once per kTemperaturePeriodUs.
  void log_temperatures(int64_t now_us);
  static constexpr int64_t kTemperaturePeriodUs = 1'000'000;
  const char* log_state() const;
  uint64_t log_losses() const;  ///< write errors + ring overflows of the logs
  void send_line(const char* line, std::size_t n, int64_t now_us, const PoseReport* pose = nullptr);
  void save_pose_now(int64_t t_us);
  uint32_t flags() const;

  LoopSettings s_;
  drivers::imu::ImuUnit& imu_;
  hal::MonotonicClock& clock_;
  Sink sink_;
  app::Navigator nav_;
  drivers::rfid::TagReader* reader_ = nullptr;
  bool service_reader_ = false;
  app::TrackSink* track_ = nullptr;
  static constexpr int kMaxOutputs = 4;
  PoseOutput* outputs_[kMaxOutputs] = {};
  int n_outputs_ = 0;
  BackgroundIo* io_ = nullptr;
  SdNotifier* notify_ = nullptr;
  TickHook* hook_ = nullptr;
  std::FILE* log_ = stderr;
  int64_t (*wall_)() = nullptr;
  EventTap tap_ = nullptr;
  void* tap_ctx_ = nullptr;
  hal::InputEvent ev_;  ///< the input being delivered, reused every tick

  LoopHealth h_;
  int64_t period_ns_;
  bool have_imu_ = false;
  int64_t last_imu_us_ = 0;
  int64_t last_row_us_ = INT64_MIN;
  int64_t last_sample_clock_us_ = 0;  ///< loop clock at the last good sample
  bool started_ = false, finished_ = false;
  int64_t next_pose_us_ = 0, next_health_us_ = 0, next_state_us_ = 0, next_wd_us_ = 0;
  int64_t pose_period_us_ = 0, wd_period_us_ = 0;
  // Counters at the last health report, for the per-period flags.
  uint64_t last_report_samples_ = 0, last_report_missed_ = 0, last_report_overruns_ = 0,
           last_report_log_losses_ = 0;
  bool samples_lost_since_report_ = false;
  int64_t next_tmp_us_ = 0, last_imu_tmp_us_ = INT64_MIN, last_mag_tmp_us_ = INT64_MIN;
  char line_[640] = {};
  char row_[hal::kMaxRowBytes] = {};  ///< the recording row(s) of the input being delivered
};

}  // namespace hips::device
