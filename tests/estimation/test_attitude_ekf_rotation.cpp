// quat_exp's series for a sample's small turn against the exact exponential (long double
// sinl/cosl) and against libm's double sin/cos in the formula the series replaced; renormalized()
// against the division by the norm. Milliseconds.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "firmware/estimation/rotation.hpp"

namespace hips::estimation {
namespace {

/// |a - b| in units in the last place of b.
double ulps(double a, long double b) {
  const double bd = static_cast<double>(b);
  const double ulp = std::nextafter(std::abs(bd), 2.0 * std::abs(bd) + 1.0) - std::abs(bd);
  return static_cast<double>(std::abs(static_cast<long double>(a) - b)) / ulp;
}

struct Exact {
  long double w, x, y, z;
};

Exact exact_exp(const Vec3& v) {
  const auto x = static_cast<long double>(v.x()), y = static_cast<long double>(v.y()),
             z = static_cast<long double>(v.z());
  const long double angle = std::sqrt(x * x + y * y + z * z);
  const long double s = std::sin(angle / 2) / angle;
  return {std::cos(angle / 2), s * x, s * y, s * z};
}

Quat libm_exp(const Vec3& v) {
  const double angle = v.norm();
  const double s = std::sin(0.5 * angle) / angle;
  return Quat(std::cos(0.5 * angle), s * v.x(), s * v.y(), s * v.z());
}

Vec3 random_rotvec(std::mt19937_64& rng, double max_angle) {
  std::normal_distribution<double> n(0.0, 1.0);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const Vec3 axis = Vec3(n(rng), n(rng), n(rng)).normalized();
  // Angles spread over decades: a still unit's 1e-6 rad per sample to a fast turn's 0.25.
  return axis * (max_angle * std::pow(10.0, -6.0 * u(rng)));
}

TEST(QuatExpSeries, WithinAnUlpOfTheExactExponentialAndNoFartherThanLibm) {
  std::mt19937_64 rng(16);
  int differ = 0;
  double worst = 0.0, worst_libm = 0.0;
  constexpr int kN = 200000;
  for (int i = 0; i < kN; ++i) {
    const Vec3 v = random_rotvec(rng, 0.25);
    const Quat q = quat_exp(v), ref = libm_exp(v);
    const Exact e = exact_exp(v);
    const long double exact[4] = {e.x, e.y, e.z, e.w};
    for (int k = 0; k < 4; ++k) {
      const double err = ulps(q.coeffs()(k), exact[k]);
      ASSERT_LE(err, 1.0) << v.transpose();
      worst = std::max(worst, err);
      worst_libm = std::max(worst_libm, ulps(ref.coeffs()(k), exact[k]));
    }
    if (q.coeffs() != ref.coeffs()) ++differ;
  }
  // libm's formula rounds twice (sin, then / angle): the series once, so it is often the closer.
  std::printf(
      "quat_exp: %d of %d rotation vectors differ from libm's formula in an ulp; worst error "
      "%.2f ulp (libm's formula %.2f)\n",
      differ, kN, worst, worst_libm);
  EXPECT_LE(worst, worst_libm);
}

TEST(QuatExpSeries, BeyondTheSeriesRangeIsLibmsFormula) {
  std::mt19937_64 rng(17);
  for (int i = 0; i < 1000; ++i) {
    const Vec3 v = random_rotvec(rng, 3.0).normalized() * (0.2500001 + 2.8 * (i / 1000.0));
    const Quat q = quat_exp(v), ref = libm_exp(v);
    EXPECT_EQ(q.w(), ref.w());
    EXPECT_EQ(q.x(), ref.x());
    EXPECT_EQ(q.y(), ref.y());
    EXPECT_EQ(q.z(), ref.z());
  }
}

TEST(Renormalized, AProductOfUnitQuaternionsAsDividedByItsNorm) {
  std::mt19937_64 rng(18);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int i = 0; i < 10000; ++i) {
    const Quat a = Quat(n(rng), n(rng), n(rng), n(rng)).normalized();
    const Quat b = Quat(n(rng), n(rng), n(rng), n(rng)).normalized();
    const Quat p = a * b, r = renormalized(p), d = p.normalized();
    for (int k = 0; k < 4; ++k) ASSERT_NEAR(r.coeffs()(k), d.coeffs()(k), 2.3e-16) << i;
    ASSERT_NEAR(r.squaredNorm(), 1.0, 5e-16) << i;
  }
}

TEST(Renormalized, FarFromUnitDividesByTheNorm) {
  const Quat q(2.0, -1.0, 0.5, 3.0);
  EXPECT_TRUE(renormalized(q).coeffs().isApprox(q.normalized().coeffs(), 1e-15));
  EXPECT_NEAR(renormalized(Quat(1.0 + 1e-6, 0.0, 0.0, 0.0)).w(), 1.0, 1e-16);
}

TEST(QuatExpSeries, UnitToRoundingAtTheSeriesEdge) {
  for (const double angle : {0.2499999, 0.25, 0.2500001}) {
    const Quat q = quat_exp(Vec3(1.0, -2.0, 0.5).normalized() * angle);
    EXPECT_NEAR(q.norm(), 1.0, 4e-16) << angle;
    EXPECT_NEAR(2.0 * std::atan2(q.vec().norm(), q.w()), angle, 1e-15) << angle;
  }
}

}  // namespace
}  // namespace hips::estimation
