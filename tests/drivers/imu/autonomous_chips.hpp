// The simulated chips sampling on their own clock while the host waits or sleeps
// (sim::WaitHook), and a unit over them: shared by the FIFO, watermark and mag-stamp tests.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <vector>

#include "drivers/imu/imu_unit.hpp"
#include "drivers/imu/sim/sim_imu_rig.hpp"

namespace hips::drivers::imu::test_support {

using hal::Status;

inline constexpr double kAccLsb = 0.244e-3 * kGravity;  // ±8 g
inline constexpr double kGyrLsb = 35e-3 * kDegToRad;    // ±1000 dps
/// Stamp tolerance: 25 us counter ticks, the counter read somewhere inside a ~0.16 ms transfer.
inline constexpr int64_t kTickUs = 40;

inline Vec3 acc_at(int64_t t_ns) {
  const double t = static_cast<double>(t_ns) * 1e-9;
  return Vec3(2.0 * std::sin(11.0 * t), 0.5 * std::cos(3.0 * t),
              kGravity + 3.0 * std::cos(11.0 * t));
}
inline Vec3 gyr_at(int64_t t_ns) {
  const double t = static_cast<double>(t_ns) * 1e-9;
  return Vec3(0.4 * std::sin(11.0 * t), 0.3 * std::cos(7.0 * t), 0.2);
}

/// The field the LIS3MDL sees: turning slowly, so each sample differs from the last (uT).
inline Vec3 mag_at(int64_t t_ns) {
  const double t = static_cast<double>(t_ns) * 1e-9;
  return Vec3(20.0 * std::cos(0.7 * t), -20.0 * std::sin(0.7 * t), -40.0);
}

/// The chips sampling on their own clock: every ODR period the LSM6DSOX takes a sample (and the
/// LIS3MDL every 12.5 ms), whether or not the host is looking.
struct AutonomousChips : sim::WaitHook {
  sim::SimImuRig& rig;
  int64_t period_ns;
  int64_t next_ns;
  int64_t next_mag_ns;
  double imu_temp_c = 31.25, mag_temp_c = 28.5;
  std::vector<int64_t> produced;  ///< true sample times, in order

  /// The first sample comes `phase_ns` from now (default: one period).
  AutonomousChips(sim::SimImuRig& r, double odr_hz, int64_t phase_ns = 0)
      : rig(r),
        period_ns(static_cast<int64_t>(1e9 / odr_hz)),
        next_ns(r.clock.now_ns() + (phase_ns > 0 ? phase_ns : period_ns)),
        next_mag_ns(next_ns) {
    produced.reserve(100000);
    rig.int1.set_wait_hook(this);
    rig.clock.set_sleep_hook(this);
  }
  ~AutonomousChips() override {
    rig.int1.set_wait_hook(nullptr);
    rig.clock.set_sleep_hook(nullptr);
  }
  void run_until(int64_t t_ns, bool stop_at_edge) override {
    while (std::min(next_ns, next_mag_ns) <= t_ns) {
      if (next_mag_ns <= next_ns) {
        if (rig.clock.now_ns() < next_mag_ns) rig.clock.set_ns(next_mag_ns);
        rig.lis.push_sample(mag_at(next_mag_ns), mag_temp_c, next_mag_ns);
        next_mag_ns += 12'500'000;
        continue;
      }
      if (rig.clock.now_ns() < next_ns) rig.clock.set_ns(next_ns);
      if (rig.lsm.push_sample(next_ns, acc_at(next_ns), gyr_at(next_ns), imu_temp_c))
        produced.push_back(next_ns);
      next_ns += period_ns;
      if (stop_at_edge && rig.int1.pending() > 0) return;
    }
  }
  /// The host does nothing for `ns` (a stalled process) while the chips go on.
  void stall(int64_t ns) {
    const int64_t until = rig.clock.now_ns() + ns;
    run_until(until, false);
    rig.clock.set_ns(until);
  }
};

struct Delivered {
  int64_t t_us;
  Vec3 acc, gyr;
  int64_t at_us = 0;  ///< the host clock when next() handed it out
};

/// Finds the produced sample a delivered one came from (stamp within a timestamp tick).
inline long match(const AutonomousChips& chips, const Delivered& d, int64_t tol_us) {
  for (std::size_t i = 0; i < chips.produced.size(); ++i)
    if (std::abs(chips.produced[i] / 1000 - d.t_us) <= tol_us) return static_cast<long>(i);
  return -1;
}

struct Rig {
  explicit Rig(Lsm6dsoxConfig c = {}, hal::BusKind kind = hal::BusKind::kI2c, bool line = true)
      : rig(kind, 1'000'000'000),
        lsm(rig.lsm_bus, rig.clock, c),
        lis(rig.lis_bus, rig.clock),
        unit(lsm, &lis, line ? &rig.int1 : nullptr, rig.clock) {
    rig.lsm.set_logging(false);
    rig.lis.set_logging(false);
  }
  sim::SimImuRig rig;
  Lsm6dsox lsm;
  Lis3mdl lis;
  ImuUnit unit;

  /// Calls next() until the chip clock passes `until_ns`; every kOk sample is kept.
  void run(int64_t until_ns, std::vector<Delivered>& out) {
    ImuSample s;
    MagSample m;
    bool fresh = false;
    while (rig.clock.now_ns() < until_ns)
      if (unit.next(s, m, fresh) == Status::kOk)
        out.push_back({s.t_us, s.acc, s.gyr, rig.clock.now_ns() / 1000});
  }
};

}  // namespace hips::drivers::imu::test_support
