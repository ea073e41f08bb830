#include "firmware/export/uncertainty.hpp"

#include <algorithm>
#include <array>
#include <cmath>

namespace hips::exports {
namespace {

constexpr double kOneSigmaMass = 0.39346934028736658;  // 1 - exp(-1/2)

/// Mass of N(0, diag(s1^2, s2^2)) inside radius r, s1 >= s2 >= 0. With x = r sin t the
/// disc is sliced into chords; each chord's mass is erf(half-chord / (s2 sqrt 2)). The
/// integrand is smooth in t, so composite Simpson on a fixed grid converges fast; the grid is
/// fixed so that the cost is bounded (no allocation, no data-dependent loop).
constexpr int kN = 128;  // even; with the smooth integrand, error < 1e-9 of the mass

/// cos and sin of the fixed grid, computed once (the same values as computing them per call:
/// an export evaluates the mass millions of times).
struct Grid {
  std::array<double, kN + 1> cos_t, sin_t;
  Grid() {
    const double h = (0.5 * kPi) / kN;
    for (int i = 0; i <= kN; ++i) {
      const double t = h * i;
      cos_t[static_cast<std::size_t>(i)] = std::cos(t);
      sin_t[static_cast<std::size_t>(i)] = std::sin(t);
    }
  }
};

double disc_mass(double s1, double s2, double r) {
  if (r <= 0.0) return 0.0;
  static const Grid grid;
  const double h = (0.5 * kPi) / kN;
  const double inv_s1 = 1.0 / s1;
  const double norm = inv_s1 / std::sqrt(2.0 * kPi);
  double sum = 0.0;
  for (int i = 0; i <= kN; ++i) {
    const double ct = grid.cos_t[static_cast<std::size_t>(i)];
    const double st = grid.sin_t[static_cast<std::size_t>(i)];
    const double xs = r * st * inv_s1;
    const double chord = r * ct;
    const double e = s2 > 0.0 ? std::erf(chord / (s2 * std::sqrt(2.0))) : (chord > 0.0 ? 1.0 : 0.0);
    const double f = r * ct * norm * std::exp(-0.5 * xs * xs) * e;
    const double w = (i == 0 || i == kN) ? 1.0 : ((i % 2) ? 4.0 : 2.0);
    sum += w * f;
  }
  return 2.0 * sum * h / 3.0;  // t in [-pi/2, pi/2]: twice the half
}

void eig_sym2(const Mat2& p, double& l1, double& l2, double& angle) {
  const double a = p(0, 0), b = 0.5 * (p(0, 1) + p(1, 0)), c = p(1, 1);
  const double m = 0.5 * (a + c);
  const double d = std::hypot(0.5 * (a - c), b);
  l1 = m + d;
  l2 = m - d;
  angle = 0.5 * std::atan2(2.0 * b, a - c);
}

}  // namespace

double circle_probability(const Mat2& cov, double r) {
  double l1, l2, ang;
  eig_sym2(cov, l1, l2, ang);
  l1 = std::max(l1, 0.0);
  l2 = std::max(l2, 0.0);
  if (l1 <= 0.0) return r >= 0.0 ? 1.0 : 0.0;
  return disc_mass(std::sqrt(l1), std::sqrt(l2), r);
}

double circular_sigma(const Mat2& cov) {
  if (!cov.allFinite()) return std::nan("");
  double l1, l2, ang;
  eig_sym2(cov, l1, l2, ang);
  l1 = std::max(l1, 0.0);
  l2 = std::max(l2, 0.0);
  if (l1 <= 0.0) return 0.0;
  const double s1 = std::sqrt(l1), s2 = std::sqrt(l2);
  // The answer lies in [0.51 s1, s1]: a circle of radius s1 already holds at least the
  // circular 39 % (the distribution is no wider than N(0, s1^2 I)); the 1-D limit s2 = 0
  // gives 0.5152 s1. Secant steps kept inside that bracket (bisection when a step leaves it):
  // about 6 mass evaluations instead of 60 for plain bisection.
  double lo = 0.5 * s1, hi = s1;
  double ra = s1 * (0.5152 + 0.4848 * (s2 / s1));  // exact at both ends of s2/s1
  double fa = disc_mass(s1, s2, ra) - kOneSigmaMass;
  if (std::fabs(fa) < 1e-14) return ra;
  if (fa < 0.0) lo = ra; else hi = ra;
  double rb = std::min(std::max(ra * (fa < 0.0 ? 1.001 : 0.999), lo), hi);
  for (int i = 0; i < 40; ++i) {
    const double fb = disc_mass(s1, s2, rb) - kOneSigmaMass;
    if (std::fabs(fb) < 1e-14) return rb;
    if (fb < 0.0) lo = std::max(lo, rb); else hi = std::min(hi, rb);
    if (hi - lo < 1e-13 * s1) return 0.5 * (lo + hi);
    double rc = (fb != fa) ? rb - fb * (rb - ra) / (fb - fa) : 0.5 * (lo + hi);
    if (!(rc > lo && rc < hi)) rc = 0.5 * (lo + hi);
    ra = rb;
    fa = fb;
    rb = rc;
  }
  return rb;
}

SigmaEllipse sigma_ellipse(const Mat2& cov) {
  double l1, l2, ang;
  eig_sym2(cov, l1, l2, ang);
  return SigmaEllipse{std::sqrt(std::max(l1, 0.0)), std::sqrt(std::max(l2, 0.0)), ang};
}

}  // namespace hips::exports
