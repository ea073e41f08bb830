// The gait's period from the autocorrelation of the step detector's signal: the check that
// keeps the step count honest when one step gives more than one peak.
//
// Why: a phone in a trouser pocket, a swinging hand or a bag does not move like the waist. Its
// vertical acceleration repeats once per *stride* (two steps, one per leg), and within a stride
// it may peak three or four times (heel strike, push-off, the thigh's swing). A peak detector
// whose only notion of cadence is the time between its own detections then learns the wrong
// cadence from those extra peaks and counts them all (Oxford step counter, back pocket: three
// detections per stride, +35 %). The autocorrelation over a few seconds does not care how many
// peaks a cycle has: its first strong maximum is the signal's fundamental period.
//
// Reading it: the first lag whose correlation comes close to the strongest one (a pattern that
// repeats at P also correlates at 2P, 3P: the shortest strong lag is the fundamental) is P. A P
// shorter than kMinStrideS is a step (no stride is that short). A longer P is a stride (an
// asymmetric carry: pocket, swinging hand) when the signal still correlates positively at P/2,
// the other leg's step; it is a slow walker's step when the signal anti-correlates there (half
// a step is out of phase). Measured on the Oxford phones: R(P/2) 0.14-0.7 for strides, -0.24 to
// -0.55 for 0.75 s steps. The step detector then refuses peaks sooner than a fraction of the
// step period (StepSettings::period_guard_frac).
//
// Fixed memory: a 50 Hz ring of the last kWindowS seconds; the window of every 0.25 s tick,
// evaluated only when the period is asked for (the step detector asks at a candidate peak: on
// the bundled walk about a quarter of the ticks): the window copied once, one vectorizable dot
// product per lag (about 21 k multiply-adds), the energies from prefix sums; nothing on the heap.
#pragma once

#include <array>
#include <cstdint>

namespace hips::estimation {

class GaitPeriod {
 public:
  static constexpr double kRateHz = 50.0;
  static constexpr double kWindowS = 6.0;
  static constexpr double kMinLagS = 0.25;            ///< faster than a running step: not gait
  static constexpr double kMaxLagS = 1.8;             ///< slower than a slow stride: not gait
  static constexpr double kMinStrideS = 0.7;          ///< a fundamental shorter than this is a step
  static constexpr double kStrongFrac = 0.85;         ///< "close to the strongest" correlation
  static constexpr double kMinCorrelation = 0.45;     ///< below: no clear periodicity, no opinion
  static constexpr double kHalfMinCorrelation = 0.0;  ///< R(P/2) above: P is a stride

  void reset();
  /// One sample of the (low-passed) detection signal.
  void update(int64_t t_us, double y);
  /// The step period the signal shows: the fundamental, or half of it when that is a stride;
  /// 0 when the signal shows no clear periodicity (not walking, or not for long enough).
  /// Of the window at the last 0.25 s tick.
  double step_period_s() const {
    evaluate_pending();
    return step_period_s_;
  }
  /// The fundamental period found (s) and its normalised autocorrelation; 0 when none.
  double fundamental_s() const {
    evaluate_pending();
    return fundamental_s_;
  }
  double correlation() const {
    evaluate_pending();
    return corr_;
  }

 private:
  static constexpr int kN = static_cast<int>(kRateHz * kWindowS);
  /// Ring capacity: a power of two with room for the window of a tick plus the samples that
  /// arrive before the next tick (0.25 s, plus up to 0.5 s of a held gap).
  static constexpr uint64_t kRing = 512;
  static_assert(kRing >= kN + 64 && (kRing & (kRing - 1)) == 0, "ring too small");
  void clear();
  void evaluate_pending() const {
    if (pending_) evaluate();
  }
  void evaluate() const;
  std::array<float, kRing> ring_{};
  uint64_t pushed_ = 0;    ///< samples pushed since start-up; ring_[i % kRing] is sample i
  uint64_t first_ = 0;     ///< the first sample since the window was last cleared
  uint64_t tick_end_ = 0;  ///< one past the last sample of the pending tick's window
  int64_t next_sample_us_ = 0;
  int64_t next_eval_us_ = 0;
  bool started_ = false;
  mutable bool pending_ = false;  ///< a tick's window not evaluated yet
  mutable double step_period_s_ = 0.0, fundamental_s_ = 0.0, corr_ = 0.0;
};

}  // namespace hips::estimation
