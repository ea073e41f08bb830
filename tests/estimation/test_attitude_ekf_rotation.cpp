// quat_exp's series for a sample's small turn against the exact exponential: long double
// sinl/cosl, and libm's double sin/cos in the formula the series replaced. Milliseconds.
#include <gtest/gtest.h>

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
  const long double angle =
      std::sqrt(static_cast<long double>(v.x()) * v.x() + static_cast<long double>(v.y()) * v.y() +
                static_cast<long double>(v.z()) * v.z());
  const long double s = std::sin(angle / 2) / angle;
  return {std::cos(angle / 2), s * v.x(), s * v.y(), s * v.z()};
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

TEST(QuatExpSeries, WithinAnUlpOfTheExactExponentialAndAsLibmAlmostAlways) {
  std::mt19937_64 rng(16);
  int differ = 0;
  constexpr int kN = 200000;
  for (int i = 0; i < kN; ++i) {
    const Vec3 v = random_rotvec(rng, 0.25);
    const Quat q = quat_exp(v);
    const Exact e = exact_exp(v);
    ASSERT_LE(ulps(q.w(), e.w), 1.0) << v.transpose();
    ASSERT_LE(ulps(q.x(), e.x), 2.0) << v.transpose();  // two roundings: sin, then / angle
    ASSERT_LE(ulps(q.y(), e.y), 2.0) << v.transpose();
    ASSERT_LE(ulps(q.z(), e.z), 2.0) << v.transpose();
    if (!q.coeffs().isApprox(libm_exp(v).coeffs(), 0.0)) ++differ;
  }
  std::printf("quat_exp: %d of %d rotation vectors differ from libm's sin/cos in an ulp\n", differ,
              kN);
  EXPECT_LT(differ, kN / 1000);  // libm is (nearly) correctly rounded: so is the series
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

TEST(QuatExpSeries, UnitToRoundingAtTheSeriesEdge) {
  for (const double angle : {0.2499999, 0.25, 0.2500001}) {
    const Quat q = quat_exp(Vec3(1.0, -2.0, 0.5).normalized() * angle);
    EXPECT_NEAR(q.norm(), 1.0, 4e-16) << angle;
    EXPECT_NEAR(2.0 * std::atan2(q.vec().norm(), q.w()), angle, 1e-15) << angle;
  }
}

}  // namespace
}  // namespace hips::estimation
