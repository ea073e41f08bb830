// WGS-84 conversions against closed-form values and published arc lengths.
#include <gtest/gtest.h>

#include <cmath>

#include "base/geodesy.hpp"

namespace hips::base {
namespace {

constexpr double kB = 6356752.314245179;  // WGS-84 semi-minor axis, m (published)

TEST(Geodetic, EcefOfCardinalPoints) {
  const Vec3 a = geodetic_to_ecef({0.0, 0.0, 0.0});
  EXPECT_NEAR(a.x(), 6378137.0, 1e-6);
  EXPECT_NEAR(a.y(), 0.0, 1e-6);
  EXPECT_NEAR(a.z(), 0.0, 1e-6);
  const Vec3 b = geodetic_to_ecef({0.0, 90.0, 100.0});
  EXPECT_NEAR(b.x(), 0.0, 1e-6);
  EXPECT_NEAR(b.y(), 6378237.0, 1e-6);
  const Vec3 c = geodetic_to_ecef({90.0, 0.0, 0.0});
  EXPECT_NEAR(c.z(), kB, 1e-4);  // the pole sits at the semi-minor axis
  EXPECT_NEAR(std::hypot(c.x(), c.y()), 0.0, 1e-6);
  const Vec3 d = geodetic_to_ecef({-90.0, 0.0, 10.0});
  EXPECT_NEAR(d.z(), -(kB + 10.0), 1e-4);
}

TEST(Geodetic, EnuAlongTheEquatorIsTheChordNotTheArc) {
  // One degree east on the equator: ECEF (a cos 1, a sin 1, 0); in ENU at (0,0): e = a sin 1,
  // u = a cos 1 - a. A flat-earth shortcut would give e = a * pi/180 and u = 0.
  const double a = 6378137.0;
  const double one = kPi / 180.0;
  const Vec3 enu = geodetic_to_enu({0.0, 1.0, 0.0}, {0.0, 0.0, 0.0});
  EXPECT_NEAR(enu.x(), a * std::sin(one), 1e-6);
  EXPECT_NEAR(enu.y(), 0.0, 1e-6);
  EXPECT_NEAR(enu.z(), a * std::cos(one) - a, 1e-6);
  EXPECT_GT(std::abs(enu.z()), 900.0);
}

TEST(Geodetic, UpIsUpAndOriginIsZero) {
  const Geodetic o{48.8584, 2.2945, 35.0};
  const Vec3 z = geodetic_to_enu(o, o);
  EXPECT_NEAR(z.norm(), 0.0, 1e-6);
  const Vec3 up = geodetic_to_enu({o.lat_deg, o.lon_deg, o.alt_m + 50.0}, o);
  EXPECT_NEAR(up.x(), 0.0, 1e-6);
  EXPECT_NEAR(up.y(), 0.0, 1e-6);
  EXPECT_NEAR(up.z(), 50.0, 1e-6);
}

TEST(Geodetic, DegreeLengthsAt45MatchPublishedValues) {
  // Published lengths of a degree at 45 deg latitude: 111,132 m of latitude and 78,847 m of
  // longitude (to 1 m). Over 0.01 deg that is 1111.32 m and 788.47 m to 1 cm.
  const Geodetic o{45.0, 10.0, 0.0};
  const Vec3 n = geodetic_to_enu({45.01, 10.0, 0.0}, o);
  EXPECT_NEAR(n.y(), 1111.32, 0.02);
  EXPECT_NEAR(n.x(), 0.0, 1e-6);
  const Vec3 e = geodetic_to_enu({45.0, 10.01, 0.0}, o);
  EXPECT_NEAR(e.x(), 788.47, 0.02);
  // Exact radii of curvature: meridian M and prime vertical N (first order in the offset).
  const double s = std::sin(45.0 * kDegToRad);
  const double w = 1.0 - kWgs84E2 * s * s;
  const double m = kWgs84A * (1.0 - kWgs84E2) / (w * std::sqrt(w));
  const double nn = kWgs84A / std::sqrt(w);
  const Vec3 n2 = geodetic_to_enu({45.0001, 10.0, 0.0}, o);
  const Vec3 e2 = geodetic_to_enu({45.0, 10.0001, 0.0}, o);
  EXPECT_NEAR(n2.y(), m * 1e-4 * kDegToRad, 1e-4);
  EXPECT_NEAR(e2.x(), nn * std::cos(45.0 * kDegToRad) * 1e-4 * kDegToRad, 1e-4);
}

TEST(Geodetic, EnuPreservesEcefDistances) {
  const Geodetic o{-33.9, 151.2, 20.0};
  const Geodetic p{-33.8995, 151.2012, 31.0};
  const Geodetic q{-33.9007, 151.1991, 12.0};
  const Vec3 dp = geodetic_to_enu(p, o) - geodetic_to_enu(q, o);
  const Vec3 de = geodetic_to_ecef(p) - geodetic_to_ecef(q);
  EXPECT_NEAR(dp.norm(), de.norm(), 1e-6);
}

}  // namespace
}  // namespace hips::base
