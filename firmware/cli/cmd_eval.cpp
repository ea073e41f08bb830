// hips eval CHECKPOINTS TRACK [TRACK ...]
// For each checkpoint (docs/formats.md section 4), the error of each track: the distance between
// the track's last position at or before the checkpoint's t_us and the true (x, y). One column per
// track as in the design's Table 1, then mean, 75th percentile (linear interpolation between
// order statistics) and max per track.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "base/command_line.hpp"
#include "base/parse.hpp"
#include "base/ranges.hpp"
#include "firmware/cli/commands.hpp"

namespace hips::cli {

using base::CommandLine;
using base::input_path;
namespace {

constexpr const char* kDescription =
    "Prints each checkpoint's error per track (m), then mean, p75 and max.\n"
    "One of the files may be - (stdin): each is read in one pass.";

struct Point {
  int64_t t_us;
  double x, y;
};
struct Checkpoint {
  std::string name;
  Point p;
};

constexpr std::size_t kMaxLine = 64 * 1024;

void split(std::string_view line, std::vector<std::string_view>& f) {
  f.clear();
  std::size_t start = 0;
  for (;;) {
    const std::size_t c = line.find(',', start);
    f.push_back(
        base::trim(line.substr(start, c == std::string_view::npos ? line.npos : c - start)));
    if (c == std::string_view::npos) return;
    start = c + 1;
  }
}

/// Streams a CSV whose header names at least t_us, x, y (and `name` for checkpoints) row by
/// row into on_row(point, name); memory does not grow with the file. Positions are checked
/// against the site frame (base/ranges.hpp).
template <typename OnRow>
bool for_each_point(const std::string& path, bool checkpoints, OnRow on_row, std::string* err) {
  std::ifstream in(path, std::ios::binary);  // one pass: a pipe will do
  if (!in) {
    *err = path + ": cannot open";
    return false;
  }
  base::LineReader lines(in, kMaxLine);
  std::string_view line;
  std::vector<std::string_view> f;
  auto fail = [&](const std::string& why) {
    *err = path + ":" + std::to_string(lines.line_no()) + ": " + why;
    return false;
  };
  if (!lines.next(line)) return fail("empty file");
  if (lines.too_long()) return fail("header longer than " + std::to_string(kMaxLine) + " bytes");
  split(line, f);
  const std::vector<std::string> head(f.begin(), f.end());
  auto col = [&](const char* n) {
    auto it = std::find(head.begin(), head.end(), n);
    return it == head.end() ? -1 : static_cast<int>(it - head.begin());
  };
  const int ct = col("t_us"), cx = col("x"), cy = col("y"), cn = col("name");
  if (ct < 0 || cx < 0 || cy < 0 || (checkpoints && cn < 0))
    return fail(std::string("header must name ") + (checkpoints ? "name,t_us,x,y" : "t_us,x,y"));
  const auto need = static_cast<std::size_t>(std::max({ct, cx, cy, cn}) + 1);
  long rows = 0;
  while (lines.next(line)) {
    if (lines.too_long()) return fail("line longer than " + std::to_string(kMaxLine) + " bytes");
    if (line.empty() || line[0] == '#') continue;
    split(line, f);
    Point p{};
    if (f.size() < need) return fail("too few fields");
    const std::string_view t = f[static_cast<std::size_t>(ct)];
    const std::string_view x = f[static_cast<std::size_t>(cx)];
    const std::string_view y = f[static_cast<std::size_t>(cy)];
    if (!base::parse_int64(t, p.t_us))
      return fail("field t_us: " + base::quote(t) + " is not an integer");
    if (!base::parse_double(x, p.x)) return fail("field x: " + base::quote(x) + " is not a number");
    if (!base::parse_double(y, p.y)) return fail("field y: " + base::quote(y) + " is not a number");
    std::string why = base::range_error(base::ranges::kPositionXY, p.x);
    if (!why.empty()) return fail("field x: " + why);
    why = base::range_error(base::ranges::kPositionXY, p.y);
    if (!why.empty()) return fail("field y: " + why);
    on_row(p, cn >= 0 ? f[static_cast<std::size_t>(cn)] : std::string_view());
    ++rows;
  }
  if (lines.read_error()) return fail("read error");
  if (rows == 0) {
    *err = path + ": no rows";
    return false;
  }
  return true;
}

/// The error of one track at every checkpoint (NaN where the track has no row at or before it),
/// in one pass over the track: the row taken for a checkpoint is the one just before the first
/// row later than the checkpoint, as a search from the top of the file would find.
bool track_errors(const std::string& path, const std::vector<Checkpoint>& cps,
                  std::vector<double>& errs, std::string* err) {
  std::vector<std::size_t> order(cps.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return cps[a].p.t_us < cps[b].p.t_us; });
  errs.assign(cps.size(), std::nan(""));
  std::size_t next = 0;
  bool have_prev = false;
  Point prev{};
  auto resolve = [&](std::size_t i) {
    if (have_prev) errs[i] = std::hypot(prev.x - cps[i].p.x, prev.y - cps[i].p.y);
  };
  const bool ok = for_each_point(
      path, false,
      [&](const Point& p, std::string_view) {
        while (next < order.size() && p.t_us > cps[order[next]].p.t_us) resolve(order[next++]);
        prev = p;
        have_prev = true;
      },
      err);
  while (ok && next < order.size()) resolve(order[next++]);
  return ok;
}

double percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(pos);
  const std::size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

std::string base_name(const std::string& p) {
  const auto s = p.find_last_of('/');
  return s == std::string::npos ? p : p.substr(s + 1);
}

void print_statistics(const std::vector<std::vector<double>>& errs) {
  const char* labels[3] = {"mean", "p75", "max"};
  for (int s = 0; s < 3; ++s) {
    std::printf("%-16s %10s", labels[s], "");
    for (const auto& all : errs) {
      std::vector<double> e;
      for (double x : all)
        if (!std::isnan(x)) e.push_back(x);
      if (e.empty()) {
        std::printf(" %14s", "-");
        continue;
      }
      double v = 0.0;
      if (s == 0) {
        for (double x : e) v += x;
        v /= static_cast<double>(e.size());
      } else if (s == 1) {
        v = percentile(e, 0.75);
      } else {
        v = *std::max_element(e.begin(), e.end());
      }
      std::printf(" %14.2f", v);
    }
    std::printf("\n");
  }
}

}  // namespace

int cmd_eval(int argc, char** argv) {
  std::string checkpoints_path;
  std::vector<std::string> tracks;
  CommandLine cl("eval", kDescription);
  cl.input("CHECKPOINTS", checkpoints_path, "the true positions: name,t_us,x,y CSV");
  cl.option("TRACK", tracks, "FILE", "tracks to score: t_us,x,y CSV (- for stdin)")->required();
  if (const std::optional<int> done = cl.parse(argc, argv)) return *done;
  std::string err;
  std::vector<Checkpoint> cps;
  const bool cps_ok = for_each_point(
      input_path(checkpoints_path), true,
      [&](const Point& p, std::string_view name) {
        cps.push_back({std::string(name), p});
      },
      &err);
  if (!cps_ok) return cl.input_error(err);
  std::vector<std::vector<double>> errs(tracks.size());
  for (std::size_t i = 0; i < tracks.size(); ++i)
    if (!track_errors(input_path(tracks[i]), cps, errs[i], &err)) return cl.input_error(err);
  std::printf("%-16s %10s", "checkpoint", "t_s");
  for (const std::string& t : tracks) std::printf(" %14.14s", base_name(input_path(t)).c_str());
  std::printf("\n");
  for (std::size_t c = 0; c < cps.size(); ++c) {
    std::printf("%-16.16s %10.2f", cps[c].name.c_str(), static_cast<double>(cps[c].p.t_us) * 1e-6);
    for (const auto& e : errs) {
      if (std::isnan(e[c]))
        std::printf(" %14s", "-");
      else
        std::printf(" %14.2f", e[c]);
    }
    std::printf("\n");
  }
  print_statistics(errs);
  return base::finish_stdout(cl.prefix());
}

}  // namespace hips::cli
