#include "firmware/rfid/tag_map.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>
#include <system_error>

namespace hips::rfid {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

bool epc_less(const Epc& a, const Epc& b) { return a.view() < b.view(); }

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) {
    s.remove_suffix(1);
  }
  return s;
}

std::string lower(std::string_view s) {
  std::string o(s);
  for (char& c : o) {
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  }
  return o;
}

// Locale-independent, whole-field number parse. Returns false on junk, NaN or infinity.
bool parse_double(std::string_view s, double& v) {
  s = trim(s);
  if (s.empty()) return false;
  if (s.front() == '+') s.remove_prefix(1);
  const char* b = s.data();
  const char* e = s.data() + s.size();
  const auto res = std::from_chars(b, e, v);
  return res.ec == std::errc() && res.ptr == e && std::isfinite(v);
}

// Splits a CSV line on commas (no quoting: the format has none) into at most N fields.
// Returns the number of fields found (which may exceed N; the extra ones are not stored).
template <std::size_t N>
std::size_t split(std::string_view line, std::array<std::string_view, N>& f) {
  std::size_t n = 0;
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = line.find(',', start);
    const std::size_t len =
        comma == std::string_view::npos ? std::string_view::npos : comma - start;
    const std::string_view cell = line.substr(start, len);
    if (n < N) f[n] = trim(cell);
    ++n;
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return n;
}

enum Col { kEpc, kX, kY, kZ, kLat, kLon, kAlt, kFacing, kRange, kAccuracy, kNumCols };
constexpr std::array<const char*, kNumCols> kColNames = {
    "epc", "x", "y", "z", "lat_deg", "lon_deg", "alt_m", "facing_deg", "range_m", "accuracy_m"};

std::string where(std::string_view name, int line, std::string_view field) {
  std::ostringstream o;
  o << name << ':' << line;
  if (!field.empty()) o << ':' << field;
  return o.str();
}

}  // namespace

int TagMap::index_of(const Epc& epc) const {
  const auto it = std::lower_bound(tags_.begin(), tags_.end(), epc,
                                   [](const Tag& t, const Epc& e) { return epc_less(t.epc, e); });
  if (it == tags_.end() || it->epc != epc) return -1;
  return static_cast<int>(it - tags_.begin());
}

bool TagMap::assign(std::vector<Tag> tags, std::string* err) {
  std::stable_sort(tags.begin(), tags.end(),
                   [](const Tag& a, const Tag& b) { return epc_less(a.epc, b.epc); });
  for (std::size_t i = 1; i < tags.size(); ++i) {
    if (tags[i].epc == tags[i - 1].epc) {
      if (err) {
        std::ostringstream o;
        o << tags[i].line << ":epc: duplicate EPC " << tags[i].epc.view()
          << " (first at line " << tags[i - 1].line << ")";
        *err = o.str();
      }
      return false;
    }
  }
  tags_ = std::move(tags);
  return true;
}

void finish_tag(Tag& t) {
  if (!(t.accuracy_m > 0.0)) t.accuracy_m = 0.5 * t.range_m;
  const Vec2 at = t.pos.head<2>();
  if (t.omni) {
    t.facing_rad = 0.0;
    t.lobe_centre = at;
    t.lobe_radius_m = t.range_m;
  } else {
    t.lobe_centre = at + 0.5 * t.range_m * Vec2(std::cos(t.facing_rad), std::sin(t.facing_rad));
    t.lobe_radius_m = 0.5 * t.range_m;
  }
}

Tag make_tag(std::string_view epc_hex, double x, double y, double facing_deg, double range_m,
             double accuracy_m) {
  Tag t;
  t.epc.assign(epc_hex);
  t.pos = Vec3(x, y, 0.0);
  t.omni = std::isnan(facing_deg);
  t.facing_rad = t.omni ? 0.0 : wrap_pi(facing_deg * kDegToRad);
  t.range_m = range_m;
  t.accuracy_m = accuracy_m;
  finish_tag(t);
  return t;
}

bool parse_tag_map(std::string_view text, std::string_view name, TagMap& out, std::string* err,
                   std::vector<std::string>* warnings) {
  auto fail = [&](const std::string& msg) {
    if (err) *err = msg;
    return false;
  };
  auto warn = [&](const std::string& msg) {
    if (warnings) warnings->push_back(msg);
  };

  std::array<int, kNumCols> col;
  col.fill(-1);
  std::size_t n_header = 0;
  bool have_header = false;
  bool geodetic = false;
  bool have_origin = false;
  Geodetic origin{};
  int origin_line = 0;

  // Rows are kept in their file form until the end: `# origin:` may appear anywhere before or
  // after the header, and the geodetic conversion needs it.
  struct Row {
    Tag tag;
    Geodetic g;
  };
  std::vector<Row> rows;
  int rejected = 0;
  std::string first_reject;

  int line_no = 0;
  std::size_t pos = 0;
  while (pos < text.size()) {
    std::size_t nl = text.find('\n', pos);
    if (nl == std::string_view::npos) nl = text.size();
    const std::string_view line = trim(text.substr(pos, nl - pos));
    pos = nl + 1;
    ++line_no;
    if (line.empty()) continue;
    if (line.front() == '#') {
      std::string_view body = trim(line.substr(1));
      if (lower(body.substr(0, 7)) == "origin:") {
        body = trim(body.substr(7));
        std::array<std::string_view, 4> f;
        const std::size_t n = split(body, f);
        double lat = 0.0, lon = 0.0, alt = 0.0;
        if (n < 2 || n > 3 || !parse_double(f[0], lat) || !parse_double(f[1], lon) ||
            (n == 3 && !f[2].empty() && !parse_double(f[2], alt))) {
          return fail(where(name, line_no, "origin") +
                      ": expected '# origin: <lat_deg>,<lon_deg>[,<alt_m>]', got '" +
                      std::string(body) + "'");
        }
        if (lat < -90.0 || lat > 90.0 || lon < -180.0 || lon > 360.0) {
          return fail(where(name, line_no, "origin") + ": latitude or longitude out of range");
        }
        if (have_origin) {
          return fail(where(name, line_no, "origin") + ": second origin (first at line " +
                      std::to_string(origin_line) + ")");
        }
        origin = Geodetic{lat, lon, alt};
        have_origin = true;
        origin_line = line_no;
      }
      continue;
    }

    if (!have_header) {
      std::array<std::string_view, 64> f;
      n_header = split(line, f);
      if (n_header > f.size()) {
        return fail(where(name, line_no, "") + ": header has more than 64 columns");
      }
      for (std::size_t i = 0; i < n_header; ++i) {
        const std::string c = lower(f[i]);
        for (int k = 0; k < kNumCols; ++k) {
          if (c == kColNames[static_cast<std::size_t>(k)]) {
            if (col[static_cast<std::size_t>(k)] >= 0) {
              return fail(where(name, line_no, c) + ": column named twice in the header");
            }
            col[static_cast<std::size_t>(k)] = static_cast<int>(i);
          }
        }
        // Columns we do not know (a name or note) are ignored: the map may carry more.
      }
      const bool xy = col[kX] >= 0 || col[kY] >= 0;
      const bool ll = col[kLat] >= 0 || col[kLon] >= 0;
      if (col[kEpc] < 0) return fail(where(name, line_no, "epc") + ": required column missing");
      if (col[kRange] < 0) {
        return fail(where(name, line_no, "range_m") + ": required column missing");
      }
      if (xy && ll) {
        return fail(where(name, line_no, "") +
                    ": header has both x,y and lat_deg,lon_deg; use one form");
      }
      if (!xy && !ll) {
        return fail(where(name, line_no, "") + ": header needs x,y or lat_deg,lon_deg columns");
      }
      if (xy && (col[kX] < 0 || col[kY] < 0)) {
        return fail(where(name, line_no, col[kX] < 0 ? "x" : "y") + ": required column missing");
      }
      if (ll && (col[kLat] < 0 || col[kLon] < 0)) {
        return fail(where(name, line_no, col[kLat] < 0 ? "lat_deg" : "lon_deg") +
                    ": required column missing");
      }
      geodetic = ll;
      have_header = true;
      continue;
    }

    // A data row.
    std::array<std::string_view, 64> f;
    const std::size_t n = split(line, f);
    auto reject = [&](std::string_view field, const std::string& what) {
      const std::string msg = where(name, line_no, field) + ": " + what + " (row skipped)";
      if (rejected == 0) first_reject = msg;
      ++rejected;
      warn(msg);
    };
    if (n > n_header) {
      reject("", "expected " + std::to_string(n_header) + " fields, found " + std::to_string(n));
      continue;
    }
    // Fewer fields than the header: the missing trailing ones are empty.
    auto cell = [&](int k) -> std::string_view {
      const int c = col[static_cast<std::size_t>(k)];
      if (c < 0 || static_cast<std::size_t>(c) >= n) return {};
      return f[static_cast<std::size_t>(c)];
    };
    auto number = [&](int k, bool required, double dflt, double& v) -> bool {
      const std::string_view s = cell(k);
      const char* fname = kColNames[static_cast<std::size_t>(k)];
      if (s.empty()) {
        if (required) {
          reject(fname, "empty, a number is required");
          return false;
        }
        v = dflt;
        return true;
      }
      if (!parse_double(s, v)) {
        reject(fname, "'" + std::string(s) + "' is not a finite number");
        return false;
      }
      return true;
    };

    Row row;
    Tag& t = row.tag;
    t.line = line_no;
    const std::string_view epc = cell(kEpc);
    if (epc.empty()) {
      reject("epc", "empty");
      continue;
    }
    if (!t.epc.assign(epc)) {
      reject("epc", "'" + std::string(epc) + "' is not 1 to 124 hex digits");
      continue;
    }
    bool ok = true;
    double facing = kNaN;
    double accuracy = 0.0;
    if (geodetic) {
      ok = ok && number(kLat, true, 0.0, row.g.lat_deg);
      ok = ok && number(kLon, true, 0.0, row.g.lon_deg);
      ok = ok && number(kAlt, false, kNaN, row.g.alt_m);
      if (ok && (row.g.lat_deg < -90.0 || row.g.lat_deg > 90.0)) {
        reject("lat_deg", "outside [-90, 90]");
        ok = false;
      }
      if (ok && (row.g.lon_deg < -180.0 || row.g.lon_deg > 360.0)) {
        reject("lon_deg", "outside [-180, 360]");
        ok = false;
      }
    } else {
      double x = 0.0, y = 0.0, z = 0.0;
      ok = ok && number(kX, true, 0.0, x);
      ok = ok && number(kY, true, 0.0, y);
      ok = ok && number(kZ, false, 0.0, z);
      t.pos = Vec3(x, y, z);
    }
    ok = ok && number(kFacing, false, kNaN, facing);
    ok = ok && number(kRange, true, 0.0, t.range_m);
    if (ok && !(t.range_m > 0.0)) {
      reject("range_m", "must be > 0");
      ok = false;
    }
    ok = ok && number(kAccuracy, false, 0.0, accuracy);
    if (ok && !cell(kAccuracy).empty() && !(accuracy > 0.0)) {
      reject("accuracy_m", "must be > 0 (leave it empty for the default r/2)");
      ok = false;
    }
    if (!ok) {
      continue;
    }
    t.omni = std::isnan(facing);
    t.facing_rad = t.omni ? 0.0 : wrap_pi(facing * kDegToRad);
    t.accuracy_m = accuracy;
    rows.push_back(row);
  }

  if (!have_header) {
    return fail(std::string(name) + ": no header row (need at least epc,x,y,range_m)");
  }
  if (geodetic && !have_origin) {
    return fail(std::string(name) +
                ": lat_deg,lon_deg columns need a '# origin: <lat_deg>,<lon_deg>,<alt_m>' line");
  }
  std::vector<Tag> tags;
  tags.reserve(rows.size());
  for (Row& r : rows) {
    if (geodetic) {
      // An empty alt_m means "at the origin's height" (horizontal use only needs lat, lon).
      if (std::isnan(r.g.alt_m)) r.g.alt_m = origin.alt_m;
      r.tag.pos = geodetic_to_enu(r.g, origin);
    }
    finish_tag(r.tag);
    tags.push_back(r.tag);
  }
  if (tags.empty()) {
    std::string msg = std::string(name) + ": no valid tag";
    if (rejected > 0) {
      msg += " (" + std::to_string(rejected) + " rows rejected; first: " + first_reject + ")";
    }
    return fail(msg);
  }
  TagMap m;
  std::string dup;
  if (!m.assign(std::move(tags), &dup)) {
    // A repeated EPC makes the map ambiguous: we cannot tell which row is right, so the whole
    // map is refused rather than trusting either.
    return fail(std::string(name) + ":" + dup);
  }
  if (have_origin) m.set_origin(origin);
  out = std::move(m);
  return true;
}

bool load_tag_map(const std::string& path, TagMap& out, std::string* err,
                  std::vector<std::string>* warnings) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    if (err) *err = path + ": cannot open";
    return false;
  }
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) {
    if (err) *err = path + ": read error";
    return false;
  }
  return parse_tag_map(ss.str(), path, out, err, warnings);
}

}  // namespace hips::rfid
