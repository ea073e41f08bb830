#include "firmware/estimation/gait_period.hpp"

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <cstring>

#include "firmware/estimation/avx_clones.hpp"

namespace hips::estimation {

namespace {
constexpr int64_t kSampleUs = static_cast<int64_t>(1e6 / GaitPeriod::kRateHz);
constexpr int64_t kEvalUs = 250000;
constexpr int64_t kMaxHoldUs = 500000;  ///< a longer gap in the input starts the window afresh
}  // namespace

void GaitPeriod::reset() {
  clear();
  started_ = false;
}

void GaitPeriod::clear() {
  first_ = tick_end_ = pushed_;
  pending_ = false;
  step_period_s_ = fundamental_s_ = corr_ = 0.0;
}

HIPS_AVX_CLONES void GaitPeriod::update(int64_t t_us, double y) {
  if (!std::isfinite(y)) return;
  if (!started_ || t_us - next_sample_us_ > kMaxHoldUs || t_us < next_sample_us_ - kMaxHoldUs) {
    clear();
    next_sample_us_ = t_us;
    next_eval_us_ = t_us + kEvalUs;
    started_ = true;
  }
  // Sample-and-hold onto the 50 Hz grid: the input is already low-passed well below 25 Hz.
  while (t_us >= next_sample_us_) {
    ring_[pushed_++ % kRing] = static_cast<float>(y);
    next_sample_us_ += kSampleUs;
  }
  if (t_us >= next_eval_us_) {
    next_eval_us_ = t_us + kEvalUs;
    // The previous tick's window, if nobody asked for it, is never looked at.
    tick_end_ = pushed_;
    pending_ = true;
  }
}

namespace {

// On x86-64 the dot product also comes as an AVX clone: a 256-bit register holds exactly the
// four lanes, so the sums are the same to the bit.

/// Four doubles, one lane each (GCC's vector extension: a 256-bit register with AVX, two
/// 128-bit ones without; every lane is the same IEEE operations as a scalar).
using Lanes = double __attribute__((vector_size(4 * sizeof(double))));

/// sum_i a[i] * b[i] for i < n in four independent lanes, lane j adding a[i] * b[i] for the i
/// = j mod 4 in order; sixteen products a loop pass, then eight, then four (written as lanes: an
/// unrolled scalar loop was split into scalar adds by GCC).
HIPS_AVX_CLONES double dot(const double* a, const double* b, int n) {
  Lanes lane = {0.0, 0.0, 0.0, 0.0};
  int i = 0;
  Lanes x, y, x2, y2;  // loaded by memcpy (unaligned; a vector returned by value changes the ABI)
  for (; i + 16 <= n; i += 16) {
    for (int j = 0; j < 16; j += 8) {
      std::memcpy(&x, a + i + j, sizeof x);
      std::memcpy(&y, b + i + j, sizeof y);
      std::memcpy(&x2, a + i + j + 4, sizeof x2);
      std::memcpy(&y2, b + i + j + 4, sizeof y2);
      lane += x * y;
      lane += x2 * y2;
    }
  }
  for (; i + 8 <= n; i += 8) {
    std::memcpy(&x, a + i, sizeof x);
    std::memcpy(&y, b + i, sizeof y);
    std::memcpy(&x2, a + i + 4, sizeof x2);
    std::memcpy(&y2, b + i + 4, sizeof y2);
    lane += x * y;
    lane += x2 * y2;
  }
  for (; i + 4 <= n; i += 4) {
    std::memcpy(&x, a + i, sizeof x);
    std::memcpy(&y, b + i, sizeof y);
    lane += x * y;
  }
  double sum = (lane[0] + lane[1]) + (lane[2] + lane[3]);
  for (; i < n; ++i) sum += a[i] * b[i];
  return sum;
}

}  // namespace

void GaitPeriod::evaluate() const {
  constexpr int kMinLag = static_cast<int>(kMinLagS * kRateHz);
  constexpr int kMaxLag = static_cast<int>(kMaxLagS * kRateHz);
  pending_ = false;
  // The samples pushed since the tick have not overwritten its window (kRing's margin).
  assert(pushed_ - tick_end_ + kN <= kRing);
  const int n = static_cast<int>(std::min<uint64_t>(tick_end_ - first_, kN));
  const uint64_t start = tick_end_ - static_cast<uint64_t>(n);
  step_period_s_ = fundamental_s_ = corr_ = 0.0;
  // At least two of the slowest strides beside the longest lag.
  if (n < kMaxLag + static_cast<int>(2.0 * kRateHz)) return;
  // The window copied once out of the ring, mean removed; head[m] = energy of x[0, m),
  // tail[m] = energy of x[m, n): the two energies of every lag without a pass of their own.
  std::array<double, kN> x;
  std::array<double, kN + 1> head, tail;
  // The window is at most two runs of the ring: its end, then its beginning.
  const auto count = static_cast<std::size_t>(n);
  const std::size_t from = static_cast<std::size_t>(start % kRing);
  const std::size_t first_run = std::min<std::size_t>(count, kRing - from);
  std::copy(ring_.begin() + static_cast<std::ptrdiff_t>(from),
            ring_.begin() + static_cast<std::ptrdiff_t>(from + first_run), x.begin());
  std::copy(ring_.begin(), ring_.begin() + static_cast<std::ptrdiff_t>(count - first_run),
            x.begin() + static_cast<std::ptrdiff_t>(first_run));
  double mean = 0.0;
  for (std::size_t i = 0; i < count; ++i) mean += x[i];
  mean /= n;
  head[0] = 0.0;
  for (int i = 0; i < n; ++i) {
    const auto u = static_cast<std::size_t>(i);
    x[u] -= mean;
    head[u + 1] = head[u] + x[u] * x[u];
  }
  tail[static_cast<std::size_t>(n)] = 0.0;
  for (int i = n - 1; i >= 0; --i) {
    const auto u = static_cast<std::size_t>(i);
    tail[u] = tail[u + 1] + x[u] * x[u];
  }
  std::array<double, kMaxLag + 2> r{};
  for (int k = kMinLag - 1; k <= kMaxLag + 1; ++k) {
    const double sxy = dot(x.data(), x.data() + k, n - k);
    const double sxx = head[static_cast<std::size_t>(n - k)];
    const double syy = tail[static_cast<std::size_t>(k)];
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

}  // namespace hips::estimation
