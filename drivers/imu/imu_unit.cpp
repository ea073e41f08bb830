#include "drivers/imu/imu_unit.hpp"

#include <algorithm>
#include <cmath>

namespace hips::drivers::imu {
namespace {

using namespace lsm6dsox;

/// Die temperatures outside this band are no reading of a working part (-40..+85 °C rated).
constexpr double kMinDieC = -55.0, kMaxDieC = 125.0;
constexpr int64_t kDefaultPeriodNs = 10'000'000;
/// How far (us) a mag stamp may fall before the last IMU stamp and still be moved after it.
constexpr int64_t kMagReorderUs = 500;

/// Words per FIFO sample set: timestamp, gyro, accel.
constexpr int64_t kWordsPerSet = 3;

}  // namespace

int64_t batch_read_bytes(int64_t sets) {
  constexpr int64_t kTransfers = 5;  // status, timestamp, FIFO, WHO_AM_I, magnetometer
  constexpr int64_t kFixed = 2 + 4 + 1 + static_cast<int64_t>(Lis3mdl::kBurstLen) + 3 * kTransfers;
  return kFixed + sets * kWordsPerSet * static_cast<int64_t>(kFifoWordLen);
}

uint16_t fifo_watermark_for(const WatermarkBudget& b) {
  if (!(b.odr_hz > 0.0)) return 1;
  const auto period_ns = static_cast<int64_t>(1e9 / b.odr_hz);
  const uint16_t cap = max_fifo_watermark(b.odr_hz, 0);
  uint16_t n = 1;
  while (n < cap) {
    const int64_t next = n + 1;
    const int64_t first_sample_ns =
        (next - 1) * period_ns + b.wake_ns + batch_read_bytes(next) * b.byte_ns;
    if (first_sample_ns > b.latency_ns) break;
    n = static_cast<uint16_t>(next);
  }
  return n;
}

uint16_t max_fifo_watermark(double odr_hz, int64_t stall_ns) {
  constexpr int64_t kFifoSets = static_cast<int64_t>(kFifoWords) / kWordsPerSet;
  constexpr int64_t kCap = kFifoSets / 2;  // Lsm6dsox::fifo_watermark_words caps here
  const int64_t stall_sets =
      odr_hz > 0.0 ? static_cast<int64_t>(std::ceil(static_cast<double>(stall_ns) * 1e-9 * odr_hz))
                   : 0;
  return static_cast<uint16_t>(std::max<int64_t>(1, std::min(kCap, kFifoSets - stall_sets)));
}

ImuUnit::ImuUnit(Lsm6dsox& imu, Lis3mdl* mag, hal::DataReadyLine* drdy, Timebase& tb,
                 const ImuUnitConfig& cfg)
    : imu_(imu), mag_(mag), drdy_(drdy), tb_(tb), cfg_(cfg) {
  // Without a line there is nothing to wait for: start in polling mode.
  health_.polling = drdy_ == nullptr;
  const double hz = odr_hz(imu_.config().odr);
  period_ns_ = hz > 0.0 ? static_cast<int64_t>(1e9 / hz) : kDefaultPeriodNs;
  period_ticks_ = std::max<int64_t>(1, period_ns_ / kTimestampLsbNs);
  // The watermark fills in `sets` periods; wait that plus a margin, rounded up to whole ms.
  const int64_t sets = std::max<int64_t>(1, imu_.config().fifo_watermark_samples);
  const int64_t wait_ns = (sets + cfg_.wait_extra_periods) * period_ns_;
  wait_timeout_ms_ = static_cast<int>((wait_ns + 999'999) / 1'000'000);
  poll_slice_ns_ = period_ns_ / std::max(1, cfg_.poll_slices_per_period);
}

Status ImuUnit::init() {
  batch_n_ = batch_i_ = 0;
  have_g_ = have_a_ = have_ts_ = false;
  const Status s = imu_.init();
  if (s != Status::kOk) next_imu_init_ns_ = tb_.now_ns() + cfg_.reinit_backoff_ns;
  if (mag_ != nullptr && mag_->init() != Status::kOk)
    next_mag_init_ns_ = tb_.now_ns() + cfg_.reinit_backoff_ns;
  return s;
}

void ImuUnit::service_chips() {
  const int64_t now = tb_.now_ns();
  if (!imu_.running() && now >= next_imu_init_ns_) {
    have_g_ = have_a_ = have_ts_ = false;
    if (imu_.init() != Status::kOk) next_imu_init_ns_ = now + cfg_.reinit_backoff_ns;
  }
  if (mag_ != nullptr && !mag_->running() && now >= next_mag_init_ns_) {
    if (mag_->init() != Status::kOk) next_mag_init_ns_ = now + cfg_.reinit_backoff_ns;
  }
}

Status ImuUnit::check_presence_if_due() {
  const int64_t now = tb_.now_ns();
  if (last_presence_ns_ != INT64_MIN && now - last_presence_ns_ < cfg_.presence_check_ns)
    return Status::kOk;
  last_presence_ns_ = now;
  const Status s = imu_.check_presence();
  if (s == Status::kNotFound) ++health_.implausible;
  return s;
}

void ImuUnit::note_temperature(bool imu_chip, double c, int64_t t_ns) {
  const bool ok = c >= kMinDieC && c <= kMaxDieC;
  if (imu_chip) {
    temps_.imu_valid = ok;
    if (ok) {
      temps_.imu_c = c;
      temps_.imu_t_us = t_ns / 1000;
    }
  } else {
    temps_.mag_valid = ok;
    if (ok) {
      temps_.mag_c = c;
      temps_.mag_t_us = t_ns / 1000;
    }
  }
}

void ImuUnit::emit(int64_t ticks) {
  have_g_ = have_a_ = false;
  if (!have_ts_ || batch_n_ == kMaxBatch) {
    ++health_.bad_words;  // no chip time for this set (its timestamp word was overwritten)
    return;
  }
  ImuSample& s = batch_[batch_n_++];
  s.t_us = chip_clock_.to_mono_ns(ticks) / 1000;
  s.acc = cfg_.imu_axes.apply(a_);
  s.gyr = cfg_.imu_axes.apply(g_);
  s.has_acc = s.has_gyr = true;
}

void ImuUnit::parse_batch(std::size_t words) {
  const Lsm6dsoxConfig& c = imu_.config();
  for (std::size_t w = 0; w < words; ++w) {
    const uint8_t* p = &words_[w * kFifoWordLen];
    const uint8_t* d = p + 1;
    switch (tag::sensor(p[0])) {
      case tag::kTimestamp:
        ts_ticks_ = chip_clock_.unwrap(le32(d));
        have_ts_ = true;
        sets_since_ts_ = 0;
        break;
      case tag::kGyro:
        if (have_g_) ++health_.bad_words;  // its accel partner was lost (overrun)
        g_ = Lsm6dsox::gyro_si(d, c);
        have_g_ = true;
        break;
      case tag::kAccel:
        if (have_a_) ++health_.bad_words;
        a_ = Lsm6dsox::accel_si(d, c);
        have_a_ = true;
        break;
      case tag::kTemperature:
        note_temperature(true, Lsm6dsox::temp_c(d),
                         have_ts_ ? chip_clock_.to_mono_ns(ts_ticks_) : tb_.now_ns());
        break;
      case tag::kConfigChange: break;
      default:  // tag 0 or a sensor we never batch: not a word of this configuration
        ++health_.bad_words;
        break;
    }
    if (have_g_ && have_a_) emit(ts_ticks_ + sets_since_ts_++ * period_ticks_);
  }
}

Status ImuUnit::fetch_batch(bool& got) {
  got = false;
  Status s = check_presence_if_due();
  if (s != Status::kOk) return s;
  FifoStatus st;
  s = imu_.read_fifo_status(st);
  if (s == Status::kBadValue) {
    ++health_.implausible;
    last_presence_ns_ = INT64_MIN;  // look at WHO_AM_I now
    (void)check_presence_if_due();
    return Status::kIoError;
  }
  if (s != Status::kOk) return s;
  if (st.overrun) {
    // The oldest words were overwritten: what comes first may be half a set whose timestamp
    // is gone. Start over at the next timestamp word.
    ++health_.fifo_overruns;
    have_ts_ = have_g_ = have_a_ = false;
  }
  if (st.words == 0) return Status::kOk;
  uint32_t ticks = 0;
  const int64_t before = tb_.now_ns();
  s = imu_.read_timestamp(ticks);
  const int64_t after = tb_.now_ns();
  if (s != Status::kOk) return s;
  (void)chip_clock_.observe(ticks, before, after);
  s = imu_.read_fifo(words_.data(), st.words);
  if (s != Status::kOk) return s;
  ++health_.fifo_reads;
  batch_n_ = batch_i_ = 0;
  parse_batch(st.words);
  health_.max_batch = std::max(health_.max_batch, static_cast<uint32_t>(batch_n_));
  health_.clock_jumps = chip_clock_.jumps();
  health_.clock_drift_ppm = chip_clock_.drift_ppm();
  got = batch_n_ > 0;
  return Status::kOk;
}

ImuUnit::Wait ImuUnit::wait_for_batch() {
  const hal::DataReadyEvent ev = drdy_->wait(wait_timeout_ms_);
  const bool edge = ev.status == Status::kOk;
  if (edge) {
    consecutive_timeouts_ = 0;
  } else {
    if (ev.status == Status::kTimeout) {
      ++health_.drdy_timeouts;
    } else {
      ++health_.drdy_errors;
    }
    if (++consecutive_timeouts_ >= cfg_.silent_waits_to_poll) {
      health_.polling = true;
      ++health_.poll_mode_entries;
      consecutive_edges_in_poll_ = 0;
    }
  }
  // Look at the FIFO either way: the watermark level may not have fallen since the last read
  // (no new edge), or the line is dead while the chip is not.
  bool got = false;
  if (fetch_batch(got) != Status::kOk) return Wait::kError;
  if (!got) return Wait::kNothing;
  batch_from_edge_ = edge;
  return edge ? Wait::kEdge : Wait::kData;
}

ImuUnit::Wait ImuUnit::poll_for_batch() {
  const int slices = std::max(1, cfg_.poll_budget_periods * cfg_.poll_slices_per_period);
  const int slice_ms = static_cast<int>(std::max<int64_t>(1, poll_slice_ns_ / 1'000'000));
  for (int i = 0; i < slices; ++i) {
    bool edge = false;
    if (drdy_ != nullptr) {
      edge = drdy_->wait(slice_ms).status == Status::kOk;
      if (!edge) {
        consecutive_edges_in_poll_ = 0;
      } else if (++consecutive_edges_in_poll_ >= cfg_.edges_to_leave_poll) {
        // The line is alive again; trust it after a few edges in a row.
        health_.polling = false;
        consecutive_timeouts_ = 0;
      }
    } else {
      tb_.sleep_ns(poll_slice_ns_);
    }
    bool got = false;
    if (fetch_batch(got) != Status::kOk) return Wait::kError;
    if (got) {
      batch_from_edge_ = edge;
      return edge ? Wait::kEdge : Wait::kData;
    }
  }
  return Wait::kNothing;
}

void ImuUnit::sweep_registers() {
  // A chip that went silent may have reset itself (power-down is its reset state), and the
  // per-sample check never runs without samples: sweep the whole table now.
  for (std::size_t i = 0; i < imu_.config_table().n; ++i)
    if (imu_.check_next_register() != Status::kOk) break;
}

int64_t ImuUnit::mag_stamp_ns(int64_t read_start_ns, bool overrun) {
  const int64_t read_ns = tb_.now_ns();
  if (mag_drdy_ == nullptr) return read_ns;
  // DRDY rises when a sample is ready and falls when the outputs are read. The newest edge
  // before the read belongs to the sample read; one that rose during the read is the next
  // sample's and is kept for it.
  int64_t edge_ns = mag_edge_held_ ? mag_edge_ns_ : INT64_MIN;
  mag_edge_held_ = false;
  const hal::DataReadyEvent ev = mag_drdy_->wait(0);
  if (ev.status == Status::kOk) {
    if (ev.t_ns <= read_start_ns) {
      edge_ns = ev.t_ns;
    } else {
      mag_edge_ns_ = ev.t_ns;
      mag_edge_held_ = true;
    }
  }
  if (edge_ns == INT64_MIN) {
    ++health_.mag_read_stamps;  // no edge for this sample: read time
    return read_ns;
  }
  if (overrun) {
    // The line stayed high while the chip went on sampling: what was read is the newest sample,
    // a whole number of periods after the edge.
    const int64_t p = mag_->period_ns();
    if (p > 0) edge_ns += (read_start_ns - edge_ns) / p * p;
  }
  ++health_.mag_edge_stamps;
  return edge_ns;
}

bool ImuUnit::read_mag(MagSample& out) {
  if (mag_ == nullptr || !mag_->running()) return false;
  Lis3mdlSample s;
  bool is_new = false;
  const int64_t read_start_ns = tb_.now_ns();
  if (mag_->read(s, is_new) != Status::kOk) {
    ++health_.mag_errors;
    return false;
  }
  if (!is_new) return false;
  if (s.overrun) ++health_.mag_overruns;
  const int64_t t_ns = mag_stamp_ns(read_start_ns, s.overrun);
  if (mag_->config().temperature) note_temperature(false, s.temp_c, t_ns);
  out.t_us = t_ns / 1000;
  out.mag = cfg_.mag_axes.apply(s.mag_ut);
  const int64_t last_imu_us = last_imu_t_ns_ / 1000;
  if (out.t_us <= last_imu_us) {
    // Older than an IMU sample already handed out. Within the IMU stamps' own error it goes
    // just after that sample; anything older would break the time order: dropped, counted.
    if (last_imu_t_ns_ == INT64_MIN || last_imu_us - out.t_us > kMagReorderUs) {
      ++health_.mag_late;
      return false;
    }
    out.t_us = last_imu_us + 1;
  }
  ++health_.mag_samples;
  return true;
}

void ImuUnit::pair_mag(int64_t imu_t_us, MagSample& mag, bool& fresh) {
  // A mag sample goes out with the first IMU sample not older than it (consumers write it
  // first); one stamped later waits for the next IMU sample.
  if (mag_held_ && held_mag_.t_us <= imu_t_us) {
    mag = held_mag_;
    fresh = true;
    mag_held_ = false;
  }
  MagSample m;
  if (!read_mag(m)) return;
  if (m.t_us <= imu_t_us) {
    if (fresh) ++health_.mag_overruns;  // two for one IMU sample: the newer wins
    mag = m;
    fresh = true;
    return;
  }
  if (mag_held_) ++health_.mag_overruns;
  held_mag_ = m;
  mag_held_ = true;
}

Status ImuUnit::deliver(ImuSample& imu, MagSample& mag, bool& mag_fresh) {
  const ImuSample& s = batch_[batch_i_++];
  const int64_t t_ns = s.t_us * 1000;
  if (t_ns <= last_imu_t_ns_) {
    // A stamp that does not advance would give the estimator dt <= 0: drop it, count it.
    ++health_.backwards_stamps;
    return Status::kTimeout;
  }
  pair_mag(s.t_us, mag, mag_fresh);
  if (health_.samples > 0) {
    const int64_t step = t_ns - last_imu_t_ns_;
    health_.max_step_ns = std::max(health_.max_step_ns, step);
    if (static_cast<double>(step) > cfg_.gap_periods * static_cast<double>(period_ns_))
      ++health_.gaps;
  }
  last_imu_t_ns_ = t_ns;
  ++health_.samples;
  if (batch_from_edge_) {
    ++health_.edge_samples;
  } else {
    ++health_.polled_samples;
  }
  imu = s;
  // Periodic configuration check, one register per call, alternating between the chips.
  if (cfg_.check_every_n > 0 && ++tick_ % static_cast<uint32_t>(cfg_.check_every_n) == 0) {
    const bool mag_turn =
        mag_ != nullptr && (tick_ / static_cast<uint32_t>(cfg_.check_every_n)) % 2 == 0;
    if (mag_turn) {
      if (mag_->running()) (void)mag_->check_next_register();
    } else {
      (void)imu_.check_next_register();
    }
  }
  return Status::kOk;
}

Status ImuUnit::next(ImuSample& imu, MagSample& mag, bool& mag_fresh) {
  mag_fresh = false;
  if (batch_i_ < batch_n_) return deliver(imu, mag, mag_fresh);
  service_chips();
  if (!imu_.running()) {
    // Do not let a caller spin at full CPU while the chip is down: wait about one timeout.
    tb_.sleep_ns(static_cast<int64_t>(wait_timeout_ms_) * 1'000'000);
    return Status::kNotReady;
  }
  const Wait w = health_.polling ? poll_for_batch() : wait_for_batch();
  if (w == Wait::kError) {
    ++health_.imu_errors;
    return Status::kIoError;
  }
  if (w == Wait::kNothing) {
    ++health_.no_data;
    sweep_registers();
    return Status::kTimeout;
  }
  return deliver(imu, mag, mag_fresh);
}

}  // namespace hips::drivers::imu
