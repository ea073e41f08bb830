#include "firmware/export/map_formats.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ostream>

#include "firmware/export/iso_time.hpp"
#include "firmware/export/uncertainty.hpp"

namespace hips::exports {
namespace {

struct RowGeo {
  Geodetic g;
  double sigma;  // NaN when unknown
};

RowGeo locate(const TrackRow& r, const EnuFrame& frame) {
  const double z = std::isfinite(r.z) ? r.z : 0.0;
  RowGeo out;
  out.g = frame.to_geodetic(Vec3(r.x, r.y, z));
  out.sigma = r.has_cov() ? circular_sigma(r.cov()) : std::nan("");
  return out;
}

// Fixed-point text of a finite double; RFC 8259 JSON has no NaN, callers write null instead.
std::string num(double v, int decimals) {
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", decimals, v);
  // "-0.000" -> "0.000": a negative zero is legal JSON but confuses readers and diffs
  if (b[0] == '-' && std::string(b + 1).find_first_not_of("0.") == std::string::npos) {
    return std::string(b + 1);
  }
  return b;
}

std::string json_escape(const std::string& s) {
  std::string o;
  for (const char ch : s) {
    const unsigned char c = static_cast<unsigned char>(ch);
    if (c == '"') o += "\\\"";
    else if (c == '\\') o += "\\\\";
    else if (c < 0x20) {
      char b[8];
      std::snprintf(b, sizeof b, "\\u%04x", c);
      o += b;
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

bool row_time(const Track& t, const TrackRow& r, const MapExportOptions& opt, char* buf,
              std::size_t cap) {
  if (!opt.has_start_time) return false;
  const int64_t unix_us = opt.start_unix_us + (r.t_us - t.rows.front().t_us);
  return format_iso8601_utc(unix_us, 3, buf, cap) > 0;
}

constexpr int kDeg = 7;  // 7 decimals of a degree: 1.1 cm, the most RFC 7946 sensibly needs

}  // namespace

bool parse_map_format(const std::string& s, MapFormat& out) {
  if (s == "geojson") out = MapFormat::kGeoJson;
  else if (s == "gpx") out = MapFormat::kGpx;
  else if (s == "csv") out = MapFormat::kCsv;
  else return false;
  return true;
}

void write_geojson(std::ostream& os, const Track& track, const EnuFrame& frame,
                   const MapExportOptions& opt) {
  std::vector<RowGeo> geo;
  geo.reserve(track.rows.size());
  double w = 180.0, s = 90.0, e = -180.0, n = -90.0;
  for (const TrackRow& r : track.rows) {
    geo.push_back(locate(r, frame));
    w = std::min(w, geo.back().g.lon_deg);
    e = std::max(e, geo.back().g.lon_deg);
    s = std::min(s, geo.back().g.lat_deg);
    n = std::max(n, geo.back().g.lat_deg);
  }
  char tbuf[40];
  os << "{\"type\":\"FeatureCollection\",\n";
  if (!geo.empty()) {
    os << "\"bbox\":[" << num(w, kDeg) << "," << num(s, kDeg) << "," << num(e, kDeg) << ","
       << num(n, kDeg) << "],\n";
  }
  os << "\"features\":[\n";
  bool first = true;
  if (geo.size() >= 2) {  // RFC 7946 3.1.4: a LineString needs two or more positions
    os << "{\"type\":\"Feature\",\"geometry\":{\"type\":\"LineString\",\"coordinates\":[";
    for (std::size_t i = 0; i < geo.size(); ++i) {
      os << (i ? "," : "") << "[" << num(geo[i].g.lon_deg, kDeg) << ","
         << num(geo[i].g.lat_deg, kDeg) << "]";
    }
    os << "]},\"properties\":{\"kind\":\"path\",\"name\":\"" << json_escape(opt.name)
       << "\",\"t_start_us\":" << track.rows.front().t_us
       << ",\"t_end_us\":" << track.rows.back().t_us;
    if (row_time(track, track.rows.front(), opt, tbuf, sizeof tbuf)) {
      os << ",\"time_start\":\"" << tbuf << "\"";
      row_time(track, track.rows.back(), opt, tbuf, sizeof tbuf);
      os << ",\"time_end\":\"" << tbuf << "\"";
    }
    os << ",\"steps\":" << track.rows.back().steps << ",\"origin\":{\"lat_deg\":"
       << num(frame.origin().lat_deg, 9) << ",\"lon_deg\":" << num(frame.origin().lon_deg, 9)
       << ",\"alt_m\":" << num(frame.origin().alt_m, 3) << "}}}";
    first = false;
  }
  for (std::size_t i = 0; i < geo.size(); ++i) {
    const TrackRow& r = track.rows[i];
    os << (first ? "" : ",\n") << "{\"type\":\"Feature\",\"geometry\":{\"type\":\"Point\","
       << "\"coordinates\":[" << num(geo[i].g.lon_deg, kDeg) << "," << num(geo[i].g.lat_deg, kDeg)
       << "]},\"properties\":{\"kind\":\"row\",\"t_us\":" << r.t_us;
    first = false;
    if (row_time(track, r, opt, tbuf, sizeof tbuf)) os << ",\"time\":\"" << tbuf << "\"";
    os << ",\"x_m\":" << num(r.x, 3) << ",\"y_m\":" << num(r.y, 3)
       << ",\"alt_m\":" << num(geo[i].g.alt_m, 3) << ",\"heading_deg\":" << num(r.heading_deg, 2)
       << ",\"course_deg\":" << num(compass_course_deg(r.heading_deg), 2) << ",\"sigma_m\":"
       << (std::isfinite(geo[i].sigma) ? num(geo[i].sigma, 3) : std::string("null"));
    os << ",\"activity\":";
    if (r.activity == Activity::kUnknown) os << "null";
    else os << "\"" << to_string(r.activity) << "\"";
    os << ",\"steps\":" << r.steps << ",\"event\":";
    if (r.event == TrackEvent::kNone) os << "null";
    else os << "\"" << to_string(r.event) << "\"";
    os << "}}";
  }
  os << "\n]}\n";
}

void write_gpx(std::ostream& os, const Track& track, const EnuFrame& frame,
               const MapExportOptions& opt) {
  char tbuf[40];
  os << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
     << "<gpx version=\"1.1\" creator=\"HIPS\" xmlns=\"http://www.topografix.com/GPX/1/1\" "
     << "xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\" "
     << "xsi:schemaLocation=\"http://www.topografix.com/GPX/1/1 "
        "http://www.topografix.com/GPX/1/1/gpx.xsd\" "
     << "xmlns:hips=\"urn:hips:track:1\">\n";
  os << " <metadata><name>" << xml_escape(opt.name) << "</name>";
  if (!track.rows.empty() && row_time(track, track.rows.front(), opt, tbuf, sizeof tbuf)) {
    os << "<time>" << tbuf << "</time>";
  }
  os << "</metadata>\n <trk><name>" << xml_escape(opt.name) << "</name><trkseg>\n";
  for (const TrackRow& r : track.rows) {
    const RowGeo g = locate(r, frame);
    // Element order is fixed by the GPX 1.1 schema (wptType): ele, time, ..., type, extensions.
    os << "  <trkpt lat=\"" << num(g.g.lat_deg, kDeg) << "\" lon=\"" << num(g.g.lon_deg, kDeg)
       << "\"><ele>" << num(g.g.alt_m, 3) << "</ele>";
    if (row_time(track, r, opt, tbuf, sizeof tbuf)) os << "<time>" << tbuf << "</time>";
    if (r.event != TrackEvent::kNone) os << "<type>" << to_string(r.event) << "</type>";
    os << "<extensions><hips:t_us>" << r.t_us << "</hips:t_us><hips:heading_deg>"
       << num(r.heading_deg, 2) << "</hips:heading_deg>";
    if (std::isfinite(g.sigma)) os << "<hips:sigma_m>" << num(g.sigma, 3) << "</hips:sigma_m>";
    os << "<hips:steps>" << r.steps << "</hips:steps>";
    if (r.activity != Activity::kUnknown) {
      os << "<hips:activity>" << to_string(r.activity) << "</hips:activity>";
    }
    os << "</extensions></trkpt>\n";
  }
  os << " </trkseg></trk>\n</gpx>\n";
}

void write_geo_csv(std::ostream& os, const Track& track, const EnuFrame& frame,
                   const MapExportOptions& opt) {
  char tbuf[40];
  os << "lat_deg,lon_deg,alt_m,t_us,time_utc,x,y,heading_deg,course_deg,sigma_m,activity,steps,"
        "event\n";
  for (const TrackRow& r : track.rows) {
    const RowGeo g = locate(r, frame);
    os << num(g.g.lat_deg, kDeg) << "," << num(g.g.lon_deg, kDeg) << "," << num(g.g.alt_m, 3)
       << "," << r.t_us << ",";
    if (row_time(track, r, opt, tbuf, sizeof tbuf)) os << tbuf;
    os << "," << num(r.x, 3) << "," << num(r.y, 3) << "," << num(r.heading_deg, 2) << ","
       << num(compass_course_deg(r.heading_deg), 2) << ","
       << (std::isfinite(g.sigma) ? num(g.sigma, 3) : std::string()) << ","
       << to_string(r.activity) << "," << r.steps << "," << to_string(r.event) << "\n";
  }
}

void write_map(MapFormat f, std::ostream& os, const Track& track, const EnuFrame& frame,
               const MapExportOptions& opt) {
  switch (f) {
    case MapFormat::kGeoJson: write_geojson(os, track, frame, opt); break;
    case MapFormat::kGpx: write_gpx(os, track, frame, opt); break;
    case MapFormat::kCsv: write_geo_csv(os, track, frame, opt); break;
  }
}

}  // namespace hips::exports
