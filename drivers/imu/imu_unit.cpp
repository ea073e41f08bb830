#include "drivers/imu/imu_unit.hpp"

namespace hips::drivers::imu {

ImuUnit::ImuUnit(Lsm6dsox& imu, Lis3mdl* mag, hal::DataReadyLine* drdy, Timebase& tb,
                 const ImuUnitConfig& cfg)
    : imu_(imu), mag_(mag), drdy_(drdy), tb_(tb), cfg_(cfg) {
  // Without a line there is nothing to wait for: start in polling mode.
  health_.polling = drdy_ == nullptr;
  static constexpr double kOdrHz[] = {0.0, 12.5, 26.0, 52.0, 104.0, 208.0, 417.0, 833.0};
  const auto code = static_cast<std::size_t>(imu_.config().odr);
  if (code > 0 && code < 8) nominal_period_ns_ = static_cast<int64_t>(1e9 / kOdrHz[code]);
}

Status ImuUnit::init() {
  const Status s = imu_.init();
  if (s != Status::kOk) next_imu_init_ns_ = tb_.now_ns() + cfg_.reinit_backoff_ns;
  if (mag_ != nullptr && mag_->init() != Status::kOk)
    next_mag_init_ns_ = tb_.now_ns() + cfg_.reinit_backoff_ns;
  return s;
}

void ImuUnit::service_chips() {
  const int64_t now = tb_.now_ns();
  if (!imu_.running() && now >= next_imu_init_ns_) {
    if (imu_.init() != Status::kOk) next_imu_init_ns_ = now + cfg_.reinit_backoff_ns;
  }
  if (mag_ != nullptr && !mag_->running() && now >= next_mag_init_ns_) {
    if (mag_->init() != Status::kOk) next_mag_init_ns_ = now + cfg_.reinit_backoff_ns;
  }
}

Status ImuUnit::data_in_status(bool& ready) {
  uint8_t st = 0;
  const Status s = imu_.read_status(st);
  ready = s == Status::kOk && (st & lsm6dsox::bits::STATUS_GDA) != 0 &&
          (st & lsm6dsox::bits::STATUS_XLDA) != 0;
  return s;
}

ImuUnit::Wait ImuUnit::wait_for_data(int64_t& t_ns) {
  if (!health_.polling) {
    const hal::DataReadyEvent ev = drdy_->wait(cfg_.drdy_timeout_ms);
    if (ev.status == Status::kOk) {
      consecutive_timeouts_ = 0;
      t_ns = ev.t_ns;
      return Wait::kEdge;
    }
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
    // Read STATUS anyway: a latched or lost interrupt must not stall the loop, and reading the
    // outputs re-arms a latched pin.
    bool ready = false;
    if (data_in_status(ready) != Status::kOk) return Wait::kError;
    if (!ready) return Wait::kNothing;
    t_ns = tb_.now_ns();
    return Wait::kData;
  }
  for (int i = 0; i < cfg_.poll_max_slices; ++i) {
    if (drdy_ != nullptr) {
      const hal::DataReadyEvent ev = drdy_->wait(cfg_.poll_slice_ms);
      if (ev.status == Status::kOk) {
        // The line is alive again; trust it after a few edges in a row.
        if (++consecutive_edges_in_poll_ >= cfg_.edges_to_leave_poll) {
          health_.polling = false;
          consecutive_timeouts_ = 0;
        }
        t_ns = ev.t_ns;
        return Wait::kEdge;
      }
      consecutive_edges_in_poll_ = 0;
    } else {
      tb_.sleep_ns(static_cast<int64_t>(cfg_.poll_slice_ms) * 1'000'000);
    }
    bool ready = false;
    if (data_in_status(ready) != Status::kOk) return Wait::kError;
    if (ready) {
      t_ns = tb_.now_ns();
      return Wait::kData;
    }
  }
  return Wait::kNothing;
}

Status ImuUnit::read_imu(int64_t t_ns, ImuSample& imu) {
  Lsm6dsoxSample s;
  const Status r = imu_.read(s);
  if (r != Status::kOk) {
    ++health_.imu_errors;
    return r;
  }
  imu.t_us = t_ns / 1000;
  imu.acc = cfg_.imu_axes.apply(s.acc_mps2);
  imu.gyr = cfg_.imu_axes.apply(s.gyr_rads);
  imu.has_acc = true;
  imu.has_gyr = true;
  return Status::kOk;
}

void ImuUnit::read_mag(int64_t t_ns, MagSample& mag, bool& fresh) {
  fresh = false;
  if (mag_ == nullptr || !mag_->running()) return;
  Lis3mdlSample s;
  bool is_new = false;
  if (mag_->read(s, is_new) != Status::kOk) {
    ++health_.mag_errors;
    return;
  }
  if (!is_new) return;
  if (s.overrun) ++health_.mag_overruns;
  mag.t_us = t_ns / 1000;
  mag.mag = cfg_.mag_axes.apply(s.mag_ut);
  fresh = true;
  ++health_.mag_samples;
}

Status ImuUnit::next(ImuSample& imu, MagSample& mag, bool& mag_fresh) {
  mag_fresh = false;
  service_chips();
  if (!imu_.running()) {
    // Do not let a caller spin at full CPU while the chip is down: wait about one timeout.
    tb_.sleep_ns(static_cast<int64_t>(cfg_.drdy_timeout_ms) * 1'000'000);
    return Status::kNotReady;
  }

  int64_t t_ns = 0;
  const Wait w = wait_for_data(t_ns);
  if (w == Wait::kError) {
    ++health_.imu_errors;
    return Status::kIoError;
  }
  if (w == Wait::kNothing) {
    ++health_.no_data;
    // A chip that went silent may have reset itself (power-down is its reset state), and the
    // per-sample check never runs without samples: sweep the whole table now.
    for (std::size_t i = 0; i < imu_.config_table().n; ++i)
      if (imu_.check_next_register() != Status::kOk) break;
    return Status::kTimeout;
  }
  const Status r = read_imu(t_ns, imu);
  if (r != Status::kOk) return r;
  if (t_ns <= last_imu_t_ns_) {
    // A stamp that does not advance would give the estimator dt <= 0: drop it, count it.
    ++health_.backwards_stamps;
    return Status::kTimeout;
  }
  if (health_.samples > 0) {
    const int64_t step = t_ns - last_imu_t_ns_;
    if (step > health_.max_step_ns) health_.max_step_ns = step;
    if (nominal_period_ns_ > 0 &&
        static_cast<double>(step) > cfg_.gap_periods * static_cast<double>(nominal_period_ns_))
      ++health_.gaps;
  }
  last_imu_t_ns_ = t_ns;
  ++health_.samples;
  if (w == Wait::kEdge) {
    ++health_.edge_samples;
  } else {
    ++health_.polled_samples;
  }
  read_mag(t_ns, mag, mag_fresh);

  // Periodic configuration check, one register per call, alternating between the chips.
  if (cfg_.check_every_n > 0 && ++tick_ % static_cast<uint32_t>(cfg_.check_every_n) == 0) {
    const bool mag_turn = mag_ != nullptr && (tick_ / static_cast<uint32_t>(cfg_.check_every_n)) % 2 == 0;
    if (mag_turn) {
      if (mag_->running()) (void)mag_->check_next_register();
    } else {
      (void)imu_.check_next_register();
    }
  }
  return Status::kOk;
}

}  // namespace hips::drivers::imu
