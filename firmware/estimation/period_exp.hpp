// std::exp(x) of a decay factor exp(-dt / tau), remembered per sample period dt. Timestamps in
// integer microseconds give a few hundred distinct periods (one on a fixed-rate logger), each
// met again and again, so most calls cost a table look-up instead of exp. The answer is always
// exactly std::exp(x): a slot is reused only when it holds this very x (bit for bit).
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>

namespace hips::estimation {

class PeriodExp {
 public:
  /// std::exp(x), where x is a function of dt (dt only picks the slot).
  double operator()(double dt, double x) {
    if (!(dt >= 0.0 && dt < kMaxPeriodS)) return std::exp(x);
    const auto us = static_cast<uint64_t>(dt * 1e6 + 0.5);
    Slot& s = slots_[us & (kSlots - 1)];
    uint64_t key = 0;
    std::memcpy(&key, &x, sizeof key);
    if (s.key != key) {
      s.key = key;
      s.value = std::exp(x);
    }
    return s.value;
  }

 private:
  static constexpr uint64_t kSlots = 1024;  ///< one per us of period: the jitter of a 100 Hz chip
  static constexpr double kMaxPeriodS = 1.0;
  struct Slot {
    uint64_t key = 0;  ///< bits of x; 0 is x = +0.0, whose exp is 1
    double value = 1.0;
  };
  std::array<Slot, kSlots> slots_{};
};

}  // namespace hips::estimation
