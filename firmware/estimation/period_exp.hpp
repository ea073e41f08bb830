// std::exp(x) of a decay factor exp(-dt / tau), remembered per sample period dt. Timestamps in
// integer microseconds give a few hundred distinct periods (one on a fixed-rate logger), each
// met again and again, so most calls cost a table look-up instead of exp. The answer is always
// exactly std::exp(x): a slot is reused only when it holds this very x (bit for bit).
// PeriodDecay does the same for exp(-dt / tau) keyed on dt and tau themselves, so that a hit
// costs no division either.
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>

namespace hips::estimation {

namespace period_table {
inline constexpr uint64_t kSlots = 1024;  ///< one per us of period: the jitter of a 100 Hz chip
inline constexpr double kMaxPeriodS = 1.0;
inline bool in_table(double dt) { return dt >= 0.0 && dt < kMaxPeriodS; }
inline std::size_t slot_of(double dt) {  // size_t: a 32-bit target's index type too
  return static_cast<std::size_t>(static_cast<uint64_t>(dt * 1e6 + 0.5) & (kSlots - 1));
}
inline uint64_t bits_of(double v) {
  uint64_t b = 0;
  std::memcpy(&b, &v, sizeof b);
  return b;
}
}  // namespace period_table

class PeriodExp {
 public:
  /// std::exp(x), where x is a function of dt (dt only picks the slot).
  double operator()(double dt, double x) {
    if (!period_table::in_table(dt)) return std::exp(x);
    Slot& s = slots_[period_table::slot_of(dt)];
    const uint64_t key = period_table::bits_of(x);
    if (s.key != key) {
      s.key = key;
      s.value = std::exp(x);
    }
    return s.value;
  }

 private:
  struct Slot {
    uint64_t key = 0;  ///< bits of x; 0 is x = +0.0, whose exp is 1
    double value = 1.0;
  };
  std::array<Slot, period_table::kSlots> slots_{};
};

class PeriodDecay {
 public:
  /// std::exp(-dt / tau), bit for bit.
  double operator()(double dt, double tau) {
    if (!period_table::in_table(dt)) return std::exp(-dt / tau);
    Slot& s = slots_[period_table::slot_of(dt)];
    const uint64_t dt_key = period_table::bits_of(dt), tau_key = period_table::bits_of(tau);
    if (s.dt_key != dt_key || s.tau_key != tau_key) {
      s.dt_key = dt_key;
      s.tau_key = tau_key;
      s.value = std::exp(-dt / tau);
    }
    return s.value;
  }

 private:
  struct Slot {
    uint64_t dt_key = ~uint64_t{0};  ///< bits of dt (start: a NaN's, never a dt in the table)
    uint64_t tau_key = 0;            ///< bits of tau
    double value = 0.0;
  };
  std::array<Slot, period_table::kSlots> slots_{};
};

}  // namespace hips::estimation
