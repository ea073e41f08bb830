#include "firmware/exports/map_formats.hpp"

#include <algorithm>
#include <cmath>
#include <ostream>
#include <string_view>

#include "base/checked_int.hpp"
#include "base/text_writer.hpp"

#include "firmware/exports/iso_time.hpp"
#include "firmware/exports/uncertainty.hpp"

namespace hips::exports {
namespace {

struct RowGeo {
  Geodetic g;
  double sigma;  // NaN when unknown
  bool placed;   // false when the row cannot be put on Earth (it is then left out)
};

/// The row on Earth; with_sigma: also its circular sigma (the costly part, only where written).
RowGeo locate(const TrackRow& r, const EnuFrame& frame, bool with_sigma = true) {
  const double z = std::isfinite(r.z) ? r.z : 0.0;
  RowGeo out;
  out.g = frame.to_geodetic(Vec3(r.x, r.y, z));
  out.sigma = with_sigma && r.has_cov() ? circular_sigma(r.cov()) : std::nan("");
  out.placed = std::isfinite(out.g.lat_deg) && std::isfinite(out.g.lon_deg) &&
               std::isfinite(out.g.alt_m) && std::isfinite(r.heading_deg);
  return out;
}

// Fixed-point text of a number; `absent` (JSON: "null") where it is not finite, since RFC 8259
// has no NaN. "-0.000" is written "0.000": legal, but it confuses readers and diffs.
void num(base::TextWriter& w, double v, int decimals, std::string_view absent = "null") {
  if (!std::isfinite(v)) {
    w.put(absent);
    return;
  }
  const std::size_t at = w.size();
  w.fixed(v, decimals);
  const std::string_view t = w.view().substr(at);
  if (!t.empty() && t.front() == '-' && t.find_first_not_of("0.", 1) == std::string_view::npos) {
    w.truncate(at);
    w.fixed(0.0, decimals);
  }
}

std::string json_escape(const std::string& s) {
  std::string o;
  for (const char ch : s) {
    const unsigned char c = static_cast<unsigned char>(ch);
    if (c == '"')
      o += "\\\"";
    else if (c == '\\')
      o += "\\\\";
    else if (c < 0x20) {
      char b[8];
      base::TextWriter w(b);
      w.put("\\u").hex(c, 4);
      o += w.view();
    } else {
      o += ch;
    }
  }
  return o;
}

std::string xml_escape(const std::string& s) {
  std::string o;
  for (const char c : s) {
    switch (c) {
      case '&': o += "&amp;"; break;
      case '<': o += "&lt;"; break;
      case '>': o += "&gt;"; break;
      case '"': o += "&quot;"; break;
      case '\'': o += "&apos;"; break;
      default:
        if (static_cast<unsigned char>(c) >= 0x20 || c == '\t' || c == '\n') o += c;
    }
  }
  return o;
}

/// The UTC time of a row (when the start time is known), saturated against absurd clocks.
void put_row_time(base::TextWriter& w, int64_t first_t_us, int64_t t_us,
                  const MapExportOptions& opt) {
  const int64_t unix_us =
      base::saturating_add(opt.start_unix_us, base::saturating_sub(t_us, first_t_us));
  char tbuf[48];
  const std::size_t n = format_iso8601_utc(unix_us, 3, tbuf, sizeof tbuf);
  if (n > 0)
    w.put(std::string_view(tbuf, n));
  else
    w.fail();
}

constexpr int kDeg = 7;  // 7 decimals of a degree: 1.1 cm, the most RFC 7946 sensibly needs
constexpr std::size_t kLineMax = 4096;

/// One output line: formatted in a fixed buffer, then written. A line that does not fit (it
/// cannot with finite, range-checked values) is not written and marks the output failed.
class Line {
 public:
  base::TextWriter w{buf_};
  void emit(std::ostream& os, bool& failed) {
    if (!w.ok())
      failed = true;
    else
      os.write(w.data(), static_cast<std::streamsize>(w.size()));
    w.truncate(0);
  }

 private:
  char buf_[kLineMax];
};

class VectorRows final : public TrackRows {
 public:
  explicit VectorRows(const Track& t) : t_(t) {}
  bool for_each(const std::function<void(const TrackRow&)>& fn) const override {
    for (const TrackRow& r : t_.rows) fn(r);
    return true;
  }

 private:
  const Track& t_;
};

struct Summary {
  long placed = 0;
  int64_t first_t = 0, last_t = 0;
  int64_t last_steps = 0;
  double w = 180.0, s = 90.0, e = -180.0, n = -90.0;
};

bool summarize(const TrackRows& rows, const EnuFrame& frame, Summary& sum) {
  return rows.for_each([&](const TrackRow& r) {
    const RowGeo g = locate(r, frame, false);
    if (!g.placed) return;
    if (sum.placed++ == 0) sum.first_t = r.t_us;
    sum.last_t = r.t_us;
    sum.last_steps = r.steps;
    sum.w = std::min(sum.w, g.g.lon_deg);
    sum.e = std::max(sum.e, g.g.lon_deg);
    sum.s = std::min(sum.s, g.g.lat_deg);
    sum.n = std::max(sum.n, g.g.lat_deg);
  });
}

void geojson_path(std::ostream& os, const TrackRows& rows, const EnuFrame& frame,
                  const MapExportOptions& opt, const Summary& sum, bool& failed) {
  os << "{\"type\":\"Feature\",\"geometry\":{\"type\":\"LineString\",\"coordinates\":[";
  long i = 0;
  Line l;
  failed |= !rows.for_each([&](const TrackRow& r) {
    const RowGeo g = locate(r, frame, false);
    if (!g.placed) return;
    l.w.put(i++ ? ",[" : "[");
    num(l.w, g.g.lon_deg, kDeg);
    l.w.put(',');
    num(l.w, g.g.lat_deg, kDeg);
    l.w.put(']');
    l.emit(os, failed);
  });
  l.w.put("]},\"properties\":{\"kind\":\"path\",\"name\":\"").put(json_escape(opt.name));
  l.w.put("\",\"t_start_us\":").integer(sum.first_t).put(",\"t_end_us\":").integer(sum.last_t);
  if (opt.has_start_time) {
    l.w.put(",\"time_start\":\"");
    put_row_time(l.w, sum.first_t, sum.first_t, opt);
    l.w.put("\",\"time_end\":\"");
    put_row_time(l.w, sum.first_t, sum.last_t, opt);
    l.w.put('"');
  }
  l.w.put(",\"steps\":").integer(sum.last_steps).put(",\"origin\":{\"lat_deg\":");
  num(l.w, frame.origin().lat_deg, 9);
  l.w.put(",\"lon_deg\":");
  num(l.w, frame.origin().lon_deg, 9);
  l.w.put(",\"alt_m\":");
  num(l.w, frame.origin().alt_m, 3);
  l.w.put("}}}");
  l.emit(os, failed);
}

void geojson_point(base::TextWriter& w, const TrackRow& r, const RowGeo& g, int64_t first_t,
                   const MapExportOptions& opt) {
  w.put("{\"type\":\"Feature\",\"geometry\":{\"type\":\"Point\",\"coordinates\":[");
  num(w, g.g.lon_deg, kDeg);
  w.put(',');
  num(w, g.g.lat_deg, kDeg);
  w.put("]},\"properties\":{\"kind\":\"row\",\"t_us\":").integer(r.t_us);
  if (opt.has_start_time) {
    w.put(",\"time\":\"");
    put_row_time(w, first_t, r.t_us, opt);
    w.put('"');
  }
  w.put(",\"x_m\":");
  num(w, r.x, 3);
  w.put(",\"y_m\":");
  num(w, r.y, 3);
  w.put(",\"alt_m\":");
  num(w, g.g.alt_m, 3);
  w.put(",\"heading_deg\":");
  num(w, r.heading_deg, 2);
  w.put(",\"course_deg\":");
  num(w, compass_course_deg(r.heading_deg), 2);
  w.put(",\"sigma_m\":");
  num(w, g.sigma, 3);
  w.put(",\"activity\":");
  if (r.activity == Activity::kUnknown)
    w.put("null");
  else
    w.put('"').put(to_string(r.activity)).put('"');
  w.put(",\"steps\":").integer(r.steps).put(",\"event\":");
  if (r.event == TrackEvent::kNone)
    w.put("null");
  else
    w.put('"').put(to_string(r.event)).put('"');
  w.put("}}");
}

}  // namespace

bool parse_map_format(const std::string& s, MapFormat& out) {
  if (s == "geojson")
    out = MapFormat::kGeoJson;
  else if (s == "gpx")
    out = MapFormat::kGpx;
  else if (s == "csv")
    out = MapFormat::kCsv;
  else
    return false;
  return true;
}

bool write_geojson(std::ostream& os, const TrackRows& rows, const EnuFrame& frame,
                   const MapExportOptions& opt) {
  Summary sum;
  bool failed = !summarize(rows, frame, sum);
  Line l;
  os << "{\"type\":\"FeatureCollection\",\n";
  if (sum.placed > 0) {
    l.w.put("\"bbox\":[");
    num(l.w, sum.w, kDeg);
    l.w.put(',');
    num(l.w, sum.s, kDeg);
    l.w.put(',');
    num(l.w, sum.e, kDeg);
    l.w.put(',');
    num(l.w, sum.n, kDeg);
    l.w.put("],\n");
    l.emit(os, failed);
  }
  os << "\"features\":[\n";
  bool first = true;
  if (sum.placed >= 2) {  // RFC 7946 3.1.4: a LineString needs two or more positions
    geojson_path(os, rows, frame, opt, sum, failed);
    first = false;
  }
  failed |= !rows.for_each([&](const TrackRow& r) {
    const RowGeo g = locate(r, frame);
    if (!g.placed) return;
    l.w.put(first ? "" : ",\n");
    first = false;
    geojson_point(l.w, r, g, sum.first_t, opt);
    l.emit(os, failed);
  });
  os << "\n]}\n";
  return !failed;
}

bool write_gpx(std::ostream& os, const TrackRows& rows, const EnuFrame& frame,
               const MapExportOptions& opt) {
  os << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
     << "<gpx version=\"1.1\" creator=\"HIPS\" xmlns=\"http://www.topografix.com/GPX/1/1\" "
     << "xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\" "
     << "xsi:schemaLocation=\"http://www.topografix.com/GPX/1/1 "
        "http://www.topografix.com/GPX/1/1/gpx.xsd\" "
     << "xmlns:hips=\"urn:hips:track:1\">\n";
  os << " <metadata><name>" << xml_escape(opt.name) << "</name>";
  if (opt.has_start_time) {
    Line l;
    l.w.put("<time>");
    put_row_time(l.w, 0, 0, opt);
    l.w.put("</time>");
    bool ignored = false;
    l.emit(os, ignored);
  }
  os << "</metadata>\n <trk><name>" << xml_escape(opt.name) << "</name><trkseg>\n";
  bool failed = false, have_first = false;
  int64_t first_t = 0;
  Line l;
  failed |= !rows.for_each([&](const TrackRow& r) {
    const RowGeo g = locate(r, frame);
    if (!g.placed) return;
    if (!have_first) first_t = r.t_us, have_first = true;
    // Element order is fixed by the GPX 1.1 schema (wptType): ele, time, ..., type, extensions.
    l.w.put("  <trkpt lat=\"");
    num(l.w, g.g.lat_deg, kDeg);
    l.w.put("\" lon=\"");
    num(l.w, g.g.lon_deg, kDeg);
    l.w.put("\"><ele>");
    num(l.w, g.g.alt_m, 3);
    l.w.put("</ele>");
    if (opt.has_start_time) {
      l.w.put("<time>");
      put_row_time(l.w, first_t, r.t_us, opt);
      l.w.put("</time>");
    }
    if (r.event != TrackEvent::kNone) l.w.put("<type>").put(to_string(r.event)).put("</type>");
    l.w.put("<extensions><hips:t_us>").integer(r.t_us).put("</hips:t_us><hips:heading_deg>");
    num(l.w, r.heading_deg, 2);
    l.w.put("</hips:heading_deg>");
    if (std::isfinite(g.sigma)) {
      l.w.put("<hips:sigma_m>");
      num(l.w, g.sigma, 3);
      l.w.put("</hips:sigma_m>");
    }
    l.w.put("<hips:steps>").integer(r.steps).put("</hips:steps>");
    if (r.activity != Activity::kUnknown)
      l.w.put("<hips:activity>").put(to_string(r.activity)).put("</hips:activity>");
    l.w.put("</extensions></trkpt>\n");
    l.emit(os, failed);
  });
  os << " </trkseg></trk>\n</gpx>\n";
  return !failed;
}

bool write_geo_csv(std::ostream& os, const TrackRows& rows, const EnuFrame& frame,
                   const MapExportOptions& opt) {
  os << "lat_deg,lon_deg,alt_m,t_us,time_utc,x,y,heading_deg,course_deg,sigma_m,activity,steps,"
        "event\n";
  bool failed = false, have_first = false;
  int64_t first_t = 0;
  Line l;
  failed |= !rows.for_each([&](const TrackRow& r) {
    const RowGeo g = locate(r, frame);
    if (!g.placed) return;
    if (!have_first) first_t = r.t_us, have_first = true;
    num(l.w, g.g.lat_deg, kDeg, "");
    l.w.put(',');
    num(l.w, g.g.lon_deg, kDeg, "");
    l.w.put(',');
    num(l.w, g.g.alt_m, 3, "");
    l.w.put(',').integer(r.t_us).put(',');
    if (opt.has_start_time) put_row_time(l.w, first_t, r.t_us, opt);
    l.w.put(',');
    num(l.w, r.x, 3, "");
    l.w.put(',');
    num(l.w, r.y, 3, "");
    l.w.put(',');
    num(l.w, r.heading_deg, 2, "");
    l.w.put(',');
    num(l.w, compass_course_deg(r.heading_deg), 2, "");
    l.w.put(',');
    num(l.w, g.sigma, 3, "");
    l.w.put(',').put(to_string(r.activity)).put(',').integer(r.steps).put(',');
    l.w.put(to_string(r.event)).put('\n');
    l.emit(os, failed);
  });
  return !failed;
}

bool write_map(MapFormat f, std::ostream& os, const TrackRows& rows, const EnuFrame& frame,
               const MapExportOptions& opt) {
  switch (f) {
    case MapFormat::kGeoJson: return write_geojson(os, rows, frame, opt);
    case MapFormat::kGpx: return write_gpx(os, rows, frame, opt);
    case MapFormat::kCsv: return write_geo_csv(os, rows, frame, opt);
  }
  return false;
}

bool write_geojson(std::ostream& os, const Track& t, const EnuFrame& f, const MapExportOptions& o) {
  return write_geojson(os, VectorRows(t), f, o);
}
bool write_gpx(std::ostream& os, const Track& t, const EnuFrame& f, const MapExportOptions& o) {
  return write_gpx(os, VectorRows(t), f, o);
}
bool write_geo_csv(std::ostream& os, const Track& t, const EnuFrame& f, const MapExportOptions& o) {
  return write_geo_csv(os, VectorRows(t), f, o);
}
bool write_map(MapFormat fm, std::ostream& os, const Track& t, const EnuFrame& f,
               const MapExportOptions& o) {
  return write_map(fm, os, VectorRows(t), f, o);
}

}  // namespace hips::exports
