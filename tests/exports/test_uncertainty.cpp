// The circular 1-sigma error against an independent, accurate reference: the disc mass
// integrated over chords of the disc (the product's method until issue 14's streaming figures,
// made adaptive here so that it resolves the flat ellipses too), in long double, with the
// radius found by regula falsi. The product integrates over a different angle (uncertainty.cpp);
// both are checked against values computed with mpmath at 25 digits.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "firmware/exports/uncertainty.hpp"

namespace hips::exports {
namespace {

using LD = long double;
constexpr LD kInsideMass = 0.393469340287366576396200465391700L;  // 1 - exp(-1/2)

/// Mass of N(0, diag(1, q^2)) inside radius r: twice the integral over t in [0, pi/2] of the
/// chord at x = r sin t, each chord's mass erf(r cos t / (q sqrt 2)), by adaptive Simpson.
struct ChordMass {
  LD q, r;
  LD f(LD t) const {
    const LD c = r * std::cos(t);
    const LD x = r * std::sin(t);
    const LD e = q > 0 ? std::erf(c / (q * std::sqrt(2.0L))) : (c > 0 ? 1.0L : 0.0L);
    return c * std::exp(-0.5L * x * x) * e / std::sqrt(2.0L * static_cast<LD>(kPi));
  }
  LD simpson(LD a, LD b, LD fa, LD fm, LD fb, LD whole, LD tol, int depth) const {
    const LD m = 0.5L * (a + b), lm = 0.5L * (a + m), rm = 0.5L * (m + b);
    const LD flm = f(lm), frm = f(rm);
    const LD left = (m - a) / 6 * (fa + 4 * flm + fm), right = (b - m) / 6 * (fm + 4 * frm + fb);
    // At least 2^8 parts before the error estimate is trusted: it cannot see a feature
    // narrower than its samples' spacing.
    if (depth <= 0 || (depth < 22 && std::fabs(left + right - whole) <= 15 * tol))
      return left + right + (left + right - whole) / 15;
    return simpson(a, m, fa, flm, fm, left, tol / 2, depth - 1) +
           simpson(m, b, fm, frm, fb, right, tol / 2, depth - 1);
  }
  LD piece(LD a, LD b) const {
    const LD m = 0.5L * (a + b), fa = f(a), fm = f(m), fb = f(b);
    return simpson(a, b, fa, fm, fb, (b - a) / 6 * (fa + 4 * fm + fb), 1e-17L, 30);
  }
  LD mass() const {
    // The erf steps up where r cos t ~ q, within about q / r of pi/2: a piece of its own so
    // that the adaptive rule sees it however narrow it is.
    const LD end = static_cast<LD>(kPi) / 2;
    const LD split = end - std::min(end / 2, 20 * q / r);
    return 2 * (piece(0, split) + piece(split, end));
  }
};

/// Reference radius (in units of the major sigma) for the axis ratio q: the root lies in
/// [0.5, 1] (uncertainty.hpp); regula falsi with the Illinois modification, to 1e-17.
double reference_radius(double q) {
  const LD ql = static_cast<LD>(q);
  LD a = 0.5L, b = 1.0L;  // mass(a) < target < mass(b)
  LD fa = ChordMass{ql, a}.mass() - kInsideMass, fb = ChordMass{ql, b}.mass() - kInsideMass;
  int kept = 0;  // which end stayed in the last step: -1 a, +1 b
  for (int i = 0; i < 200 && b - a > 1e-17L; ++i) {
    const LD c = b - fb * (b - a) / (fb - fa);
    const LD fc = ChordMass{ql, c}.mass() - kInsideMass;
    if (fc == 0) return static_cast<double>(c);
    if (fc < 0) {
      a = c;
      fa = fc;
      if (kept == +1) fb /= 2;
      kept = +1;
    } else {
      b = c;
      fb = fc;
      if (kept == -1) fa /= 2;
      kept = -1;
    }
  }
  return static_cast<double>(0.5L * (a + b));
}

Mat2 covariance(double s1, double q, double angle) {
  Mat2 r;
  r << std::cos(angle), -std::sin(angle), std::sin(angle), std::cos(angle);
  const Mat2 d = Vec2(s1 * s1, s1 * s1 * q * q).asDiagonal();
  return r * d * r.transpose();
}

// mpmath (25 digits): the root of the chord integral above, solved with mp.findroot.
struct Truth {
  double q, rho;
};
constexpr Truth kTruth[] = {
    {0.0, 0.51503199881221693783},  {0.001, 0.51503296962708358627}, {0.01, 0.51512909417656581636},
    {0.05, 0.51746801216698389356}, {0.1, 0.52489737777861918118},   {0.2, 0.5573811721494550212},
    {0.5, 0.73007606410249077767},  {0.9, 0.94934267794517286885},   {1.0, 1.0}};

TEST(CircularSigmaAccuracy, ReferenceAndProductMatchTheMpmathValues) {
  for (const Truth& t : kTruth) {
    EXPECT_NEAR(reference_radius(t.q), t.rho, 2e-15) << "reference, q=" << t.q;
    EXPECT_NEAR(circular_sigma(covariance(1.0, t.q, 0.0)), t.rho, 2e-15) << "q=" << t.q;
  }
}

TEST(CircularSigmaAccuracy, WithinTenUlpOfTheReferenceForEveryAxisRatio) {
  // Every axis ratio in steps of 1/100, the product's rule boundaries from both sides, flat
  // ellipses; each at several scales and orientations (the result scales with s1 and does not
  // depend on the orientation).
  std::vector<double> qs;
  for (int i = 0; i <= 100; ++i) qs.push_back(i / 100.0);
  for (double b : {0.12, 0.25, 0.5}) {
    qs.push_back(std::nextafter(b, 0.0));
    qs.push_back(b);
  }
  for (double q : {1e-12, 1e-8, 1e-6, 1e-4, 1e-3, 0.003}) qs.push_back(q);
  double worst = 0.0, worst_q = 0.0;
  for (const double q : qs) {
    const double want = reference_radius(q);
    for (double s1 : {1e-3, 1.0, 7.3, 1e4}) {
      for (double angle : {0.0, 0.4, 2.0}) {
        const double got = circular_sigma(covariance(s1, q, angle)) / s1;
        const double rel = std::fabs(got - want) / want;
        if (rel > worst) {
          worst = rel;
          worst_q = q;
        }
        ASSERT_LE(rel, 1e-14) << "q=" << q << " s1=" << s1 << " angle=" << angle;
      }
    }
  }
  std::printf("circular sigma vs the reference: worst relative error %.2e (q=%.4f), %zu ratios\n",
              worst, worst_q, qs.size());
}

}  // namespace
}  // namespace hips::exports
