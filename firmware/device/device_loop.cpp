#include "firmware/device/device_loop.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>

#include <unistd.h>

#include "hal/playback/recording_writer.hpp"

namespace hips::device {

using hal::Status;

DeviceLoop::DeviceLoop(const LoopSettings& s, const NavSetup& nav, drivers::imu::ImuUnit& imu,
                       hal::MonotonicClock& clock)
    : s_(s),
      imu_(imu),
      clock_(clock),
      nav_(nav.settings, nav.kind, nav.q_bs, nav.start, &sink_, nav.corrector),
      wall_(&wall_clock_ns),
      period_ns_(static_cast<int64_t>(std::llround(1e9 / (s.imu_rate_hz > 0 ? s.imu_rate_hz : 104.0)))),
      pose_period_us_(s.pose_rate_hz > 0 ? static_cast<int64_t>(std::llround(1e6 / s.pose_rate_hz)) : 0) {
  if (nav.calibration) nav_.set_calibration(*nav.calibration);
}

bool DeviceLoop::add_output(PoseOutput* o) {
  if (!o || n_outputs_ >= kMaxOutputs) return false;
  outputs_[n_outputs_++] = o;
  return true;
}

uint32_t DeviceLoop::flags() const {
  uint32_t f = 0;
  if (s_.resumed) f |= kFlagResumed;
  if (h_.samples == last_report_samples_ && h_.ticks > 0) f |= kFlagImuFault;
  if (reader_ && reader_->health().disconnected) f |= kFlagReaderDown;
  if (rec_ && rec_->stats().stopped) f |= kFlagLogStopped;
  if (!nav_.stats().initialized) f |= kFlagAligning;
  if (samples_lost_since_report_ || h_.missed != last_report_missed_ ||
      h_.overruns != last_report_overruns_)
    f |= kFlagSamplesLost;
  return f;
}

PoseReport DeviceLoop::current_pose(int64_t t_us) const {
  PoseReport p;
  p.t_us = t_us;
  const Vec2& xy = nav_.pdr().p();
  const Mat2& P = nav_.pdr().P();
  p.x = xy.x();
  p.y = xy.y();
  p.heading_deg = wrap_pi(nav_.heading_rad()) * kRadToDeg;
  p.sigma_m = std::sqrt(std::max(0.0, 0.5 * (P(0, 0) + P(1, 1))));
  p.walking = nav_.activity() == est::Activity::kWalk;
  p.steps = nav_.stats().steps;
  p.flags = flags();
  p.rfid_corrected = nav_.stats().corrections > 0;
  return p;
}

HealthReport DeviceLoop::current_health(int64_t t_us) const {
  HealthReport r;
  const auto& ih = imu_.health();
  r.t_us = t_us;
  r.samples = h_.samples;
  r.missed = h_.missed;
  r.overruns = h_.overruns;
  r.imu_errors = h_.imu_errors + ih.mag_errors;
  r.drdy_timeouts = ih.drdy_timeouts;
  r.polling = ih.polling;
  r.tags = h_.tags;
  r.reader_down = reader_ && reader_->health().disconnected;
  if (rec_) {
    r.log_rows = rec_->stats().rows;
    r.log_errors = rec_->stats().write_errors;
  }
  r.flags = flags();
  return r;
}

void DeviceLoop::deliver() {
  // One path for every input: logged, shown to the tap, then estimated, in that order.
  if (rec_) {
    switch (ev_.kind) {
      case hal::EventKind::kImu: rec_->write_imu(ev_.imu); break;
      case hal::EventKind::kMag: rec_->write_mag(ev_.mag); break;
      case hal::EventKind::kTag: rec_->write_tag(ev_.tag); break;
      case hal::EventKind::kAnnotation: break;
    }
  }
  if (tap_) tap_(ev_, tap_ctx_);
  nav_.on_event(ev_);
}

void DeviceLoop::feed_tags(int64_t upper_us, int64_t now_us) {
  if (!reader_) return;
  if (service_reader_) reader_->service(now_us);
  TagRead r;
  for (int i = 0; i < s_.max_tags_per_tick && reader_->poll(r); ++i) {
    // The recording must stay in time order (a replay skips rows that go back), so a read is
    // placed between the last row written and the sample this tick processes.
    // Never at the stamp of an IMU sample already written: the reader would hand the read back
    // before that sample (see tick()).
    int64_t lo = last_row_us_ == INT64_MIN ? r.t_us : last_row_us_;
    if (have_imu_) lo = std::max(lo, last_imu_us_ + 1);
    const int64_t t = std::min(std::max(r.t_us, lo), std::max(upper_us, lo));
    if (t != r.t_us) ++h_.tags_retimed;
    r.t_us = t;
    ev_.kind = hal::EventKind::kTag;
    ev_.tag = r;
    deliver();
    last_row_us_ = t;
    ++h_.tags;
  }
}

bool DeviceLoop::tick() {
  if (hook_ && !hook_->before_tick()) return false;
  ++h_.ticks;
  ImuSample raw;
  MagSample mag;
  bool mag_fresh = false;
  const Status st = imu_.next(raw, mag, mag_fresh);
  const int64_t now_us = clock_.now_ns() / 1000;
  if (st == Status::kOk) {
    // Order within one tick: the magnetometer sample (stamped by its own time, never after the
    // IMU sample: ImuUnit::next), the tag reads, then the IMU sample. That is time order, the
    // order RecordingReader hands them back, so the live and the replayed navigator see one
    // sequence.
    if (mag_fresh) {
      ev_.kind = hal::EventKind::kMag;
      ev_.mag = hal::RecordingWriter::quantize(mag);
      deliver();
      last_row_us_ = std::max(last_row_us_, ev_.mag.t_us);
      ++h_.mags;
    }
    feed_tags(raw.t_us, now_us);
    // The navigator gets exactly what the log holds: a replay of the log is this run.
    const ImuSample q = hal::RecordingWriter::quantize(raw);
    if (have_imu_) {
      const int64_t dt_ns = (q.t_us - last_imu_us_) * 1000;
      if (static_cast<double>(dt_ns) > s_.gap_periods * static_cast<double>(period_ns_)) {
        ++h_.gaps;
        const int64_t lost = std::llround(static_cast<double>(dt_ns) / static_cast<double>(period_ns_)) - 1;
        h_.missed += static_cast<uint64_t>(std::max<int64_t>(1, lost));
      }
    }
    have_imu_ = true;
    last_imu_us_ = q.t_us;
    ev_.kind = hal::EventKind::kImu;
    ev_.imu = q;
    deliver();
    last_row_us_ = std::max(last_row_us_, q.t_us);
    ++h_.samples;
    const int64_t lat = clock_.now_ns() - raw.t_us * 1000;
    h_.max_latency_ns = std::max(h_.max_latency_ns, lat);
    if (lat > period_ns_) ++h_.overruns;
    last_sample_clock_us_ = now_us;
  } else {
    if (st == Status::kTimeout) ++h_.no_data;
    else if (st == Status::kNotReady) ++h_.not_ready;
    else ++h_.imu_errors;
    feed_tags(last_row_us_ == INT64_MIN ? now_us : last_row_us_, now_us);
  }
  periodic(clock_.now_ns() / 1000);
  return true;
}

void DeviceLoop::send_line(const char* line, std::size_t n, int64_t now_us, const PoseReport* pose) {
  for (int i = 0; i < n_outputs_; ++i) {
    outputs_[i]->set_now_us(now_us);
    if (!(pose ? outputs_[i]->send_pose(*pose, line, n) : outputs_[i]->send(line, n))) ++h_.output_errors;
  }
}

void DeviceLoop::save_pose_now(int64_t t_us) {
  if (!io_) return;
  const PoseReport p = current_pose(t_us);
  io_->post_pose(nullptr, wall_(), t_us, p.x, p.y, p.heading_deg, nav_.stats().initialized,
                 p.sigma_m, p.steps);
  ++h_.state_posts;
}

void DeviceLoop::periodic(int64_t now_us) {
  if (!started_) {
    started_ = true;
    next_pose_us_ = now_us + pose_period_us_;
    next_health_us_ = now_us + s_.health_period_us;
    next_state_us_ = now_us + s_.state_period_us;
    if (notify_ && notify_->watchdog_usec() > 0) wd_period_us_ = notify_->watchdog_usec() / 2;
    next_wd_us_ = now_us;
    last_sample_clock_us_ = now_us;
  }
  if (rec_) rec_->tick(now_us);
  if (pose_period_us_ > 0 && now_us >= next_pose_us_) {
    next_pose_us_ += pose_period_us_;
    if (next_pose_us_ <= now_us) next_pose_us_ = now_us + pose_period_us_;  // after a stall
    const PoseReport pose = current_pose(last_row_us_ == INT64_MIN ? 0 : last_imu_us_);
    const std::size_t n = format_pose(s_.unit_id.c_str(), pose, line_, sizeof line_);
    if (n > 0) {
      send_line(line_, n, now_us, &pose);
      ++h_.poses_sent;
    }
  }
  if (s_.health_period_us > 0 && now_us >= next_health_us_) {
    next_health_us_ = now_us + s_.health_period_us;
    const HealthReport hr = current_health(last_imu_us_);
    const std::size_t n = format_health(s_.unit_id.c_str(), hr, line_, sizeof line_);
    if (n > 0) {
      send_line(line_, n, now_us);
      ++h_.health_sent;
    }
    const auto& ih = imu_.health();
    char status[200];
    std::snprintf(status, sizeof status,
                  "samples %llu, missed %llu, overruns %llu, imu errors %llu, drdy %s, tags %llu, "
                  "reader %s, log %s",
                  static_cast<unsigned long long>(h_.samples), static_cast<unsigned long long>(h_.missed),
                  static_cast<unsigned long long>(h_.overruns),
                  static_cast<unsigned long long>(hr.imu_errors), ih.polling ? "silent (polling)" : "ok",
                  static_cast<unsigned long long>(h_.tags),
                  !reader_ ? "none" : (hr.reader_down ? "down" : "up"),
                  !rec_ ? "off" : (rec_->stats().stopped ? "STOPPED" : "ok"));
    if (s_.health_to_log && log_) std::fprintf(log_, "hips run: health: %s, flags %X\n", status, hr.flags);
    if (notify_) notify_->status(status);
    last_report_samples_ = h_.samples;
    last_report_missed_ = h_.missed;
    last_report_overruns_ = h_.overruns;
    samples_lost_since_report_ = false;
  }
  if (s_.state_period_us > 0 && now_us >= next_state_us_) {
    next_state_us_ = now_us + s_.state_period_us;
    save_pose_now(last_imu_us_);
  }
  if (track_file_ && now_us >= next_track_flush_us_) {
    next_track_flush_us_ = now_us + 1'000'000;
    // The track is the live output: as durable as the recording (fflush here, fsync off-loop).
    if (std::fflush(track_file_) != 0) ++h_.track_errors;
    else if (io_) io_->request_sync(1, fileno(track_file_));
  }
  if (notify_ && wd_period_us_ > 0 && now_us >= next_wd_us_) {
    const bool imu_alive = s_.watchdog_imu_timeout_us <= 0 ||
                           now_us - last_sample_clock_us_ <= s_.watchdog_imu_timeout_us;
    if (imu_alive && notify_->watchdog()) ++h_.watchdog_pings;
    next_wd_us_ = now_us + wd_period_us_;
  }
}

uint64_t DeviceLoop::run(const volatile std::sig_atomic_t* stop) {
  if (notify_) notify_->ready();
  uint64_t n = 0;
  while (!(stop && *stop)) {
    if (!tick()) break;
    ++n;
  }
  finish();
  return n;
}

void DeviceLoop::finish() {
  if (finished_) return;
  finished_ = true;
  if (notify_) notify_->stopping();
  nav_.finish();
  const int64_t now_us = clock_.now_ns() / 1000;
  const PoseReport pose = current_pose(last_imu_us_);
  const std::size_t n = format_pose(s_.unit_id.c_str(), pose, line_, sizeof line_);
  if (n > 0 && n_outputs_ > 0) {
    send_line(line_, n, now_us, &pose);
    ++h_.poses_sent;
  }
  if (rec_) rec_->close();
  if (track_file_) {
    if (io_) io_->drop(1);
    if (std::fflush(track_file_) != 0 || (::fsync(fileno(track_file_)) != 0 && errno != EINVAL)) ++h_.track_errors;
  }
  save_pose_now(last_imu_us_);
  if (io_) io_->wait_idle();
}

}  // namespace hips::device
