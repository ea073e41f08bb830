#include "firmware/estimation/gait_period.hpp"

#include <algorithm>
#include <array>
#include <cmath>

namespace hips::est {

namespace {
constexpr int64_t kSampleUs = static_cast<int64_t>(1e6 / GaitPeriod::kRateHz);
constexpr int64_t kEvalUs = 250000;
constexpr int64_t kMaxHoldUs = 500000;  ///< a longer gap in the input starts the window afresh
}  // namespace

void GaitPeriod::reset() {
  buf_.clear();
  started_ = false;
  step_period_s_ = fundamental_s_ = corr_ = 0.0;
}

void GaitPeriod::update(int64_t t_us, double y) {
  if (!std::isfinite(y)) return;
  if (!started_ || t_us - next_sample_us_ > kMaxHoldUs || t_us < next_sample_us_ - kMaxHoldUs) {
    buf_.clear();
    step_period_s_ = fundamental_s_ = corr_ = 0.0;
    next_sample_us_ = t_us;
    next_eval_us_ = t_us + kEvalUs;
    started_ = true;
  }
  // Sample-and-hold onto the 50 Hz grid: the input is already low-passed well below 25 Hz.
  while (t_us >= next_sample_us_) {
    buf_.push(static_cast<float>(y));
    next_sample_us_ += kSampleUs;
  }
  if (t_us >= next_eval_us_) {
    next_eval_us_ = t_us + kEvalUs;
    evaluate();
  }
}

void GaitPeriod::evaluate() {
  constexpr int kMinLag = static_cast<int>(kMinLagS * kRateHz);
  constexpr int kMaxLag = static_cast<int>(kMaxLagS * kRateHz);
  const int n = static_cast<int>(buf_.size());
  step_period_s_ = fundamental_s_ = corr_ = 0.0;
  // At least two of the slowest strides beside the longest lag.
  if (n < kMaxLag + static_cast<int>(2.0 * kRateHz)) return;
  double mean = 0.0;
  for (int i = 0; i < n; ++i) mean += static_cast<double>(buf_[static_cast<std::size_t>(i)]);
  mean /= n;
  auto x = [&](int i) { return static_cast<double>(buf_[static_cast<std::size_t>(i)]) - mean; };
  std::array<double, kMaxLag + 2> r{};
  for (int k = kMinLag - 1; k <= kMaxLag + 1; ++k) {
    double sxy = 0.0, sxx = 0.0, syy = 0.0;
    for (int i = 0; i + k < n; ++i) {
      const double a = x(i), b = x(i + k);
      sxy += a * b;
      sxx += a * a;
      syy += b * b;
    }
    r[static_cast<std::size_t>(k)] = (sxx > 0.0 && syy > 0.0) ? sxy / std::sqrt(sxx * syy) : 0.0;
  }
  auto at = [&](int k) { return r[static_cast<std::size_t>(k)]; };
  double best = 0.0;
  for (int k = kMinLag; k <= kMaxLag; ++k)
    if (at(k) >= at(k - 1) && at(k) >= at(k + 1)) best = std::max(best, at(k));
  if (best < kMinCorrelation) return;
  for (int k = kMinLag; k <= kMaxLag; ++k) {
    if (!(at(k) >= at(k - 1) && at(k) >= at(k + 1)) || at(k) < kStrongFrac * best) continue;
    // Sub-sample position of the maximum (parabola through three lags).
    const double den = at(k - 1) - 2.0 * at(k) + at(k + 1);
    const double off = den < 0.0 ? 0.5 * (at(k - 1) - at(k + 1)) / den : 0.0;
    fundamental_s_ = (k + off) / kRateHz;
    corr_ = at(k);
    break;
  }
  // A fundamental long enough to be a stride is one when the signal also correlates at half
  // of it (the two steps of a stride look alike, if not enough to make that lag "strong"). A
  // slow walker's step (0.7-0.9 s) instead anti-correlates there: half a step is out of phase.
  bool stride = fundamental_s_ >= kMinStrideS;
  if (stride) {
    const double half = 0.5 * fundamental_s_ * kRateHz;
    double r_half = -1.0;
    for (int k = static_cast<int>(0.9 * half); k <= static_cast<int>(1.1 * half) + 1; ++k)
      if (k >= kMinLag - 1 && k <= kMaxLag + 1) r_half = std::max(r_half, at(k));
    stride = r_half > kHalfMinCorrelation;
  }
  step_period_s_ = stride ? 0.5 * fundamental_s_ : fundamental_s_;
}

}  // namespace hips::est
