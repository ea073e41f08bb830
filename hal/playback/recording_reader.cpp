#include "hal/playback/recording_reader.hpp"

#include <charconv>
#include <cmath>
#include <cstring>
#include <string_view>

namespace hips::hal {
namespace {

constexpr std::size_t kLineMax = 512;  // longest legal row is ~170 characters (a 124-digit EPC)

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() &&
         (s.back() == ' ' || s.back() == '\t' || s.back() == '\r' || s.back() == '\n'))
    s.remove_suffix(1);
  return s;
}

constexpr std::size_t kBufSize = 64 * 1024;  // >> kLineMax: a refill always makes progress
constexpr int kProbeLines = 64;  // a file without its header line must show a row this early
constexpr std::string_view kBom = "\xEF\xBB\xBF";

/// m = 10 m + digit for the decimal digits from p on (none at or beyond e); returns the first
/// non-digit.
const char* accumulate_digits(const char* p, const char* e, uint64_t& m) {
  uint64_t v = m;
  for (uint64_t d; p < e && (d = static_cast<unsigned char>(*p) - uint64_t{'0'}) <= 9; ++p)
    v = v * 10 + d;
  m = v;
  return p;
}

bool parse_i64(std::string_view s, int64_t& out) {
  s = trim(s);
  if (s.empty()) return false;
  const char* b = s.data();
  const char* e = b + s.size();
  if (*b == '+') ++b;
  // Up to 18 digits cannot overflow: the common case without from_chars.
  const bool neg = b < e && *b == '-';
  const char* d = b + (neg ? 1 : 0);
  if (d < e && e - d <= 18) {
    uint64_t v = 0;
    if (accumulate_digits(d, e, v) == e) {
      out = neg ? -static_cast<int64_t>(v) : static_cast<int64_t>(v);
      return true;
    }
  }
  auto r = std::from_chars(b, e, out);
  return r.ec == std::errc() && r.ptr == e;
}

constexpr double kPow10[] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,  1e8,  1e9,  1e10, 1e11,
                             1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};

/// m = 10 m + digit for the decimal digits from p on; returns the first non-digit, which the
/// caller guarantees to exist (a delimiter after the text).
[[gnu::always_inline]] inline const char* accumulate_delimited_digits(const char* p, uint64_t& m) {
  uint64_t v = m;
  for (uint64_t d; (d = static_cast<unsigned char>(*p) - uint64_t{'0'}) <= 9; ++p) v = v * 10 + d;
  m = v;
  return p;
}

/// Reads [-]digits[.digits] at c, up to a ',' or e, with at most 15 digits: they make an
/// integer below 2^53 and the power of ten is exact, so one IEEE division is the correctly
/// rounded value, the one from_chars gives. *e must be readable and not a digit. On success c
/// is advanced past the number; false (c untouched) for anything else. Inlined into the row
/// parser (three per row: the call cost a fifth of the reader).
[[gnu::always_inline]] inline bool scan_plain_decimal(const char*& c, const char* e, double& out) {
  const char* p = c;
  const bool neg = *p == '-';
  if (neg) ++p;
  const char* const d0 = p;
  uint64_t m = 0;
  p = accumulate_delimited_digits(p, m);
  long digits = p - d0, decimals = 0;
  if (*p == '.') {
    const char* const f0 = ++p;
    p = accumulate_delimited_digits(p, m);
    decimals = p - f0;
    digits += decimals;
  }
  if (p > e || (p < e && *p != ',') || digits == 0 || digits > 15) return false;
  const double v = static_cast<double>(m) / kPow10[decimals];
  out = neg ? -v : v;
  c = p;
  return true;
}

/// A whole field holding a plain decimal (see scan_plain_decimal), without the delimiter
/// guarantee.
bool parse_plain_decimal(const char* b, const char* e, double& out) {
  char text[24];
  const auto n = static_cast<std::size_t>(e - b);
  if (n == 0 || n >= sizeof text) return false;
  std::memcpy(text, b, n);
  text[n] = '\0';
  const char* c = text;
  return scan_plain_decimal(c, text + n, out) && c == text + n;
}

bool parse_f64(std::string_view s, double& out) {
  s = trim(s);
  if (s.empty()) return false;
  const char* b = s.data();
  const char* e = b + s.size();
  if (*b == '+') ++b;
  if (parse_plain_decimal(b, e, out)) return true;
  auto r = std::from_chars(b, e, out, std::chars_format::general);
  return r.ec == std::errc() && r.ptr == e && std::isfinite(out);
}

/// The rows the unit writes (`t_us,acc|gyr|mag,d,d,d`, plain decimals, no spaces) in one pass;
/// l must be followed by its '\n'. False for anything else, which the general parser then
/// reads (and judges) field by field.
bool parse_sensor_row_fast(std::string_view l, int64_t& t_us, char& kind, Vec3& v) {
  const char* c = l.data();
  const char* const e = c + l.size();
  uint64_t t = 0;
  c = accumulate_delimited_digits(c, t);
  const long t_digits = c - l.data();
  if (t_digits == 0 || t_digits > 18 || c > e || e - c < 5 || *c != ',' || c[4] != ',')
    return false;
  const std::string_view k(c + 1, 3);
  if (k != "acc" && k != "gyr" && k != "mag") return false;
  c += 5;
  for (int i = 0; i < 3; ++i) {
    if (!scan_plain_decimal(c, e, v[i])) return false;
    if (i < 2) {
      if (c == e) return false;
      ++c;  // the ','
    }
  }
  if (c != e) return false;
  t_us = static_cast<int64_t>(t);
  kind = k[0];
  return true;
}

/// Splits a row at its commas into f; returns the number of fields, or N + 1 when the row has
/// more than N.
template <std::size_t N>
int split_fields(std::string_view line, std::string_view (&f)[N]) {
  constexpr int kMax = static_cast<int>(N);
  int n = 0;
  std::size_t start = 0;
  for (std::size_t i = 0; i <= line.size(); ++i) {
    if (i == line.size() || line[i] == ',') {
      if (n == kMax) return kMax + 1;  // too many fields
      f[n++] = line.substr(start, i - start);
      start = i + 1;
    }
  }
  return n;
}

}  // namespace

RecordingReader::RecordingReader(std::string path, std::FILE* diag, int max_reported)
    : path_(std::move(path)), diag_(diag), max_reported_(max_reported), buf_(kBufSize) {
  f_ = std::fopen(path_.c_str(), "rb");
  if (!f_) {
    error_ = path_ + ": cannot open: " + std::strerror(errno);
    return;
  }
  if (std::fseek(f_, 0, SEEK_END) == 0) file_size_ = std::ftell(f_);
  std::rewind(f_);
  refill();
  if (std::string_view(buf_.data(), end_).substr(0, kBom.size()) == kBom) pos_ = kBom.size();
  ok_ = read_header();
}

double RecordingReader::progress() const {
  if (!f_ || file_size_ <= 0) return 0.0;
  const long pos = buf_offset_ + static_cast<long>(pos_);
  return pos <= 0 ? 0.0 : static_cast<double>(pos) / static_cast<double>(file_size_);
}

bool RecordingReader::refill() {
  if (eof_ || !f_) return false;
  std::memmove(buf_.data(), buf_.data() + pos_, end_ - pos_);
  buf_offset_ += static_cast<long>(pos_);
  end_ -= pos_;
  pos_ = 0;
  const std::size_t got = std::fread(buf_.data() + end_, 1, kBufSize - end_, f_);
  end_ += got;
  if (got == 0) eof_ = true;
  return got > 0;
}

[[gnu::always_inline]] inline RecordingReader::Line RecordingReader::next_line(
    std::string_view& line) {
  while (true) {
    const char* b = buf_.data() + pos_;
    const std::size_t avail = end_ - pos_;
    const std::size_t look = avail < kLineMax + 1 ? avail : kLineMax + 1;
    if (const auto* nl = static_cast<const char*>(std::memchr(b, '\n', look))) {
      line = std::string_view(b, static_cast<std::size_t>(nl - b));
      pos_ += line.size() + 1;
      return Line::kOk;
    }
    if (avail > kLineMax) {
      // Skip the rest of the overlong row.
      while (true) {
        const char* nl =
            static_cast<const char*>(std::memchr(buf_.data() + pos_, '\n', end_ - pos_));
        if (nl) {
          pos_ = static_cast<std::size_t>(nl - buf_.data()) + 1;
          break;
        }
        pos_ = end_;
        if (!refill()) break;
      }
      return Line::kTooLong;
    }
    if (!refill()) {
      if (avail == 0) return Line::kEnd;
      line = std::string_view(buf_.data() + pos_, avail);
      pos_ = end_;
      return Line::kCutAtEnd;
    }
  }
}

RecordingReader::~RecordingReader() {
  if (f_) std::fclose(f_);
}

const std::string* RecordingReader::meta(const std::string& key) const {
  for (const auto& kv : meta_)
    if (kv.first == key) return &kv.second;
  return nullptr;
}

void RecordingReader::bad_row(long line_no, const char* why) {
  if (diag_ && reported_ < max_reported_)
    std::fprintf(diag_, "%s:%ld: %s; row skipped\n", path_.c_str(), line_no, why);
  ++reported_;
}

void RecordingReader::report_summary() const {
  if (!diag_) return;
  const long skipped = stats_.rows_bad + stats_.rows_backwards;
  if (reported_ > max_reported_)
    std::fprintf(diag_, "%s: %d further bad rows not listed\n", path_.c_str(),
                 reported_ - max_reported_);
  if (skipped > 0 || stats_.rows_unknown_kind > 0)
    std::fprintf(diag_,
                 "%s: %ld rows read, %ld skipped (%ld malformed, %ld out of time order), %ld of "
                 "unknown kind ignored\n",
                 path_.c_str(), stats_.rows_ok, skipped, stats_.rows_bad, stats_.rows_backwards,
                 stats_.rows_unknown_kind);
  if (stats_.rows_duplicate > 0 || stats_.rows_conflicting > 0 || stats_.rows_merged_late > 0)
    std::fprintf(diag_,
                 "%s: %ld exact repeats of a row dropped, %ld rows repeating a t_us with other "
                 "values dropped, %ld sample halves merged across other rows\n",
                 path_.c_str(), stats_.rows_duplicate, stats_.rows_conflicting,
                 stats_.rows_merged_late);
}

bool RecordingReader::looks_like_recording() {
  // Within the first buffer only: a column line or one well-formed row of a known kind.
  const std::size_t start = pos_;
  const long line_no = line_no_;
  const RecordingStats stats = stats_;
  const int reported = reported_;
  std::FILE* const diag = diag_;
  diag_ = nullptr;
  bool found = false;
  std::string_view l;
  Row row;
  for (int i = 0; i < kProbeLines && !found && end_ - pos_ > 0; ++i) {
    const char* nl = static_cast<const char*>(std::memchr(buf_.data() + pos_, '\n', end_ - pos_));
    const std::size_t len = nl ? static_cast<std::size_t>(nl - (buf_.data() + pos_)) : end_ - pos_;
    l = trim(std::string_view(buf_.data() + pos_, len));
    pos_ += len + (nl ? 1 : 0);
    found = l.rfind("t_us,", 0) == 0 || (len <= kLineMax && parse_fields(l, 0, row));
  }
  diag_ = diag;
  reported_ = reported;
  stats_ = stats;
  line_no_ = line_no;
  pos_ = start;
  return found;
}

bool RecordingReader::read_header() {
  // Header: "# hips-recording 1", then "# key: value" lines, then the column line.
  while (true) {
    std::string_view raw;
    const Line got = next_line(raw);
    if (got == Line::kEnd) {
      if (line_no_ > 0) return true;  // header only: no data; the caller sees zero rows
      error_ = path_ + ": empty file, not a hips recording";
      return false;
    }
    ++line_no_;
    const std::string_view l = got == Line::kTooLong ? std::string_view() : trim(raw);
    if (line_no_ == 1) {
      if (got == Line::kOk && l == "# hips-recording 1") continue;
      if (l.rfind("# hips-recording", 0) == 0) {
        error_ = path_ + ":1: unsupported recording version '" + std::string(l.substr(2, 40)) +
                 "' (this build reads version 1)";
        return false;
      }
      const std::size_t after = pos_;
      if (got != Line::kTooLong) pos_ = static_cast<std::size_t>(raw.data() - buf_.data());
      if (!looks_like_recording()) {
        error_ = path_ +
                 ": not a HIPS recording (no '# hips-recording 1' first line and no "
                 "readable row among its first lines)";
        return false;
      }
      pos_ = after;
      // A damaged first line must not cost the mission: warn and read on.
      if (diag_)
        std::fprintf(diag_, "%s:1: missing '# hips-recording 1' header; reading on\n",
                     path_.c_str());
    }
    if (got == Line::kTooLong) {
      ++stats_.rows_bad;
      bad_row(line_no_, "row too long");
      continue;
    }
    if (l.empty()) continue;
    if (l.front() == '#') {
      std::string_view body = trim(l.substr(1));
      const std::size_t colon = body.find(':');
      if (colon != std::string_view::npos)
        meta_.emplace_back(std::string(trim(body.substr(0, colon))),
                           std::string(trim(body.substr(colon + 1))));
      continue;
    }
    if (l.rfind("t_us,", 0) == 0) return true;  // the column line
    // No column line: this line is the first data row. Step back so that the row reader
    // judges it like any other (NUL bytes, overlong rows, a row cut by a power loss).
    if (diag_) std::fprintf(diag_, "%s:%ld: no column line; reading on\n", path_.c_str(), line_no_);
    pos_ = static_cast<std::size_t>(raw.data() - buf_.data());
    --line_no_;
    return true;
  }
}

[[gnu::always_inline]] inline bool RecordingReader::parse_sensor_row(std::string_view line,
                                                                     long line_no, Row& row) {
  // line is followed by its '\n' (next_line's kOk).
  char kind = 0;
  if (!parse_sensor_row_fast(line, row.t_us, kind, row.v)) return false;
  row.kind = kind == 'a' ? Kind::kAcc : kind == 'g' ? Kind::kGyr : Kind::kMag;
  row.line = line_no;
  return true;
}

bool RecordingReader::parse_fields(std::string_view line, long line_no, Row& row) {
  const std::string_view l = trim(line);
  std::string_view f[kMaxFields];
  const int n = split_fields(l, f);
  if (n < 2) return refuse(line_no, "malformed row (expected t_us,kind,v1,v2,v3)");
  if (!parse_i64(f[0], row.t_us)) return refuse(line_no, "field t_us: not an integer");
  const std::string_view kind = trim(f[1]);
  bool ok = true;
  if (kind == "acc" || kind == "gyr" || kind == "mag") {
    row.kind = kind == "acc" ? Kind::kAcc : kind == "gyr" ? Kind::kGyr : Kind::kMag;
    ok = parse_vector_fields(f, n, line_no, row);
  } else if (kind == "tag") {
    ok = parse_tag_fields(f, n, line_no, row);
  } else if (kind == "evt") {
    row.kind = Kind::kEvt;
    row.note = Annotation{};
    row.note.t_us = row.t_us;
    row.note.set(n >= 3 ? trim(f[2]) : std::string_view());
  } else if (kind == "tmp") {
    ok = parse_temperature_fields(f, n, line_no, row);
  } else {
    ++stats_.rows_unknown_kind;
    return false;
  }
  if (!ok) return false;
  row.line = line_no;
  return true;
}

bool RecordingReader::refuse(long line_no, const char* why) {
  ++stats_.rows_bad;
  bad_row(line_no, why);
  return false;
}

bool RecordingReader::parse_vector_fields(const std::string_view (&f)[kMaxFields], int n,
                                          long line_no, Row& row) {
  if (n != 5) return refuse(line_no, "expected 5 fields");
  static const char* const kWhy[3] = {"field v1: not a finite number",
                                      "field v2: not a finite number",
                                      "field v3: not a finite number"};
  for (int i = 0; i < 3; ++i) {
    if (!parse_f64(f[2 + i], row.v[i])) return refuse(line_no, kWhy[i]);
  }
  return true;
}

bool RecordingReader::parse_tag_fields(const std::string_view (&f)[kMaxFields], int n, long line_no,
                                       Row& row) {
  row.kind = Kind::kTag;
  row.tag = TagRead{};
  row.tag.t_us = row.t_us;
  if (n < 3 || !row.tag.epc.assign(trim(f[2])))
    return refuse(line_no, "field v1: EPC is not 1 to 124 hex digits");
  if (n >= 4 && !trim(f[3]).empty() && !parse_f64(f[3], row.tag.rssi_dbm))
    return refuse(line_no, "field v2: RSSI is not a number");
  int64_t ant = -1;
  if (n >= 5 && !trim(f[4]).empty()) {
    if (!parse_i64(f[4], ant) || ant < 0 || ant > 255)
      return refuse(line_no, "field v3: antenna is not an integer 0..255");
  }
  row.tag.antenna = static_cast<int>(ant);
  return true;
}

bool RecordingReader::parse_temperature_fields(const std::string_view (&f)[kMaxFields], int n,
                                               long line_no, Row& row) {
  // t_us,tmp,<imu|mag>,<degrees Celsius>, : the chips' temperatures, for the record.
  row.kind = Kind::kTmp;
  const std::string_view chip = n >= 3 ? trim(f[2]) : std::string_view();
  if (chip != "imu" && chip != "mag") return refuse(line_no, "field v1: chip is not imu or mag");
  row.v = Vec3(0.0, chip == "mag" ? 1.0 : 0.0, 0.0);
  if (n < 4 || !parse_f64(f[3], row.v[0]) || row.v[0] < -273.15 || row.v[0] > 500.0)
    return refuse(line_no, "field v2: not a temperature in degrees Celsius");
  if (n == 5 && !trim(f[4]).empty()) return refuse(line_no, "field v3: must be empty");
  return true;
}

namespace {
bool same_number(double a, double b) { return a == b || (std::isnan(a) && std::isnan(b)); }
}  // namespace

bool RecordingReader::is_repeat(const Row& row) {
  if (!have_prev_t_ || row.t_us != prev_t_) return false;
  if (row.kind == Kind::kAcc || row.kind == Kind::kGyr || row.kind == Kind::kMag) {
    const auto i = static_cast<std::size_t>(row.kind);
    if (!seen_sensor_[i]) return false;
    if (seen_value_[i] == row.v) {
      ++stats_.rows_duplicate;
    } else {
      ++stats_.rows_conflicting;
      bad_row(row.line,
              "a second row of this kind at this t_us with other values (the first "
              "is kept)");
    }
    return true;
  }
  for (int i = 0; i < seen_others_; ++i) {
    const Row& o = seen_other_[i];
    if (o.kind != row.kind) continue;
    const bool same = row.kind == Kind::kTag ? o.tag.epc.view() == row.tag.epc.view() &&
                                                   same_number(o.tag.rssi_dbm, row.tag.rssi_dbm) &&
                                                   o.tag.antenna == row.tag.antenna
                      : row.kind == Kind::kEvt ? o.note.view() == row.note.view()
                                               : o.v[0] == row.v[0] && o.v[1] == row.v[1];
    if (same) {
      ++stats_.rows_duplicate;
      return true;
    }
  }
  return false;
}

void RecordingReader::accept(const Row& row) {
  if (!have_prev_t_ || row.t_us != prev_t_) {
    seen_sensor_[0] = seen_sensor_[1] = seen_sensor_[2] = false;
    seen_others_ = 0;
  }
  if (row.kind == Kind::kAcc || row.kind == Kind::kGyr || row.kind == Kind::kMag) {
    const auto i = static_cast<std::size_t>(row.kind);
    seen_sensor_[i] = true;
    seen_value_[i] = row.v;
  } else if (seen_others_ < kSameTimeKept) {
    seen_other_[seen_others_++] = row;
  }
  if (!have_prev_t_) stats_.first_t_us = row.t_us;
  have_prev_t_ = true;
  prev_t_ = row.t_us;
  stats_.last_t_us = row.t_us;
  ++stats_.rows_ok;
  switch (row.kind) {
    case Kind::kAcc: ++stats_.acc_rows; break;
    case Kind::kGyr: ++stats_.gyr_rows; break;
    case Kind::kMag: ++stats_.mag_rows; break;
    case Kind::kTag: ++stats_.tag_rows; break;
    case Kind::kEvt: ++stats_.evt_rows; break;
    case Kind::kTmp: ++stats_.tmp_rows; break;
  }
}

[[gnu::always_inline]] inline bool RecordingReader::raw_next(Row& row) {
  if (have_peek_) {
    have_peek_ = false;
    row = peek_;
    return true;
  }
  if (!f_) return false;
  std::string_view line;
  while (true) {
    const Line got = next_line(line);
    if (got == Line::kEnd) return false;
    ++line_no_;
    if (got == Line::kTooLong) {
      ++stats_.rows_bad;
      bad_row(line_no_, "row too long");
      continue;
    }
    if (got == Line::kCutAtEnd) {
      // A power cut mid-row: its last field may be cut short and still parse, so the row
      // cannot be trusted.
      if (trim(line).empty()) return false;
      stats_.truncated_last_line = true;
      ++stats_.rows_bad;
      bad_row(line_no_, "incomplete last row (the file ends mid-row)");
      return false;
    }
    if (parse_sensor_row(line, line_no_, row)) return true;  // the common row, in one pass
    if (std::memchr(line.data(), '\0', line.size()) != nullptr) {
      ++stats_.rows_bad;
      bad_row(line_no_, "row holds a NUL byte");
      continue;
    }
    const std::string_view l = trim(line);
    if (l.empty() || l.front() == '#') continue;
    if (parse_fields(l, line_no_, row)) return true;
  }
}

[[gnu::always_inline]] inline bool RecordingReader::read_row(Row& row) {
  // A forward step beyond kJumpUs is checked against the next row: when that one falls back
  // between the two, the step was a damaged timestamp (one flipped digit) and only its own row
  // is lost -- otherwise every later row would look "earlier than the row before".
  constexpr int64_t kJumpUs = 50'000;
  Row& cand = row;
  while (raw_next(cand)) {
    if (have_prev_t_ && cand.t_us < prev_t_) {
      ++stats_.rows_backwards;
      bad_row(cand.line, "field t_us: earlier than the row before (clock step back)");
      continue;
    }
    if (have_prev_t_ && cand.t_us - prev_t_ > kJumpUs) {
      if (raw_next(peek_)) {
        have_peek_ = true;
        if (peek_.t_us < cand.t_us && peek_.t_us >= prev_t_) {
          ++stats_.rows_bad;
          bad_row(cand.line, "field t_us: jumps ahead of the rows around it (damaged timestamp)");
          continue;
        }
      }
    }
    if (is_repeat(cand)) continue;
    accept(cand);
    return true;
  }
  return false;
}

bool RecordingReader::emit_pending(InputEvent& out) {
  if (!have_pending_) return false;
  out.kind = EventKind::kImu;  // only the member of the kind is written: no other is read
  out.imu = pending_;
  have_pending_ = false;
  ++stats_.imu_samples;
  return true;
}

void RecordingReader::begin_pending(const Row& row) {
  const bool is_acc = row.kind == Kind::kAcc;
  pending_ = ImuSample{};
  pending_.t_us = row.t_us;
  (is_acc ? pending_.acc : pending_.gyr) = row.v;
  (is_acc ? pending_.has_acc : pending_.has_gyr) = true;
  have_pending_ = true;
  pending_line_ = row.line;
}

bool RecordingReader::merge_into_pending(const Row& row) {
  const bool is_acc = row.kind == Kind::kAcc;
  if (!have_pending_ || pending_.t_us != row.t_us || (is_acc ? pending_.has_acc : pending_.has_gyr))
    return false;
  (is_acc ? pending_.acc : pending_.gyr) = row.v;
  (is_acc ? pending_.has_acc : pending_.has_gyr) = true;
  if (row.line != pending_line_ + 1) ++stats_.rows_merged_late;
  return true;
}

void RecordingReader::write_event(const Row& row, InputEvent& e) {
  if (row.kind == Kind::kMag) {
    e.kind = EventKind::kMag;
    e.mag.t_us = row.t_us;
    e.mag.mag = row.v;
  } else if (row.kind == Kind::kTag) {
    e.kind = EventKind::kTag;
    e.tag = row.tag;
  } else {
    e.kind = EventKind::kAnnotation;
    e.note = row.note;
  }
}

bool RecordingReader::next(InputEvent& out) {
  if (have_deferred_) {
    have_deferred_ = false;
    out = deferred_;
    return true;
  }
  Row& row = row_;
  while (read_row(row)) {
    if (row.kind == Kind::kAcc || row.kind == Kind::kGyr) {
      if (merge_into_pending(row)) continue;
      const bool emitted = emit_pending(out);
      begin_pending(row);
      if (emitted) return true;
      continue;
    }
    if (row.kind == Kind::kTmp) continue;  // not an input of the estimator
    // A sample of an earlier time goes first; one of this time waits for its other half.
    if (have_pending_ && row.t_us > pending_.t_us) {
      emit_pending(out);
      write_event(row, deferred_);
      have_deferred_ = true;
      return true;
    }
    write_event(row, out);
    return true;
  }
  return emit_pending(out);
}

}  // namespace hips::hal
