// Geodetic conversions against an independent implementation: the reference numbers below
// were produced by GeographicLib's CartConvert (Debian package geographiclib-tools), e.g.
//   echo 27.99 86.93 8820 | CartConvert -p 6
//   echo 48.8592 2.2960 42 | CartConvert -l 48.8583 2.2945 35 -p 9
//   echo 10 20 0 | CartConvert -r -l 52.5163 13.3777 34 -p 9
#include <gtest/gtest.h>

#include <random>

#include "firmware/exports/geodetic.hpp"
#include "firmware/exports/iso_time.hpp"

namespace hips::exports {
namespace {

struct EcefCase {
  double lat, lon, h, x, y, z;
};

const EcefCase kEcef[] = {
    {27.99, 86.93, 8820, 302271.432714, 5635928.367499, 2979666.134903},
    {48.8583, 2.2945, 35, 4200967.195383, 168324.359368, 4780232.083709},
    {-33.8568, 151.2153, 5, -4646972.276464, 2553078.919527, -3533269.913086},
    {0, 0, 0, 6378137.0, 0.0, 0.0},
    {89.99, 45, 100, 789.808041, 789.808041, 6356852.216772},
};

TEST(ExportGeodetic, ToEcefMatchesGeographicLib) {
  for (const EcefCase& c : kEcef) {
    const Vec3 e = geodetic_to_ecef({c.lat, c.lon, c.h});
    EXPECT_NEAR(e.x(), c.x, 1e-5) << c.lat << "," << c.lon;
    EXPECT_NEAR(e.y(), c.y, 1e-5) << c.lat << "," << c.lon;
    EXPECT_NEAR(e.z(), c.z, 1e-5) << c.lat << "," << c.lon;
  }
}

TEST(ExportGeodetic, FromEcefMatchesGeographicLib) {
  for (const EcefCase& c : kEcef) {
    const Geodetic g = ecef_to_geodetic(Vec3(c.x, c.y, c.z));
    EXPECT_NEAR(g.lat_deg, c.lat, 1e-9) << c.lat;
    EXPECT_NEAR(g.lon_deg, c.lon, 1e-9) << c.lon;
    EXPECT_NEAR(g.alt_m, c.h, 1e-5) << c.h;
  }
}

TEST(ExportGeodetic, PolesAndAxis) {
  const Geodetic n = ecef_to_geodetic(Vec3(0, 0, kWgs84B + 10.0));
  EXPECT_DOUBLE_EQ(n.lat_deg, 90.0);
  EXPECT_NEAR(n.alt_m, 10.0, 1e-9);
  const Geodetic s = ecef_to_geodetic(geodetic_to_ecef({-90.0, 0.0, 5.0}));
  EXPECT_NEAR(s.lat_deg, -90.0, 1e-9);
  EXPECT_NEAR(s.alt_m, 5.0, 1e-6);
}

TEST(ExportGeodetic, EnuOfAKnownPoint) {
  const EnuFrame f({48.8583, 2.2945, 35});
  const Vec3 enu = f.to_enu({48.8592, 2.2960, 42});
  EXPECT_NEAR(enu.x(), 110.067460105, 1e-6);
  EXPECT_NEAR(enu.y(), 100.088045165, 1e-6);
  EXPECT_NEAR(enu.z(), 6.998265996, 1e-6);
}

TEST(ExportGeodetic, GeodeticOfKnownEnuPoints) {
  const EnuFrame f({52.5163, 13.3777, 34});
  Geodetic g = f.to_geodetic(Vec3(10, 20, 0));
  EXPECT_NEAR(g.lat_deg, 52.51647973037957, 1e-11);
  EXPECT_NEAR(g.lon_deg, 13.37784730751418, 1e-11);
  EXPECT_NEAR(g.alt_m, 34.000039191, 1e-6);  // the tangent plane rises above the ellipsoid
  g = f.to_geodetic(Vec3(-250.5, 1200.25, -3));
  EXPECT_NEAR(g.lat_deg, 52.52708601258519, 1e-11);
  EXPECT_NEAR(g.lon_deg, 13.37400905630163, 1e-11);
  EXPECT_NEAR(g.alt_m, 31.117883791, 1e-6);
  const EnuFrame eq({0, 0, 0});
  g = eq.to_geodetic(Vec3(1000, 0, 0));
  EXPECT_NEAR(g.lon_deg, 0.00898315276759, 1e-12);
  EXPECT_NEAR(g.lat_deg, 0.0, 1e-12);
  EXPECT_NEAR(g.alt_m, 0.078392797, 1e-7);
}

TEST(ExportGeodetic, RoundTripIsExactEverywhere) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> lat(-89.9, 89.9), lon(-180, 180), d(-5000, 5000),
      h(-100, 3000);
  for (int i = 0; i < 2000; ++i) {
    const EnuFrame f({lat(rng), lon(rng), h(rng)});
    const Vec3 p(d(rng), d(rng), d(rng) * 0.01);
    const Vec3 back = f.to_enu(f.to_geodetic(p));
    ASSERT_LT((back - p).norm(), 1e-6)
        << "origin " << f.origin().lat_deg << "," << f.origin().lon_deg;
  }
}

TEST(ExportGeodetic, DatelineWraps) {
  const EnuFrame f({10.0, 179.9999, 0.0});
  const Geodetic g = f.to_geodetic(Vec3(100.0, 0.0, 0.0));
  EXPECT_LT(g.lon_deg, -179.99);  // east of the antimeridian reads as about -180 + epsilon
  EXPECT_GE(g.lon_deg, -180.0);
}

TEST(ExportGeodetic, ParseOrigin) {
  Geodetic g;
  std::string err;
  ASSERT_TRUE(parse_origin("48.8583,2.2945", g, err)) << err;
  EXPECT_DOUBLE_EQ(g.lat_deg, 48.8583);
  EXPECT_DOUBLE_EQ(g.alt_m, 0.0);
  ASSERT_TRUE(parse_origin("-33.5, 151.25, 12.5", g, err)) << err;
  EXPECT_DOUBLE_EQ(g.alt_m, 12.5);
  EXPECT_FALSE(parse_origin("48.8583", g, err));
  EXPECT_FALSE(parse_origin("91,0", g, err));
  EXPECT_NE(err.find("latitude"), std::string::npos) << err;
  EXPECT_FALSE(parse_origin("10,abc", g, err));
  EXPECT_NE(err.find("longitude"), std::string::npos) << err;
  EXPECT_FALSE(parse_origin("1,2,3,4", g, err));
  EXPECT_FALSE(parse_origin("1,200", g, err));
}

TEST(ExportCourse, CompassBearingOfHeading) {
  EXPECT_DOUBLE_EQ(compass_course_deg(90.0), 0.0);     // north
  EXPECT_DOUBLE_EQ(compass_course_deg(0.0), 90.0);     // east
  EXPECT_DOUBLE_EQ(compass_course_deg(180.0), 270.0);  // west
  EXPECT_DOUBLE_EQ(compass_course_deg(-90.0), 180.0);  // south
  EXPECT_DOUBLE_EQ(compass_course_deg(135.0), 315.0);  // north-west
  EXPECT_DOUBLE_EQ(compass_course_deg(-179.0), 269.0);
  for (double h = -180.0; h <= 180.0; h += 0.37) {
    const double c = compass_course_deg(h);
    ASSERT_GE(c, 0.0);
    ASSERT_LT(c, 360.0);
  }
}

TEST(ExportIsoTime, FormatsKnownInstants) {
  char b[40];
  ASSERT_GT(format_iso8601_utc(0, 3, b, sizeof b), 0u);
  EXPECT_STREQ(b, "1970-01-01T00:00:00.000Z");
  // Reference seconds from GNU date (date -u -d @1765625618 +%FT%TZ, ...).
  format_iso8601_utc(1765625618LL * 1000000 + 123456, 3, b, sizeof b);
  EXPECT_STREQ(b, "2025-12-13T11:33:38.123Z");
  format_iso8601_utc(1709251199LL * 1000000, 0, b, sizeof b);
  EXPECT_STREQ(b, "2024-02-29T23:59:59Z");
  format_iso8601_utc(951868800LL * 1000000 + 7, 6, b, sizeof b);
  EXPECT_STREQ(b, "2000-03-01T00:00:00.000007Z");
  format_iso8601_utc(-1000, 3, b, sizeof b);
  EXPECT_STREQ(b, "1969-12-31T23:59:59.999Z");
  format_iso8601_utc(-2208988800LL * 1000000, 0, b, sizeof b);
  EXPECT_STREQ(b, "1900-01-01T00:00:00Z");
  EXPECT_EQ(format_iso8601_utc(0, 3, b, 10), 0u);  // too small: refused, not truncated
}

TEST(ExportIsoTime, ParsesAndRoundTrips) {
  int64_t t = 0;
  ASSERT_TRUE(parse_iso8601_utc("2100-12-31T12:00:00Z", t));
  EXPECT_EQ(t, 4133937600LL * 1000000);
  ASSERT_TRUE(parse_iso8601_utc("2024-02-29T23:59:59.5Z", t));
  EXPECT_EQ(t, 1709251199LL * 1000000 + 500000);
  ASSERT_TRUE(parse_iso8601_utc("2024-03-01T01:59:59+02:00", t));
  EXPECT_EQ(t, 1709251199LL * 1000000);
  EXPECT_FALSE(parse_iso8601_utc("2024-02-29T23:59:59", t));  // no zone
  EXPECT_FALSE(parse_iso8601_utc("2024-13-01T00:00:00Z", t));
  EXPECT_FALSE(parse_iso8601_utc("yesterday", t));
  char b[40];
  std::mt19937_64 rng(3);
  std::uniform_int_distribution<int64_t> d(-4'000'000'000'000'000LL, 4'000'000'000'000'000LL);
  for (int i = 0; i < 1000; ++i) {
    const int64_t u = d(rng);
    ASSERT_GT(format_iso8601_utc(u, 6, b, sizeof b), 0u);
    ASSERT_TRUE(parse_iso8601_utc(b, t)) << b;
    ASSERT_EQ(t, u) << b;
  }
}

}  // namespace
}  // namespace hips::exports
