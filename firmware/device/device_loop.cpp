#include "firmware/device/device_loop.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>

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
      period_ns_(
          static_cast<int64_t>(std::llround(1e9 / (s.imu_rate_hz > 0 ? s.imu_rate_hz : 104.0)))),
      pose_period_us_(s.pose_rate_hz > 0 ? static_cast<int64_t>(std::llround(1e6 / s.pose_rate_hz))
                                         : 0) {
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
  if (io_ && (io_->recording().stats().failing.load(std::memory_order_relaxed) ||
              log_losses() != last_report_log_losses_))
    f |= kFlagLogStopped;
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
  p.walking = nav_.activity() == estimation::Activity::kWalk;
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
  if (io_) {
    r.log_rows = io_->recording().stats().rows.load(std::memory_order_relaxed);
    r.log_errors = log_losses();
  }
  r.flags = flags();
  return r;
}

uint64_t DeviceLoop::log_losses() const {
  uint64_t n = 0;
  for (const LogChannel* c : {&io_->recording(), io_->track()})
    if (c)
      n += c->stats().write_errors.load(std::memory_order_relaxed) +
           c->stats().overflow_rows.load(std::memory_order_relaxed);
  return n;
}

void DeviceLoop::deliver(std::size_t n) {
  // One path for every input: logged, shown to the tap, then estimated, in that order.
  if (io_ && n > 0) io_->recording().push(row_, n);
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
    const std::size_t n = hal::format_tag_row(r, row_, sizeof row_, &ev_.tag);
    if (n == 0) {
      ++h_.refused;
      continue;
    }
    deliver(n);
    last_row_us_ = t;
    ++h_.tags;
  }
}

void DeviceLoop::take_mag(const MagSample& mag) {
  ev_.kind = hal::EventKind::kMag;
  const std::size_t n = hal::format_mag_row(mag, row_, sizeof row_, &ev_.mag);
  if (n == 0) {
    ++h_.refused;  // a value that is not finite: not passed on
    return;
  }
  deliver(n);
  last_row_us_ = std::max(last_row_us_, ev_.mag.t_us);
  ++h_.mags;
}

void DeviceLoop::take_sample(const ImuSample& raw, int64_t now_us) {
  // The navigator gets exactly what the log holds: a replay of the log is this run. Each value
  // is formatted once; the sample fed is the one the text denotes.
  ImuSample q;
  const std::size_t n_imu = hal::format_imu_rows(raw, row_, sizeof row_, &q);
  if (n_imu == 0) {
    ++h_.refused;  // a value that is not finite: not passed on
    return;
  }
  if (have_imu_) {
    const int64_t dt_ns = (q.t_us - last_imu_us_) * 1000;
    if (static_cast<double>(dt_ns) > s_.gap_periods * static_cast<double>(period_ns_)) {
      ++h_.gaps;
      const int64_t lost =
          std::llround(static_cast<double>(dt_ns) / static_cast<double>(period_ns_)) - 1;
      h_.missed += static_cast<uint64_t>(std::max<int64_t>(1, lost));
    }
  }
  have_imu_ = true;
  last_imu_us_ = q.t_us;
  ev_.kind = hal::EventKind::kImu;
  ev_.imu = q;
  deliver(n_imu);
  last_row_us_ = std::max(last_row_us_, q.t_us);
  ++h_.samples;
  const int64_t lat = clock_.now_ns() - raw.t_us * 1000;
  h_.max_latency_ns = std::max(h_.max_latency_ns, lat);
  if (lat > period_ns_) ++h_.overruns;
  last_sample_clock_us_ = now_us;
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
    if (mag_fresh) take_mag(mag);
    feed_tags(raw.t_us, now_us);
    take_sample(raw, now_us);
  } else {
    if (st == Status::kTimeout)
      ++h_.no_data;
    else if (st == Status::kNotReady)
      ++h_.not_ready;
    else
      ++h_.imu_errors;
    feed_tags(last_row_us_ == INT64_MIN ? now_us : last_row_us_, now_us);
  }
  periodic(clock_.now_ns() / 1000);
  return true;
}

void DeviceLoop::send_line(const char* line, std::size_t n, int64_t now_us,
                           const PoseReport* pose) {
  for (int i = 0; i < n_outputs_; ++i) {
    outputs_[i]->set_now_us(now_us);
    if (!(pose ? outputs_[i]->send_pose(*pose, line, n) : outputs_[i]->send(line, n)))
      ++h_.output_errors;
  }
}

void DeviceLoop::save_pose_now(int64_t t_us) {
  if (!io_) return;
  const PoseReport p = current_pose(t_us);
  PoseToSave s;
  s.wall_ns = wall_();
  s.t_us = t_us;
  s.x = p.x;
  s.y = p.y;
  s.heading_deg = p.heading_deg;
  s.sigma_m = p.sigma_m;
  s.heading_valid = nav_.stats().initialized;
  s.steps = p.steps;
  io_->post_pose(s);
  ++h_.state_posts;
}

const char* DeviceLoop::log_state() const {
  if (!io_) return "off";
  const LogStats& st = io_->recording().stats();
  if (st.failing.load(std::memory_order_relaxed)) return "RETRYING";
  return st.files_created.load(std::memory_order_relaxed) == 0 ? "waiting" : "ok";
}

void DeviceLoop::report_status(const HealthReport& hr) {
  const auto& ih = imu_.health();
  const drivers::imu::ChipTemperatures& t = imu_.temperatures();
  char temps[64] = "";
  int used = t.imu_valid ? std::snprintf(temps, sizeof temps, ", imu %.1f C", t.imu_c) : 0;
  if (t.mag_valid && used >= 0 && static_cast<std::size_t>(used) < sizeof temps)
    std::snprintf(temps + used, sizeof temps - static_cast<std::size_t>(used), ", mag %.1f C",
                  t.mag_c);
  // A reader that refused its configuration has stopped for good: the journal says why.
  const drivers::rfid::ReaderHealth rh =
      reader_ ? reader_->health() : drivers::rfid::ReaderHealth{};
  const char* reader_state = !reader_         ? "none"
                             : rh.refused     ? rh.error
                             : hr.reader_down ? "down"
                                              : "up";
  char status[512];
  int n = std::snprintf(
      status, sizeof status,
      "samples %llu, missed %llu, overruns %llu, imu errors %llu, drdy %s, tags %llu, "
      "reader %s, log %s, log losses %llu%s",
      static_cast<unsigned long long>(h_.samples), static_cast<unsigned long long>(h_.missed),
      static_cast<unsigned long long>(h_.overruns), static_cast<unsigned long long>(hr.imu_errors),
      ih.polling ? "silent (polling)" : "ok", static_cast<unsigned long long>(h_.tags),
      reader_state, log_state(), static_cast<unsigned long long>(hr.log_errors), temps);
  if (n < 0) return;
  if (notify_) notify_->status(status);
  if (!s_.health_to_log) return;
  n = std::snprintf(line_, sizeof line_, "hips run: health: %s, flags %X\n", status, hr.flags);
  if (n <= 0) return;
  const std::size_t len = std::min(static_cast<std::size_t>(n), sizeof line_ - 1);
  if (io_)
    io_->journal(line_, len);
  else if (log_)
    std::fwrite(line_, 1, len, log_);
}

void DeviceLoop::log_temperatures(int64_t now_us) {
  if (!io_ || now_us < next_tmp_us_) return;
  next_tmp_us_ = now_us + kTemperaturePeriodUs;
  const drivers::imu::ChipTemperatures& t = imu_.temperatures();
  // At the chip's stamp, or just after the rows already written (the recording stays in time
  // order).
  const auto put = [&](bool valid, double c, int64_t t_us, int64_t& last_t_us, const char* chip) {
    if (!valid || t_us == last_t_us) return;
    last_t_us = t_us;
    const int64_t at = last_row_us_ == INT64_MIN ? t_us : std::max(t_us, last_row_us_);
    const std::size_t n = hal::format_temperature_row(at, chip, c, row_, sizeof row_);
    if (n > 0) io_->recording().push(row_, n);
  };
  put(t.imu_valid, t.imu_c, t.imu_t_us, last_imu_tmp_us_, "imu");
  put(t.mag_valid, t.mag_c, t.mag_t_us, last_mag_tmp_us_, "mag");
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
  log_temperatures(now_us);
  if (io_) io_->tick(now_us);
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
    report_status(hr);
    last_report_samples_ = h_.samples;
    last_report_missed_ = h_.missed;
    last_report_overruns_ = h_.overruns;
    if (io_) last_report_log_losses_ = log_losses();
    samples_lost_since_report_ = false;
  }
  if (s_.state_period_us > 0 && now_us >= next_state_us_) {
    next_state_us_ = now_us + s_.state_period_us;
    save_pose_now(last_imu_us_);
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
  save_pose_now(last_imu_us_);
  if (io_) io_->finish();
}

}  // namespace hips::device
