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
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r' || s.back() == '\n'))
    s.remove_suffix(1);
  return s;
}

bool parse_i64(std::string_view s, int64_t& out) {
  s = trim(s);
  if (s.empty()) return false;
  const char* b = s.data();
  const char* e = b + s.size();
  if (*b == '+') ++b;
  auto r = std::from_chars(b, e, out);
  return r.ec == std::errc() && r.ptr == e;
}

bool parse_f64(std::string_view s, double& out) {
  s = trim(s);
  if (s.empty()) return false;
  const char* b = s.data();
  const char* e = b + s.size();
  if (*b == '+') ++b;
  auto r = std::from_chars(b, e, out, std::chars_format::general);
  return r.ec == std::errc() && r.ptr == e && std::isfinite(out);
}

// Splits a row into exactly five comma-separated fields (the last may hold no comma).
int split5(std::string_view line, std::string_view (&f)[5]) {
  int n = 0;
  std::size_t start = 0;
  for (std::size_t i = 0; i <= line.size(); ++i) {
    if (i == line.size() || line[i] == ',') {
      if (n == 5) return 6;  // too many fields
      f[n++] = line.substr(start, i - start);
      start = i + 1;
    }
  }
  return n;
}

}  // namespace

RecordingReader::RecordingReader(std::string path, std::FILE* diag, int max_reported)
    : path_(std::move(path)), diag_(diag), max_reported_(max_reported), line_(kLineMax + 2) {
  f_ = std::fopen(path_.c_str(), "rb");
  if (!f_) {
    error_ = path_ + ": cannot open: " + std::strerror(errno);
    return;
  }
  if (std::fseek(f_, 0, SEEK_END) == 0) file_size_ = std::ftell(f_);
  std::rewind(f_);
  ok_ = read_header();
}

double RecordingReader::progress() const {
  if (!f_ || file_size_ <= 0) return 0.0;
  const long pos = std::ftell(f_);
  return pos <= 0 ? 0.0 : static_cast<double>(pos) / static_cast<double>(file_size_);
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
}

bool RecordingReader::read_header() {
  // Header: "# hips-recording 1", then "# key: value" lines, then the column line.
  bool saw_magic = false;
  while (true) {
    const long line_start = std::ftell(f_);
    if (!std::fgets(line_.data(), static_cast<int>(line_.size()), f_)) {
      if (!saw_magic) {
        error_ = path_ + ": empty file, not a hips recording";
        return false;
      }
      return true;  // header only: no data; the caller sees zero rows
    }
    ++line_no_;
    std::string_view l = trim(line_.data());
    if (line_no_ == 1) {
      if (l == "# hips-recording 1") {
        saw_magic = true;
        continue;
      }
      if (l.rfind("# hips-recording", 0) == 0) {
        error_ = path_ + ":1: unsupported recording version '" + std::string(l.substr(2)) +
                 "' (this build reads version 1)";
        return false;
      }
      // A damaged first line must not cost the mission: warn and read on.
      if (diag_)
        std::fprintf(diag_, "%s:1: missing '# hips-recording 1' header; reading on\n",
                     path_.c_str());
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
    if (line_start < 0 || std::fseek(f_, line_start, SEEK_SET) != 0) {
      error_ = path_ + ": cannot seek back to line " + std::to_string(line_no_);
      return false;
    }
    --line_no_;
    return true;
  }
}

bool RecordingReader::parse_fields(char* line, long line_no, Row& row) {
  std::string_view l = trim(line);
  std::string_view f[5];
  const int n = split5(l, f);
  if (n < 2) {
    ++stats_.rows_bad;
    bad_row(line_no, "malformed row (expected t_us,kind,v1,v2,v3)");
    return false;
  }
  if (!parse_i64(f[0], row.t_us)) {
    ++stats_.rows_bad;
    bad_row(line_no, "field t_us: not an integer");
    return false;
  }
  const std::string_view kind = trim(f[1]);
  if (kind == "acc" || kind == "gyr" || kind == "mag") {
    if (n != 5) {
      ++stats_.rows_bad;
      bad_row(line_no, "expected 5 fields");
      return false;
    }
    row.kind = kind == "acc" ? Kind::kAcc : kind == "gyr" ? Kind::kGyr : Kind::kMag;
    for (int i = 0; i < 3; ++i) {
      if (!parse_f64(f[2 + i], row.v[i])) {
        ++stats_.rows_bad;
        static const char* const kWhy[3] = {"field v1: not a finite number",
                                            "field v2: not a finite number",
                                            "field v3: not a finite number"};
        bad_row(line_no, kWhy[i]);
        return false;
      }
    }
  } else if (kind == "tag") {
    row.kind = Kind::kTag;
    row.tag = TagRead{};
    row.tag.t_us = row.t_us;
    if (n < 3 || !row.tag.epc.assign(trim(f[2]))) {
      ++stats_.rows_bad;
      bad_row(line_no, "field v1: EPC is not 1 to 124 hex digits");
      return false;
    }
    if (n >= 4 && !trim(f[3]).empty() && !parse_f64(f[3], row.tag.rssi_dbm)) {
      ++stats_.rows_bad;
      bad_row(line_no, "field v2: RSSI is not a number");
      return false;
    }
    int64_t ant = -1;
    if (n >= 5 && !trim(f[4]).empty()) {
      if (!parse_i64(f[4], ant) || ant < 0 || ant > 255) {
        ++stats_.rows_bad;
        bad_row(line_no, "field v3: antenna is not an integer 0..255");
        return false;
      }
    }
    row.tag.antenna = static_cast<int>(ant);
  } else if (kind == "evt") {
    row.kind = Kind::kEvt;
    row.note = Annotation{};
    row.note.t_us = row.t_us;
    row.note.set(n >= 3 ? trim(f[2]) : std::string_view());
  } else {
    ++stats_.rows_unknown_kind;
    return false;
  }
  row.line = line_no;
  return true;
}

void RecordingReader::accept(const Row& row) {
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
  }
}

bool RecordingReader::raw_next(Row& row) {
  if (have_peek_) {
    have_peek_ = false;
    row = peek_;
    return true;
  }
  if (!f_) return false;
  while (true) {
    // fgets does not say how many bytes it read: prefill, so that the first '\n' in the
    // buffer is the line's own even when the row holds a NUL byte.
    std::memset(line_.data(), 'x', line_.size());
    if (!std::fgets(line_.data(), static_cast<int>(line_.size()), f_)) break;
    ++line_no_;
    char* nl = static_cast<char*>(std::memchr(line_.data(), '\n', line_.size() - 1));
    if (!nl) {
      if (std::feof(f_)) {
        // A power cut mid-row: its last field may be cut short and still parse, so the row
        // cannot be trusted.
        if (trim(line_.data()).empty()) return false;
        stats_.truncated_last_line = true;
        ++stats_.rows_bad;
        bad_row(line_no_, "incomplete last row (the file ends mid-row)");
        return false;
      }
      int c;
      while ((c = std::fgetc(f_)) != EOF && c != '\n') {
      }
      ++stats_.rows_bad;
      bad_row(line_no_, "row too long");
      continue;
    }
    if (std::memchr(line_.data(), '\0', static_cast<std::size_t>(nl - line_.data())) != nullptr) {
      ++stats_.rows_bad;
      bad_row(line_no_, "row holds a NUL byte");
      continue;
    }
    std::string_view l = trim(line_.data());
    if (l.empty() || l.front() == '#') continue;
    if (parse_fields(line_.data(), line_no_, row)) return true;
  }
  return false;
}

bool RecordingReader::read_row(Row& row) {
  // A forward step beyond kJumpUs is checked against the next row: when that one falls back
  // between the two, the step was a damaged timestamp (one flipped digit) and only its own row
  // is lost -- otherwise every later row would look "earlier than the row before".
  constexpr int64_t kJumpUs = 50'000;
  Row cand;
  while (raw_next(cand)) {
    if (have_prev_t_ && cand.t_us < prev_t_) {
      ++stats_.rows_backwards;
      bad_row(cand.line, "field t_us: earlier than the row before (clock step back)");
      continue;
    }
    if (have_prev_t_ && cand.t_us - prev_t_ > kJumpUs) {
      Row next;
      if (raw_next(next)) {
        peek_ = next;
        have_peek_ = true;
        if (next.t_us < cand.t_us && next.t_us >= prev_t_) {
          ++stats_.rows_bad;
          bad_row(cand.line, "field t_us: jumps ahead of the rows around it (damaged timestamp)");
          continue;
        }
      }
    }
    accept(cand);
    row = cand;
    return true;
  }
  return false;
}

void RecordingReader::push(const InputEvent& e) {
  queue_[(queue_head_ + queue_size_) % 2] = e;
  ++queue_size_;
}

void RecordingReader::flush_pending() {
  if (!have_pending_) return;
  InputEvent e;
  e.kind = EventKind::kImu;
  e.imu = pending_;
  have_pending_ = false;
  ++stats_.imu_samples;
  push(e);
}

bool RecordingReader::next(InputEvent& out) {
  while (queue_size_ == 0) {
    Row row;
    if (!read_row(row)) {
      flush_pending();
      break;
    }
    if (row.kind == Kind::kAcc || row.kind == Kind::kGyr) {
      const bool is_acc = row.kind == Kind::kAcc;
      if (have_pending_ && pending_.t_us == row.t_us &&
          !(is_acc ? pending_.has_acc : pending_.has_gyr)) {
        (is_acc ? pending_.acc : pending_.gyr) = row.v;
        (is_acc ? pending_.has_acc : pending_.has_gyr) = true;
        continue;
      }
      flush_pending();
      pending_ = ImuSample{};
      pending_.t_us = row.t_us;
      (is_acc ? pending_.acc : pending_.gyr) = row.v;
      (is_acc ? pending_.has_acc : pending_.has_gyr) = true;
      have_pending_ = true;
      continue;
    }
    if (have_pending_ && row.t_us > pending_.t_us) flush_pending();
    InputEvent e;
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
    push(e);
  }
  if (queue_size_ == 0) return false;
  out = queue_[queue_head_];
  queue_head_ = (queue_head_ + 1) % 2;
  --queue_size_;
  return true;
}

}  // namespace hips::hal
