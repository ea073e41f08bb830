// GeoJSON, GPX and geographic CSV parsed back and checked against RFC 7946 / GPX 1.1 rules.
#include <gtest/gtest.h>

#include <functional>
#include <sstream>

#include "firmware/exports/iso_time.hpp"
#include "firmware/exports/map_formats.hpp"
#include "firmware/exports/uncertainty.hpp"
#include "tests/exports/mini_json.hpp"
#include "tests/exports/mini_xml.hpp"
#include "tests/exports/synthetic_track.hpp"

namespace hips::exports {
namespace {

using test::JValue;

const Geodetic kOrigin{48.8583, 2.2945, 35.0};  // lat and lon far apart: order mistakes show

std::size_t decimals(const std::string& num) {
  const std::size_t dot = num.find('.');
  return dot == std::string::npos ? 0 : num.size() - dot - 1;
}

bool any_member_named(const JValue& v, const std::string& name) {
  if (v.type == JValue::kObj) {
    for (const auto& kv : v.o) {
      if (kv.first == name || any_member_named(kv.second, name)) return true;
    }
  }
  if (v.type == JValue::kArr) {
    for (const auto& e : v.a) {
      if (any_member_named(e, name)) return true;
    }
  }
  return false;
}

// RFC 7946 3.1.1: a position is an array of two or more numbers, longitude first.
void check_position(const JValue& p) {
  ASSERT_EQ(p.type, JValue::kArr);
  ASSERT_GE(p.a.size(), 2u);
  ASSERT_LE(p.a.size(), 3u);
  for (const JValue& c : p.a) {
    ASSERT_EQ(c.type, JValue::kNum);
    EXPECT_LE(decimals(c.s), 7u) << c.s;
  }
  EXPECT_GE(p.a[0].n, -180.0);
  EXPECT_LE(p.a[0].n, 180.0);
  EXPECT_GE(p.a[1].n, -90.0);
  EXPECT_LE(p.a[1].n, 90.0);
}

JValue geojson_of(const Track& t, const MapExportOptions& opt) {
  std::ostringstream os;
  write_geojson(os, t, EnuFrame(kOrigin), opt);
  JValue v;
  std::string err;
  EXPECT_TRUE(test::parse_json(os.str(), v, err)) << err << "\n" << os.str().substr(0, 400);
  return v;
}

TEST(ExportGeoJson, IsAValidRfc7946FeatureCollection) {
  const Track t = test::make_square_track();
  MapExportOptions opt;
  const JValue v = geojson_of(t, opt);
  ASSERT_EQ(v.type, JValue::kObj);
  ASSERT_TRUE(v.has("type"));
  EXPECT_EQ(v.get("type")->s, "FeatureCollection");
  EXPECT_FALSE(any_member_named(v, "crs"));  // RFC 7946 removed 'crs'
  const JValue* feats = v.get("features");
  ASSERT_TRUE(feats && feats->type == JValue::kArr);
  ASSERT_EQ(feats->a.size(), t.rows.size() + 1);  // the path plus one point per row
  int lines = 0, points = 0;
  for (const JValue& f : feats->a) {
    ASSERT_EQ(f.get("type")->s, "Feature");
    ASSERT_TRUE(f.has("geometry") && f.has("properties"));  // both members are required
    const JValue& g = *f.get("geometry");
    const std::string& gt = g.get("type")->s;
    const JValue& coords = *g.get("coordinates");
    if (gt == "LineString") {
      ++lines;
      ASSERT_GE(coords.a.size(), 2u);
      ASSERT_EQ(coords.a.size(), t.rows.size());
      for (const JValue& p : coords.a) check_position(p);
    } else {
      ASSERT_EQ(gt, "Point");
      ++points;
      check_position(coords);
    }
  }
  EXPECT_EQ(lines, 1);
  EXPECT_EQ(points, static_cast<int>(t.rows.size()));
  // bbox: [west, south, east, north] holding every position
  const JValue* bbox = v.get("bbox");
  ASSERT_TRUE(bbox && bbox->a.size() == 4u);
  EXPECT_LE(bbox->a[0].n, bbox->a[2].n);
  EXPECT_LE(bbox->a[1].n, bbox->a[3].n);
  for (const JValue& p : feats->a[0].get("geometry")->get("coordinates")->a) {
    EXPECT_GE(p.a[0].n, bbox->a[0].n);
    EXPECT_LE(p.a[0].n, bbox->a[2].n);
    EXPECT_GE(p.a[1].n, bbox->a[1].n);
    EXPECT_LE(p.a[1].n, bbox->a[3].n);
  }
}

TEST(ExportGeoJson, CoordinatesAreLonLatAndPointEastMovesLongitude) {
  const Track t = test::make_square_track();
  const JValue v = geojson_of(t, MapExportOptions{});
  const JValue& path = *v.get("features")->a[0].get("geometry")->get("coordinates");
  EXPECT_NEAR(path.a[0].a[0].n, kOrigin.lon_deg, 1e-7);  // first is longitude
  EXPECT_NEAR(path.a[0].a[1].n, kOrigin.lat_deg, 1e-7);
  // Row 14 is 9.8 m east of the start: longitude grows by 9.8 m / (N cos lat), latitude ~same.
  const EnuFrame f(kOrigin);
  const Geodetic g = f.to_geodetic(Vec3(9.8, 0, 0));
  EXPECT_NEAR(path.a[14].a[0].n, g.lon_deg, 1e-7);
  EXPECT_NEAR(path.a[14].a[1].n, g.lat_deg, 1e-7);
  EXPECT_GT(path.a[14].a[0].n - kOrigin.lon_deg, 1.0e-4);
  EXPECT_LT(std::fabs(path.a[14].a[1].n - kOrigin.lat_deg), 1e-6);
  // 7 decimals of a degree keep the position to about a centimetre.
  for (std::size_t i = 0; i < t.rows.size(); ++i) {
    const Vec3 back = f.to_enu({path.a[i].a[1].n, path.a[i].a[0].n, 35.0});
    EXPECT_LT(std::hypot(back.x() - t.rows[i].x, back.y() - t.rows[i].y), 0.012) << i;
  }
}

TEST(ExportGeoJson, PointPropertiesCarryTheRow) {
  const Track t = test::make_square_track();
  MapExportOptions opt;
  opt.has_start_time = true;
  ASSERT_TRUE(parse_iso8601_utc("2026-12-13T10:00:00Z", opt.start_unix_us));
  const JValue v = geojson_of(t, opt);
  const auto& feats = v.get("features")->a;
  for (std::size_t i = 0; i < t.rows.size(); ++i) {
    const JValue& p = *feats[i + 1].get("properties");
    const TrackRow& r = t.rows[i];
    EXPECT_EQ(static_cast<int64_t>(p.get("t_us")->n), r.t_us);
    EXPECT_NEAR(p.get("heading_deg")->n, r.heading_deg, 0.005);
    EXPECT_NEAR(p.get("course_deg")->n, compass_course_deg(r.heading_deg), 0.005);
    EXPECT_NEAR(p.get("sigma_m")->n, circular_sigma(r.cov()), 0.0005);
    EXPECT_EQ(static_cast<int64_t>(p.get("steps")->n), r.steps);
    EXPECT_EQ(p.get("event")->s, to_string(r.event));
    EXPECT_EQ(p.get("activity")->s, to_string(r.activity));
    char want[40];
    format_iso8601_utc(opt.start_unix_us + r.t_us - t.rows[0].t_us, 3, want, sizeof want);
    ASSERT_TRUE(p.has("time"));
    EXPECT_EQ(p.get("time")->s, want);
  }
  EXPECT_EQ(feats[1].get("properties")->get("time")->s, "2026-12-13T10:00:00.000Z");
}

TEST(ExportGeoJson, UnknownsAreNullNotNaNAndNoTimeWithoutStart) {
  Track t;
  TrackRow r;
  r.event = TrackEvent::kStart;
  t.rows.push_back(r);
  MapExportOptions opt;
  opt.name = "he said \"go\"\\";
  std::ostringstream os;
  write_geojson(os, t, EnuFrame(kOrigin), opt);
  EXPECT_EQ(os.str().find("nan"), std::string::npos);
  JValue v;
  std::string err;
  ASSERT_TRUE(test::parse_json(os.str(), v, err)) << err;
  const auto& feats = v.get("features")->a;
  ASSERT_EQ(feats.size(), 1u);  // one row: no LineString (it needs two positions)
  const JValue& p = *feats[0].get("properties");
  EXPECT_EQ(p.get("sigma_m")->type, JValue::kNull);
  EXPECT_EQ(p.get("activity")->type, JValue::kNull);
  EXPECT_FALSE(p.has("time"));
}

TEST(ExportGeoJson, NameIsEscaped) {
  Track t = test::make_square_track();
  MapExportOptions opt;
  opt.name = "crew \"A\"\\1\n";
  const JValue v = geojson_of(t, opt);
  EXPECT_EQ(v.get("features")->a[0].get("properties")->get("name")->s, opt.name);
}

TEST(ExportGpx, IsWellFormedGpx11WithRequiredElements) {
  const Track t = test::make_square_track();
  MapExportOptions opt;
  opt.name = "Crew <A> & B";
  opt.has_start_time = true;
  ASSERT_TRUE(parse_iso8601_utc("2026-12-13T10:00:00Z", opt.start_unix_us));
  std::ostringstream os;
  write_gpx(os, t, EnuFrame(kOrigin), opt);
  test::XmlParser xp(os.str());
  std::string err;
  const auto root = xp.parse(err);
  ASSERT_TRUE(root) << err;
  EXPECT_NE(xp.declaration().find("version=\"1.0\""), std::string::npos);
  EXPECT_EQ(root->name, "gpx");
  ASSERT_TRUE(root->attr("version") && root->attr("creator") && root->attr("xmlns"));
  EXPECT_EQ(root->at("version"), "1.1");
  EXPECT_EQ(root->at("xmlns"), "http://www.topografix.com/GPX/1/1");
  ASSERT_TRUE(root->attr("xmlns:hips"));  // the extension prefix is declared
  ASSERT_TRUE(root->has_child("metadata"));
  EXPECT_EQ(root->child("metadata")->child("name")->text, "Crew <A> & B");
  ASSERT_TRUE(root->has_child("trk"));
  const test::XNode* trk = root->child("trk");
  ASSERT_TRUE(trk->has_child("trkseg"));
  const test::XNode* seg = trk->child("trkseg");
  const auto pts = seg->all("trkpt");
  ASSERT_EQ(pts.size(), t.rows.size());
  const EnuFrame f(kOrigin);
  int64_t prev = INT64_MIN;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const test::XNode& p = *pts[i];
    ASSERT_TRUE(p.attr("lat") && p.attr("lon"));  // required attributes of wptType
    const double lat = std::stod(p.at("lat")), lon = std::stod(p.at("lon"));
    EXPECT_GE(lat, -90.0);
    EXPECT_LE(lat, 90.0);
    EXPECT_GE(lon, -180.0);
    EXPECT_LT(lon, 180.0);
    const Vec3 back = f.to_enu({lat, lon, 35.0});
    EXPECT_LT(std::hypot(back.x() - t.rows[i].x, back.y() - t.rows[i].y), 0.012);
    // wptType is a sequence: ele, time, ..., type, ..., extensions, in that order
    std::vector<std::string> order;
    for (const auto& c : p.children) order.push_back(c->name);
    ASSERT_GE(order.size(), 3u);
    EXPECT_EQ(order[0], "ele");
    EXPECT_EQ(order[1], "time");
    EXPECT_EQ(order.back(), "extensions");
    int64_t tt = 0;
    ASSERT_TRUE(parse_iso8601_utc(p.child("time")->text, tt)) << p.child("time")->text;
    EXPECT_EQ(tt, opt.start_unix_us + t.rows[i].t_us - t.rows[0].t_us);
    EXPECT_GE(tt, prev);
    prev = tt;
    EXPECT_EQ(std::stoll(p.child("extensions")->child("hips:t_us")->text), t.rows[i].t_us);
  }
}

TEST(ExportGpx, WithoutStartTimeHasNoTimeElements) {
  const Track t = test::make_square_track();
  std::ostringstream os;
  write_gpx(os, t, EnuFrame(kOrigin), MapExportOptions{});
  test::XmlParser xp(os.str());
  std::string err;
  const auto root = xp.parse(err);
  ASSERT_TRUE(root) << err;
  for (const test::XNode* p : root->child("trk")->child("trkseg")->all("trkpt")) {
    EXPECT_FALSE(p->has_child("time"));
  }
}

TEST(ExportGeoCsv, RowsRoundTrip) {
  const Track t = test::make_square_track();
  std::ostringstream os;
  write_geo_csv(os, t, EnuFrame(kOrigin), MapExportOptions{});
  std::istringstream in(os.str());
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line.rfind("lat_deg,lon_deg,alt_m,t_us,", 0), 0u);
  const EnuFrame f(kOrigin);
  std::size_t i = 0;
  while (std::getline(in, line)) {
    ASSERT_LT(i, t.rows.size());
    std::vector<std::string> c;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) c.push_back(cell);
    if (!line.empty() && line.back() == ',') c.push_back("");
    ASSERT_EQ(c.size(), 13u) << line;
    const Vec3 back = f.to_enu({std::stod(c[0]), std::stod(c[1]), std::stod(c[2])});
    EXPECT_LT(std::hypot(back.x() - t.rows[i].x, back.y() - t.rows[i].y), 0.012);
    EXPECT_EQ(std::stoll(c[3]), t.rows[i].t_us);
    EXPECT_TRUE(c[4].empty());  // no start time given
    EXPECT_EQ(c[12], to_string(t.rows[i].event));
    ++i;
  }
  EXPECT_EQ(i, t.rows.size());
}

}  // namespace
}  // namespace hips::exports
