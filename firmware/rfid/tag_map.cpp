#include "firmware/rfid/tag_map.hpp"

#include "base/parse.hpp"

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

namespace hips::rfid {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string lower(std::string_view s) {
  std::string o(s);
  for (char& c : o) {
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  }
  return o;
}

using base::parse_double;
using base::trim;

// Splits a CSV line into at most N fields; returns the number of fields found (which may exceed
// N; the extra ones are not stored).
template <std::size_t N>
std::size_t split(std::string_view line, std::array<std::string_view, N>& f) {
  return base::for_each_field(line, [&f](std::size_t i, std::string_view cell) {
    if (i < N) f[i] = cell;
  });
}

enum Col { kEpc, kX, kY, kZ, kLat, kLon, kAlt, kFacing, kRange, kAccuracy, kNumCols };
constexpr std::array<const char*, kNumCols> kColNames = {
    "epc", "x", "y", "z", "lat_deg", "lon_deg", "alt_m", "facing_deg", "range_m", "accuracy_m"};

constexpr std::size_t kMaxFileBytes = std::size_t{256} << 20;  // ~4 M tags
constexpr std::size_t kMaxLineChars = 4096;
constexpr std::size_t kQuoteChars = 40;
constexpr double kMaxHorizontalM = 100e3;  // a building-sized frame, with its campus
constexpr double kMaxVerticalM = 1e3;
constexpr double kMaxSigmaM = 10e3;
constexpr std::string_view kBom = "\xEF\xBB\xBF";

/// A field as quoted in a message: at most kQuoteChars characters.
std::string quote(std::string_view s) {
  if (s.size() <= kQuoteChars) return "'" + std::string(s) + "'";
  return "'" + std::string(s.substr(0, kQuoteChars)) + "...' (" + std::to_string(s.size()) +
         " characters)";
}

std::string where(std::string_view name, int line, std::string_view field) {
  std::ostringstream o;
  o << name << ':' << line;
  if (!field.empty()) o << ':' << field;
  return o.str();
}

}  // namespace

int TagMap::index_of(const Epc& epc) const {
  const auto it = std::lower_bound(tags_.begin(), tags_.end(), epc,
                                   [](const Tag& t, const Epc& e) { return t.epc.compare(e) < 0; });
  if (it == tags_.end() || it->epc != epc) return -1;
  return static_cast<int>(it - tags_.begin());
}

namespace {

/// Where the packed EPCs of all tags first differ (bytes, padding included), at most where a
/// key of 8 bytes still fits. A site's tags share a long prefix (the maker's header and a
/// series): a key from byte 0 would be the same for all of them.
std::size_t common_prefix_bytes(const std::vector<Tag>& tags) {
  constexpr std::size_t kMax = sizeof(PackedEpc::bytes) - 8;
  std::size_t n = tags.empty() ? 0 : kMax;
  for (std::size_t i = 1; i < tags.size() && n > 0; ++i) {
    const auto& a = tags[0].epc.bytes;
    const auto& b = tags[i].epc.bytes;
    std::size_t k = 0;
    while (k < n && a[k] == b[k]) ++k;
    n = k;
  }
  return n;
}

/// 8 bytes of a packed EPC from byte `from` as a number. With every EPC equal before `from`
/// (padding '0's included), where two keys differ they order as the EPCs do; equal keys need
/// the whole EPC.
uint64_t epc_key(const PackedEpc& e, std::size_t from) {
  uint64_t k = 0;
  for (std::size_t i = from; i < from + 8; ++i) k = (k << 8) | e.bytes[i];
  return k;
}

struct SortKey {
  uint64_t key;
  uint32_t index;  ///< into the tags in their original order
};

}  // namespace

bool TagMap::assign(std::vector<Tag> tags, std::string* err) {
  // Sorted through 16-byte keys from where the EPCs first differ (the tags stay where they
  // are), then permuted in place along the cycles of that order: each tag is moved once, no
  // second array of tags.
  std::vector<SortKey> order(tags.size());
  const std::size_t key_from = common_prefix_bytes(tags);
  for (std::size_t i = 0; i < tags.size(); ++i)
    order[i] = SortKey{epc_key(tags[i].epc, key_from), static_cast<uint32_t>(i)};
  std::sort(order.begin(), order.end(), [&](const SortKey& a, const SortKey& b) {
    if (a.key != b.key) return a.key < b.key;
    const int c = tags[a.index].epc.compare(tags[b.index].epc);
    return c < 0 || (c == 0 && a.index < b.index);
  });
  for (std::size_t start = 0; start < order.size(); ++start) {
    if (order[start].index == start) continue;
    Tag held = std::move(tags[start]);
    std::size_t k = start;
    while (order[k].index != start) {
      const std::size_t from = order[k].index;
      tags[k] = std::move(tags[from]);
      order[k].index = static_cast<uint32_t>(k);
      k = from;
    }
    tags[k] = std::move(held);
    order[k].index = static_cast<uint32_t>(k);
  }
  // Equal EPCs are now neighbours, the one from the earlier row first.
  for (std::size_t i = 1; i < tags.size(); ++i) {
    if (tags[i].epc != tags[i - 1].epc) continue;
    if (err) {
      std::ostringstream o;
      o << tags[i].line << ":epc: duplicate EPC " << tags[i].epc.unpacked().view()
        << " (first at line " << tags[i - 1].line << ")";
      *err = o.str();
    }
    return false;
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

namespace {

/// tags.csv read line by line (from a text in memory or a file): the tags go straight into
/// one vector reserved for the file's line count.
class MapParser {
 public:
  MapParser(std::string_view name, std::vector<std::string>* warnings, std::size_t max_rows)
      : name_(name), warnings_(warnings) {
    col_.fill(-1);
    tags_.reserve(max_rows);
  }
  /// One line without its '\n'; false (reason in *err) when the map cannot be read.
  bool line(std::string_view raw, std::string* err);
  /// A line longer than kMaxLineChars (not given to line()).
  bool overlong_line(std::string* err);
  bool finish(TagMap& out, std::string* err);

 private:
  bool fail(std::string* err, const std::string& msg) {
    if (err) *err = msg;
    return false;
  }
  void reject(std::string_view field, const std::string& what);
  bool origin_line(std::string_view body, std::string* err);
  bool header_line(std::string_view line, std::string* err);
  using Fields = std::array<std::string_view, 64>;
  void data_row(std::string_view line);
  std::string_view field(const Fields& f, std::size_t n, int k) const;
  bool read_position(const Fields& f, std::size_t n, Tag& t);
  bool read_lobe(const Fields& f, std::size_t n, Tag& t);
  bool number(const Fields& f, std::size_t n, int k, bool required, double dflt, double& v);
  bool in_frame(const Vec3& p, const char* x_field, const char* y_field, const char* z_field);

  std::string_view name_;
  std::vector<std::string>* warnings_;
  std::array<int, kNumCols> col_;
  std::size_t n_header_ = 0;
  bool have_header_ = false, geodetic_ = false, have_origin_ = false;
  base::Geodetic origin_{};
  int origin_line_ = 0;
  int line_no_ = 0;
  int rejected_ = 0;
  std::string first_reject_;
  // In the geodetic form pos holds (lat_deg, lon_deg, alt_m) until the origin is known:
  // `# origin:` may come anywhere in the file.
  std::vector<Tag> tags_;
};

void MapParser::reject(std::string_view field, const std::string& what) {
  const std::string msg = where(name_, line_no_, field) + ": " + what + " (row skipped)";
  if (rejected_ == 0) first_reject_ = msg;
  ++rejected_;
  if (warnings_) warnings_->push_back(msg);
}

bool MapParser::overlong_line(std::string* err) {
  ++line_no_;
  const std::string what = "line longer than " + std::to_string(kMaxLineChars) + " characters";
  if (!have_header_) return fail(err, where(name_, line_no_, "") + ": " + what + ", not a tag map");
  reject("", what);
  return true;
}

bool MapParser::line(std::string_view raw, std::string* err) {
  ++line_no_;
  if (line_no_ == 1 && raw.substr(0, kBom.size()) == kBom) raw.remove_prefix(kBom.size());
  const std::string_view line = trim(raw);
  if (line.empty()) return true;
  if (line.front() == '#') {
    const std::string_view body = trim(line.substr(1));
    if (lower(body.substr(0, 7)) == "origin:") return origin_line(trim(body.substr(7)), err);
    return true;
  }
  if (!have_header_) return header_line(line, err);
  data_row(line);
  return true;
}

bool MapParser::origin_line(std::string_view body, std::string* err) {
  std::array<std::string_view, 4> f;
  const std::size_t n = split(body, f);
  double lat = 0.0, lon = 0.0, alt = 0.0;
  if (n < 2 || n > 3 || !parse_double(f[0], lat) || !parse_double(f[1], lon) ||
      (n == 3 && !f[2].empty() && !parse_double(f[2], alt))) {
    return fail(err, where(name_, line_no_, "origin") +
                         ": expected '# origin: <lat_deg>,<lon_deg>[,<alt_m>]', got " +
                         quote(body));
  }
  if (lat < -90.0 || lat > 90.0 || lon < -180.0 || lon > 360.0)
    return fail(err, where(name_, line_no_, "origin") + ": latitude or longitude out of range");
  if (std::abs(alt) > 10e3)
    return fail(err, where(name_, line_no_, "origin") + ": altitude beyond 10 km");
  if (have_origin_) {
    return fail(err, where(name_, line_no_, "origin") + ": second origin (first at line " +
                         std::to_string(origin_line_) + ")");
  }
  origin_ = base::Geodetic{lat, lon, alt};
  have_origin_ = true;
  origin_line_ = line_no_;
  return true;
}

bool MapParser::header_line(std::string_view line, std::string* err) {
  std::array<std::string_view, 64> f;
  n_header_ = split(line, f);
  if (n_header_ > f.size())
    return fail(err, where(name_, line_no_, "") + ": header has more than 64 columns");
  for (std::size_t i = 0; i < n_header_; ++i) {
    const std::string c = lower(f[i]);
    for (int k = 0; k < kNumCols; ++k) {
      if (c != kColNames[static_cast<std::size_t>(k)]) continue;
      if (col_[static_cast<std::size_t>(k)] >= 0)
        return fail(err, where(name_, line_no_, c) + ": column named twice in the header");
      col_[static_cast<std::size_t>(k)] = static_cast<int>(i);
    }
    // Columns we do not know (a name or note) are ignored: the map may carry more.
  }
  const bool xy = col_[kX] >= 0 || col_[kY] >= 0;
  const bool ll = col_[kLat] >= 0 || col_[kLon] >= 0;
  if (col_[kEpc] < 0) return fail(err, where(name_, line_no_, "epc") + ": required column missing");
  if (col_[kRange] < 0)
    return fail(err, where(name_, line_no_, "range_m") + ": required column missing");
  if (xy && ll) {
    return fail(err, where(name_, line_no_, "") +
                         ": header has both x,y and lat_deg,lon_deg; use one form");
  }
  if (!xy && !ll)
    return fail(err, where(name_, line_no_, "") + ": header needs x,y or lat_deg,lon_deg columns");
  if (xy && (col_[kX] < 0 || col_[kY] < 0)) {
    return fail(err,
                where(name_, line_no_, col_[kX] < 0 ? "x" : "y") + ": required column missing");
  }
  if (ll && (col_[kLat] < 0 || col_[kLon] < 0)) {
    return fail(err, where(name_, line_no_, col_[kLat] < 0 ? "lat_deg" : "lon_deg") +
                         ": required column missing");
  }
  geodetic_ = ll;
  have_header_ = true;
  return true;
}

bool MapParser::number(const Fields& f, std::size_t n, int k, bool required, double dflt,
                       double& v) {
  const std::string_view s = field(f, n, k);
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
    reject(fname, quote(s) + " is not a finite number");
    return false;
  }
  return true;
}

bool MapParser::in_frame(const Vec3& p, const char* x_field, const char* y_field,
                         const char* z_field) {
  if (std::abs(p.x()) > kMaxHorizontalM || std::abs(p.y()) > kMaxHorizontalM) {
    reject(std::abs(p.x()) > kMaxHorizontalM ? x_field : y_field,
           "more than 100 km from the origin");
    return false;
  }
  if (std::abs(p.z()) > kMaxVerticalM) {
    reject(z_field, "more than 1 km above or below the origin");
    return false;
  }
  return true;
}

std::string_view MapParser::field(const Fields& f, std::size_t n, int k) const {
  const int c = col_[static_cast<std::size_t>(k)];
  // Fewer fields than the header: the missing trailing ones are empty.
  return c < 0 || static_cast<std::size_t>(c) >= n ? std::string_view()
                                                   : f[static_cast<std::size_t>(c)];
}

void MapParser::data_row(std::string_view line) {
  Fields f;
  const std::size_t n = split(line, f);
  if (n > n_header_) {
    reject("", "expected " + std::to_string(n_header_) + " fields, found " + std::to_string(n));
    return;
  }
  Tag t;
  t.line = line_no_;
  const std::string_view epc = field(f, n, kEpc);
  if (epc.empty()) return reject("epc", "empty");
  if (!t.epc.assign(epc)) return reject("epc", quote(epc) + " is not 1 to 124 hex digits");
  if (read_position(f, n, t) && read_lobe(f, n, t)) tags_.push_back(t);
}

// x,y,z in the map frame, or lat_deg,lon_deg,alt_m (converted once the origin is known).
bool MapParser::read_position(const Fields& f, std::size_t n, Tag& t) {
  double a = 0.0, b = 0.0, c = 0.0;
  bool ok = true;
  if (geodetic_) {
    ok = number(f, n, kLat, true, 0.0, a) && number(f, n, kLon, true, 0.0, b) &&
         number(f, n, kAlt, false, kNaN, c);
    if (ok && (a < -90.0 || a > 90.0)) {
      reject("lat_deg", "outside [-90, 90]");
      ok = false;
    }
    if (ok && (b < -180.0 || b > 360.0)) {
      reject("lon_deg", "outside [-180, 360]");
      ok = false;
    }
  } else {
    ok = number(f, n, kX, true, 0.0, a) && number(f, n, kY, true, 0.0, b) &&
         number(f, n, kZ, false, 0.0, c) && in_frame(Vec3(a, b, c), "x", "y", "z");
  }
  t.pos = Vec3(a, b, c);
  return ok;
}

// facing_deg (empty: omnidirectional), range_m and accuracy_m (empty: the default r/2).
bool MapParser::read_lobe(const Fields& f, std::size_t n, Tag& t) {
  double facing = kNaN, accuracy = 0.0;
  if (!number(f, n, kFacing, false, kNaN, facing) || !number(f, n, kRange, true, 0.0, t.range_m))
    return false;
  if (!(t.range_m > 0.0 && t.range_m <= kMaxSigmaM)) {
    reject("range_m", t.range_m > 0.0 ? "beyond 10 km" : "must be > 0");
    return false;
  }
  if (!number(f, n, kAccuracy, false, 0.0, accuracy)) return false;
  const bool has_acc = !field(f, n, kAccuracy).empty();
  if (has_acc && !(accuracy > 0.0 && accuracy <= kMaxSigmaM)) {
    reject("accuracy_m",
           accuracy > 0.0 ? "beyond 10 km" : "must be > 0 (leave it empty for the default r/2)");
    return false;
  }
  t.omni = std::isnan(facing);
  t.facing_rad = t.omni ? 0.0 : wrap_pi(facing * kDegToRad);
  t.accuracy_m = accuracy;
  return true;
}

bool MapParser::finish(TagMap& out, std::string* err) {
  if (!have_header_)
    return fail(err, std::string(name_) + ": no header row (need at least epc,x,y,range_m)");
  if (geodetic_ && !have_origin_) {
    return fail(err, std::string(name_) +
                         ": lat_deg,lon_deg columns need a '# origin: <lat_deg>,<lon_deg>,<alt_m>' "
                         "line");
  }
  std::size_t kept = 0;
  for (std::size_t i = 0; i < tags_.size(); ++i) {
    Tag& t = tags_[i];
    if (geodetic_) {
      // An empty alt_m means "at the origin's height" (horizontal use only needs lat, lon).
      const base::Geodetic g{t.pos.x(), t.pos.y(),
                             std::isnan(t.pos.z()) ? origin_.alt_m : t.pos.z()};
      t.pos = base::geodetic_to_enu(g, origin_);
      line_no_ = t.line;
      if (!in_frame(t.pos, "lon_deg", "lat_deg", "alt_m")) continue;
    }
    finish_tag(t);
    if (kept != i) tags_[kept] = std::move(t);
    ++kept;
  }
  tags_.resize(kept);
  if (tags_.empty()) {
    std::string msg = std::string(name_) + ": no valid tag";
    if (rejected_ > 0)
      msg += " (" + std::to_string(rejected_) + " rows rejected; first: " + first_reject_ + ")";
    return fail(err, msg);
  }
  TagMap m;
  std::string dup;
  // A repeated EPC makes the map ambiguous: we cannot tell which row is right, so the whole
  // map is refused rather than trusting either.
  if (!m.assign(std::move(tags_), &dup)) return fail(err, std::string(name_) + ":" + dup);
  if (have_origin_) m.set_origin(origin_);
  out = std::move(m);
  return true;
}

/// Feeds the lines of `text` to the parser (the last may lack its '\n').
bool parse_lines(std::string_view text, MapParser& p, std::string* err) {
  std::size_t pos = 0;
  while (pos < text.size()) {
    std::size_t nl = text.find('\n', pos);
    if (nl == std::string_view::npos) nl = text.size();
    const bool ok =
        nl - pos > kMaxLineChars ? p.overlong_line(err) : p.line(text.substr(pos, nl - pos), err);
    if (!ok) return false;
    pos = nl + 1;
  }
  return true;
}

std::size_t count_lines(std::string_view text) {
  return static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n')) + 1;
}

}  // namespace

bool parse_tag_map(std::string_view text, std::string_view name, TagMap& out, std::string* err,
                   std::vector<std::string>* warnings) {
  MapParser p(name, warnings, count_lines(text));
  return parse_lines(text, p, err) && p.finish(out, err);
}

namespace {

/// Opens a regular file of at most kMaxFileBytes without blocking (a FIFO would wait for a
/// writer); -1 with the reason in *err otherwise.
int open_bounded(const std::string& path, std::size_t* size, std::string* err) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    if (err) *err = path + ": cannot open: " + std::strerror(errno);
    return -1;
  }
  struct stat st {};
  std::string why;
  if (::fstat(fd, &st) != 0) {
    why = std::string("cannot stat: ") + std::strerror(errno);
  } else if (!S_ISREG(st.st_mode)) {
    why = "not a regular file (a tag map is a file, not a device or a pipe)";
  } else if (static_cast<std::size_t>(st.st_size) > kMaxFileBytes) {
    why = "larger than the " + std::to_string(kMaxFileBytes >> 20) + " MiB a tag map may have";
  }
  if (!why.empty()) {
    ::close(fd);
    if (err) *err = path + ": " + why;
    return -1;
  }
  *size = static_cast<std::size_t>(st.st_size);
  return fd;
}

/// Reads the file in chunks, handing each complete line to `on_line(view)` or, past
/// kMaxLineChars, to `on_long()`; false on a read error or when a handler says stop.
template <typename OnLine, typename OnLong>
bool for_each_line(int fd, const std::string& path, std::string* err, OnLine on_line,
                   OnLong on_long) {
  std::vector<char> buf(kMaxLineChars + 64 * 1024);
  std::size_t have = 0;
  bool skipping = false;  // inside an overlong line
  while (true) {
    ssize_t got;
    do {
      got = ::read(fd, buf.data() + have, buf.size() - have);
    } while (got < 0 && errno == EINTR);
    if (got < 0) {
      if (err) *err = path + ": read error: " + std::strerror(errno);
      return false;
    }
    const bool eof = got == 0;
    have += static_cast<std::size_t>(got);
    std::size_t pos = 0;
    while (pos < have) {
      const char* nl = static_cast<const char*>(std::memchr(buf.data() + pos, '\n', have - pos));
      if (!nl && !eof) break;
      const std::size_t end = nl ? static_cast<std::size_t>(nl - buf.data()) : have;
      if (!skipping &&
          !(end - pos > kMaxLineChars ? on_long()
                                      : on_line(std::string_view(buf.data() + pos, end - pos))))
        return false;
      skipping = false;
      pos = end + 1;
    }
    if (pos > have) pos = have;
    std::memmove(buf.data(), buf.data() + pos, have - pos);
    have -= pos;
    if (eof) return true;
    if (have > kMaxLineChars) {
      if (!skipping && !on_long()) return false;
      skipping = true;
      have = 0;
    }
  }
}

}  // namespace

bool load_tag_map(const std::string& path, TagMap& out, std::string* err,
                  std::vector<std::string>* warnings) {
  std::size_t size = 0;
  const int fd = open_bounded(path, &size, err);
  if (fd < 0) return false;
  // First pass: the line count, so that the tags' vector is reserved once.
  std::size_t lines = 1;
  bool ok = for_each_line(
      fd, path, err,
      [&](std::string_view) {
        ++lines;
        return true;
      },
      [&] {
        ++lines;
        return true;
      });
  if (ok && ::lseek(fd, 0, SEEK_SET) != 0) {
    if (err) *err = path + ": cannot rewind: " + std::strerror(errno);
    ok = false;
  }
  MapParser p(path, warnings, lines);
  ok = ok && for_each_line(
                 fd, path, err, [&](std::string_view l) { return p.line(l, err); },
                 [&] { return p.overlong_line(err); });
  ::close(fd);
  return ok && p.finish(out, err);
}

}  // namespace hips::rfid
