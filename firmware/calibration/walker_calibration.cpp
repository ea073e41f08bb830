#include "firmware/calibration/walker_calibration.hpp"

#include <algorithm>
#include <cstdio>

namespace hips::calibration {
namespace {

double percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const std::size_t i = static_cast<std::size_t>(pos);
  const double f = pos - static_cast<double>(i);
  if (i + 1 >= v.size()) return v.back();
  return v[i] * (1.0 - f) + v[i + 1] * f;
}

}  // namespace

ActivityResult fit_activity_threshold(const std::vector<ImuSample>& imu, const ActivityParams& p) {
  ActivityResult res;
  const int64_t w_us = static_cast<int64_t>(p.window_s * 1e6 + 0.5);
  std::vector<double> var;
  std::size_t i = 0;
  while (i < imu.size()) {
    std::size_t j = i;
    Vec3 mean = Vec3::Zero();
    while (j < imu.size() && imu[j].t_us - imu[i].t_us < w_us) mean += imu[j++].acc;
    const std::size_t n = j - i;
    if (n >= 10 && imu[j - 1].t_us - imu[i].t_us >= w_us * 8 / 10) {
      mean /= static_cast<double>(n);
      // Vertical = along the window's mean specific force (gravity direction at rest).
      const Vec3 up = mean.normalized();
      double s = 0.0, s2 = 0.0;
      for (std::size_t k = i; k < j; ++k) {
        const double a = imu[k].acc.dot(up);
        s += a;
        s2 += a * a;
      }
      const double nd = static_cast<double>(n);
      var.push_back(std::max(0.0, (s2 - s * s / nd) / (nd - 1.0)));
    }
    i = j;
  }
  if (var.size() < static_cast<std::size_t>(2 * p.min_windows)) {
    res.reason = "walk too short for the activity threshold";
    return res;
  }
  std::vector<double> lg(var.size());
  for (std::size_t k = 0; k < var.size(); ++k) lg[k] = std::log10(var[k] + 1e-12);
  std::vector<double> sorted = lg;
  std::sort(sorted.begin(), sorted.end());
  // Otsu split on the sorted log-variances.
  double best = -1.0, split = sorted.front();
  const double n = static_cast<double>(sorted.size());
  for (std::size_t k = 1; k < sorted.size(); ++k) {
    double m0 = 0, m1 = 0;
    for (std::size_t t = 0; t < k; ++t) m0 += sorted[t];
    for (std::size_t t = k; t < sorted.size(); ++t) m1 += sorted[t];
    const double n0 = static_cast<double>(k), n1 = n - n0;
    m0 /= n0;
    m1 /= n1;
    const double between = n0 * n1 * (m0 - m1) * (m0 - m1);
    if (between > best) {
      best = between;
      split = 0.5 * (sorted[k - 1] + sorted[k]);
    }
  }
  std::vector<double> still, walk;
  for (std::size_t k = 0; k < var.size(); ++k) (lg[k] < split ? still : walk).push_back(var[k]);
  res.still_windows = static_cast<int>(still.size());
  res.walk_windows = static_cast<int>(walk.size());
  if (res.still_windows < p.min_windows || res.walk_windows < p.min_windows) {
    char buf[160];
    std::snprintf(buf, sizeof buf,
                  "need >= %d s standing still and >= %d s walking (found %d and %d windows)",
                  p.min_windows, p.min_windows, res.still_windows, res.walk_windows);
    res.reason = buf;
    return res;
  }
  res.still_p90 = percentile(still, 0.9);
  res.walk_p10 = percentile(walk, 0.1);
  if (!(res.walk_p10 >= p.min_ratio * res.still_p90)) {
    char buf[200];
    std::snprintf(buf, sizeof buf,
                  "walking and still variances overlap (still p90 %.3g, walking p10 %.3g "
                  "m^2/s^4): no still period in the walk?",
                  res.still_p90, res.walk_p10);
    res.reason = buf;
    return res;
  }
  res.threshold = std::sqrt(res.still_p90 * res.walk_p10);
  res.ok = true;
  return res;
}

}  // namespace hips::calibration
