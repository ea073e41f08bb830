#include "firmware/exports/track.hpp"

#include <array>
#include <fstream>
#include <istream>
#include <string_view>
#include <utility>

#include "base/parse.hpp"
#include "base/ranges.hpp"
#include "base/text_file.hpp"
#include "base/text_writer.hpp"

namespace hips::exports {

const char* to_string(TrackEvent e) {
  switch (e) {
    case TrackEvent::kStart: return "start";
    case TrackEvent::kStep: return "step";
    case TrackEvent::kTag: return "tag";
    case TrackEvent::kActivity: return "activity";
    case TrackEvent::kEnd: return "end";
    case TrackEvent::kOther: return "other";
    case TrackEvent::kNone: break;
  }
  return "";
}

namespace {
// Negative zero would make otherwise identical tracks differ in text.
double no_negative_zero(double v) { return v == 0.0 ? 0.0 : v; }
}  // namespace

std::size_t format_track_row(const TrackRow& r, char* buf, std::size_t size) {
  base::TextWriter w(buf, size);
  w.integer(r.t_us).put(',').fixed(no_negative_zero(r.x), 3).put(',');
  w.fixed(no_negative_zero(r.y), 3).put(',').fixed(no_negative_zero(r.z), 3).put(',');
  w.fixed(no_negative_zero(r.heading_deg), 2).put(',').fixed(no_negative_zero(r.var_x), 5);
  w.put(',').fixed(no_negative_zero(r.cov_xy), 5).put(',').fixed(no_negative_zero(r.var_y), 5);
  w.put(',').put(to_string(r.activity)).put(',').integer(r.steps).put(',');
  if (std::isfinite(r.step_len_m)) w.fixed(r.step_len_m, 3);
  w.put(',').put(to_string(r.event)).put(',');
  if (std::isfinite(r.mount_deg)) w.fixed(no_negative_zero(r.mount_deg), 2);
  w.put('\n');
  return w.ok() ? w.size() : 0;
}

Mat2 TrackRow::cov() const {
  Mat2 p;
  const double c = std::isfinite(cov_xy) ? cov_xy : 0.0;
  if (!has_cov()) {
    p.setConstant(kNaN);
    return p;
  }
  p << var_x, c, c, var_y;
  return p;
}

namespace {

enum Col : int {
  kT,
  kX,
  kY,
  kZ,
  kHeading,
  kVarX,
  kCovXY,
  kVarY,
  kActivity,
  kSteps,
  kStepLen,
  kEvent,
  kMount,
  kNumCols
};
constexpr std::array<const char*, kNumCols> kColNames = {
    "t_us",  "x",        "y",     "z",          "heading_deg", "var_x",    "cov_xy",
    "var_y", "activity", "steps", "step_len_m", "event",       "mount_deg"};
constexpr std::array<bool, kNumCols> kRequired = {true,  true,  true, false, true, false, false,
                                                  false, false, true, false, true, false};

using base::parse_double;
using base::parse_int64;
using base::trim;

constexpr std::size_t kMaxLine = 64 * 1024;
constexpr double kMaxVariance = base::ranges::kSigma.hi * base::ranges::kSigma.hi;

/// Empty when the row's values are physically possible (base/ranges.hpp); else the reason.
const char* first_out_of_range(const TrackRow& r, int& col) {
  struct Check {
    int col;
    double v;
    const base::Range& range;
  };
  const Check checks[] = {{kX, r.x, base::ranges::kPositionXY},
                          {kY, r.y, base::ranges::kPositionXY},
                          {kHeading, r.heading_deg, base::ranges::kHeadingDeg}};
  for (const Check& c : checks) {
    if (!base::in_range(c.range, c.v)) {
      col = c.col;
      return c.range.reason;
    }
  }
  if (std::isfinite(r.mount_deg) && !base::in_range(base::ranges::kHeadingDeg, r.mount_deg)) {
    col = kMount;
    return base::ranges::kHeadingDeg.reason;
  }
  if (std::isfinite(r.z) && !base::in_range(base::ranges::kPositionZ, r.z)) {
    col = kZ;
    return base::ranges::kPositionZ.reason;
  }
  for (const auto& [c, v] : {std::pair<int, double>{kVarX, r.var_x}, {kVarY, r.var_y}}) {
    if (std::isfinite(v) && v > kMaxVariance) {
      col = c;
      return "a variance above (10 km)^2: the position is unknown, not uncertain";
    }
  }
  return nullptr;
}

struct Ctx {
  const std::string& name;
  TrackReadReport& rep;
  std::size_t max_messages;
  void msg(long line, const std::string& text) {
    if (rep.errors.size() < max_messages) {
      rep.errors.push_back(name + ":" + std::to_string(line) + ": " + text);
    }
  }
};

using Fields = std::vector<std::string_view>;
using ColumnIndex = std::array<int, kNumCols>;  ///< field index of each column, -1: absent

void split_fields(std::string_view l, Fields& fields) {
  fields.clear();
  base::for_each_field(l, [&fields](std::size_t, std::string_view f) { fields.push_back(f); });
}

/// The column index from the header row; empty, or the reason the header is unusable.
std::string read_header(const Fields& fields, ColumnIndex& idx) {
  idx.fill(-1);
  for (std::size_t i = 0; i < fields.size(); ++i) {
    for (std::size_t c = 0; c < kNumCols; ++c) {
      if (fields[i] != kColNames[c]) continue;
      if (idx[c] >= 0) return std::string("header: column '") + kColNames[c] + "' appears twice";
      idx[c] = static_cast<int>(i);
    }
  }
  std::string missing;
  for (std::size_t c = 0; c < kNumCols; ++c) {
    if (kRequired[c] && idx[c] < 0) {
      missing += missing.empty() ? "" : ", ";
      missing += kColNames[c];
    }
  }
  return missing.empty() ? std::string() : "header: required column(s) missing: " + missing;
}

constexpr std::pair<std::string_view, TrackEvent> kEventNames[] = {
    {"", TrackEvent::kNone},   {"start", TrackEvent::kStart},       {"step", TrackEvent::kStep},
    {"tag", TrackEvent::kTag}, {"activity", TrackEvent::kActivity}, {"end", TrackEvent::kEnd}};

TrackEvent parse_event(std::string_view s) {
  for (const auto& [name, event] : kEventNames) {
    if (s == name) return event;
  }
  return TrackEvent::kOther;  // formats may grow; kept, not fatal
}

/// One data row's fields by column; the first problem found is kept in `why`.
class RowParser {
 public:
  RowParser(const Fields& fields, const ColumnIndex& idx) : fields_(fields), idx_(idx) {}

  /// Empty when the row is good; else "field 'name': reason (value)".
  std::string parse(TrackRow& row) {
    if (!parse_int64(field(kT), row.t_us)) bad(kT, "not an integer");
    required(kX, row.x);
    required(kY, row.y);
    optional(kZ, row.z);
    required(kHeading, row.heading_deg);
    optional(kVarX, row.var_x);
    optional(kCovXY, row.cov_xy);
    optional(kVarY, row.var_y);
    optional(kStepLen, row.step_len_m);
    optional(kMount, row.mount_deg);
    if (!parse_int64(field(kSteps), row.steps) || row.steps < 0) bad(kSteps, "not a count");
    if ((std::isfinite(row.var_x) && row.var_x < 0.0) ||
        (std::isfinite(row.var_y) && row.var_y < 0.0)) {
      bad(std::isfinite(row.var_x) && row.var_x < 0.0 ? kVarX : kVarY, "negative variance");
    }
    const std::string_view act = field(kActivity);
    if (act == "still")
      row.activity = Activity::kStill;
    else if (act == "walk")
      row.activity = Activity::kWalk;
    else if (!act.empty())
      bad(kActivity, "expected 'still' or 'walk'");
    row.event = parse_event(field(kEvent));
    int range_col = 0;
    if (why_.empty()) {
      if (const char* reason = first_out_of_range(row, range_col)) {
        bad(static_cast<Col>(range_col),
            (std::string("outside the physical range: ") + reason).c_str());
      }
    }
    return why_;
  }

 private:
  std::string_view field(Col c) const {
    const int i = idx_[static_cast<std::size_t>(c)];
    return i < 0 ? std::string_view() : fields_[static_cast<std::size_t>(i)];
  }
  void bad(Col c, const char* reason) {
    if (why_.empty()) {
      why_ = std::string("field '") + kColNames[static_cast<std::size_t>(c)] + "': " + reason +
             " (" + base::quote(field(c)) + ")";
    }
  }
  void required(Col c, double& v) {
    if (!parse_double(field(c), v)) bad(c, "not a finite number");
  }
  void optional(Col c, double& v) {
    const std::string_view s = field(c);
    if (s.empty()) return;  // absent or empty: stays NaN
    if (!parse_double(s, v)) bad(c, "not a finite number");
  }

  const Fields& fields_;
  const ColumnIndex& idx_;
  std::string why_;
};

}  // namespace

bool read_track_csv(std::istream& in, const std::string& name, Track& out, TrackReadReport& report,
                    std::size_t max_messages) {
  out = Track{};
  return read_track_csv_rows(
      in, name, out, [&out](const TrackRow& r) { out.rows.push_back(r); }, report, max_messages);
}

bool read_track_csv_rows(std::istream& in, const std::string& name, Track& out,
                         const std::function<void(const TrackRow&)>& on_row,
                         TrackReadReport& report, std::size_t max_messages) {
  out.rows.clear();
  report = TrackReadReport{};
  Ctx ctx{name, report, max_messages};
  ColumnIndex idx;
  base::LineReader lines(in, kMaxLine);
  std::string_view line;
  bool have_header = false;
  std::size_t n_fields_header = 0;
  Fields fields;
  int64_t last_t = 0;
  bool have_last = false;

  while (lines.next(line)) {
    const long line_no = lines.line_no();
    if (lines.too_long()) {
      if (!have_header) {
        report.fatal = name + ":" + std::to_string(line_no) + ": header longer than " +
                       std::to_string(kMaxLine) + " bytes";
        return false;
      }
      ctx.msg(line_no, "line longer than " + std::to_string(kMaxLine) + " bytes");
      ++report.rows_bad;
      continue;
    }
    const std::string_view l = trim(line);
    if (l.empty() || l.front() == '#') continue;  // comments are not in the spec; tolerated
    split_fields(l, fields);
    if (!have_header) {
      const std::string why = read_header(fields, idx);
      if (!why.empty()) {
        report.fatal = name + ":" + std::to_string(line_no) + ": " + why;
        return false;
      }
      n_fields_header = fields.size();
      out.has_z = idx[kZ] >= 0;
      out.has_cov = idx[kVarX] >= 0 && idx[kVarY] >= 0;
      out.has_activity = idx[kActivity] >= 0;
      out.has_step_len = idx[kStepLen] >= 0;
      have_header = true;
      continue;
    }
    if (fields.size() != n_fields_header) {
      ctx.msg(line_no, "row has " + std::to_string(fields.size()) + " fields, header has " +
                           std::to_string(n_fields_header) + " (truncated or damaged line)");
      ++report.rows_bad;
      continue;
    }
    TrackRow row;
    std::string why = RowParser(fields, idx).parse(row);
    if (why.empty() && have_last && row.t_us < last_t) {
      why = "field 't_us': time goes backwards (" + std::to_string(row.t_us) + " after " +
            std::to_string(last_t) + ")";
      ++report.rows_backwards;
    }
    if (!why.empty()) {
      ctx.msg(line_no, why);
      ++report.rows_bad;
      continue;
    }
    last_t = row.t_us;
    have_last = true;
    on_row(row);
    ++report.rows_ok;
  }
  if (!have_header) {
    report.fatal = name + ": no header row (empty file?)";
    return false;
  }
  if (report.rows_ok == 0) {
    report.fatal = name + ": no usable row (" + std::to_string(report.rows_bad) + " bad)";
    return false;
  }
  return true;
}

bool read_track_csv(const std::string& path, Track& out, TrackReadReport& report,
                    std::size_t max_messages) {
  std::ifstream f(path, std::ios::binary);
  std::string why;
  if (!f || !base::is_regular_file(path, &why)) {
    out = Track{};
    report = TrackReadReport{};
    report.fatal = why.empty() ? path + ": cannot open for reading" : why;
    return false;
  }
  return read_track_csv(f, path, out, report, max_messages);
}

}  // namespace hips::exports
