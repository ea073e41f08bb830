#include "firmware/exports/uncertainty.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>

namespace hips::exports {
namespace {

constexpr double kOutsideMass = 0.60653065971263342;  // exp(-1/2): mass outside the 1-sigma circle

// In the principal axes, P = s1^2 diag(1, q^2) with q = s2/s1 in [0, 1]. With polar
// coordinates whose angle t satisfies tan(theta) = q tan(t), the mass outside the circle of
// radius r = rho s1 is exactly
//   Q(rho) = (2/pi) * integral over [0, pi/2] of exp(-rho^2 / (2 b(t))) dt,
//   b(t) = cos^2 t + q^2 sin^2 t,
// an even, pi-periodic, smooth integrand: the midpoint rule converges geometrically, at a rate
// set by q (the integrand narrows as the ellipse flattens). The point counts below keep the
// rule's error under 2e-16 of the mass (measured against a 25-digit integration; the test
// tests/exports/test_uncertainty.cpp checks the result against an independent integration).
struct MidpointRule {
  static constexpr std::size_t kMaxPoints = 128;
  std::size_t n = 0;
  std::array<double, kMaxPoints> cos2{};
  explicit MidpointRule(std::size_t points) : n(points) {
    for (std::size_t k = 0; k < n; ++k) {
      const double c =
          std::cos((static_cast<double>(k) + 0.5) * (0.5 * kPi) / static_cast<double>(n));
      cos2[k] = c * c;
    }
  }
};

const MidpointRule& rule_for(double q) {
  static const MidpointRule r16(16), r32(32), r64(64), r128(128);
  if (q >= 0.5) return r16;
  if (q >= 0.25) return r32;
  if (q >= 0.12) return r64;
  return r128;
}

/// Q(rho) and its first two derivatives in rho.
struct OutsideMass {
  double q, dq, d2q;
};

OutsideMass outside_mass(double q, double rho) {
  const MidpointRule& rule = rule_for(q);
  const double q2 = q * q;
  double sum = 0.0, sum_d = 0.0, sum_d2 = 0.0;
  for (std::size_t k = 0; k < rule.n; ++k) {
    const double inv_b = 1.0 / (rule.cos2[k] + q2 * (1.0 - rule.cos2[k]));
    const double e = std::exp(-0.5 * rho * rho * inv_b);
    sum += e;
    sum_d += rho * inv_b * e;
    sum_d2 += (inv_b - rho * rho * inv_b * inv_b) * e;
  }
  const double w = 1.0 / static_cast<double>(rule.n);
  return {sum * w, -sum_d * w, -sum_d2 * w};
}

/// rho with Q(rho) = exp(-1/2), by Halley's method (cubic convergence) from rho0; stops once
/// a step is below `stop` (relative): the error left is then of the order of stop^3.
double solve_radius(double q, double rho0, double stop) {
  double rho = rho0;
  for (int i = 0; i < 12; ++i) {
    const OutsideMass m = outside_mass(q, rho);
    const double f = m.q - kOutsideMass;
    const double step = 2.0 * f * m.dq / (2.0 * m.dq * m.dq - f * m.d2q);
    rho -= step;
    if (!(std::fabs(step) > stop * rho)) break;
  }
  return rho;
}

/// rho(q) at q = i / kSteps, solved to full precision once: the start of every later solve.
/// Linear interpolation in it is within 5e-6 of the root, so that one Halley step leaves an
/// error of the order of 1e-16.
constexpr int kSteps = 256;
struct StartTable {
  std::array<double, kSteps + 1> rho{};
  StartTable() {
    for (int i = 0; i <= kSteps; ++i) {
      const double q = static_cast<double>(i) / kSteps;
      rho[static_cast<std::size_t>(i)] = solve_radius(q, 0.515 + 0.485 * q * q, 1e-15);
    }
  }
  double at(double q) const {
    const double x = q * kSteps;
    const int i = std::min(static_cast<int>(x), kSteps - 1);
    const double f = x - i;
    return (1.0 - f) * rho[static_cast<std::size_t>(i)] + f * rho[static_cast<std::size_t>(i + 1)];
  }
};

void eig_sym2(const Mat2& p, double& l1, double& l2, double& angle) {
  const double a = p(0, 0), b = 0.5 * (p(0, 1) + p(1, 0)), c = p(1, 1);
  const double m = 0.5 * (a + c);
  const double d = std::hypot(0.5 * (a - c), b);
  l1 = m + d;
  l2 = m - d;
  angle = 0.5 * std::atan2(2.0 * b, a - c);
}

/// s1 = the major 1-sigma semi-axis and q = minor / major, from P's eigenvalues. False for a
/// zero P; s1 is infinite when the eigenvalues overflow (entries near 1e308).
bool axes(const Mat2& cov, double& s1, double& q) {
  double l1, l2, ang;
  eig_sym2(cov, l1, l2, ang);
  if (!(l1 > 0.0)) return false;
  s1 = std::sqrt(l1);
  q = std::isfinite(l1) ? std::min(std::sqrt(std::max(l2, 0.0) / l1), 1.0) : 1.0;
  return true;
}

}  // namespace

double circular_sigma(const Mat2& cov) {
  if (!cov.allFinite()) return std::nan("");
  double s1, q;
  if (!axes(cov, s1, q)) return 0.0;
  if (!std::isfinite(s1)) return s1;
  static const StartTable start;
  return s1 * solve_radius(q, start.at(q), 1e-5);
}

SigmaEllipse sigma_ellipse(const Mat2& cov) {
  double l1, l2, ang;
  eig_sym2(cov, l1, l2, ang);
  return SigmaEllipse{std::sqrt(std::max(l1, 0.0)), std::sqrt(std::max(l2, 0.0)), ang};
}

}  // namespace hips::exports
