// hips eval CHECKPOINTS TRACK [TRACK ...]
// For each checkpoint (formats.md section 4), the error of each track: the distance between the
// track's last position at or before the checkpoint's t_us and the true (x, y). One column per
// track as in the seed's Table 1, then mean, 75th percentile (linear interpolation between
// order statistics) and max per track.
#include <algorithm>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "firmware/cli/cli_util.hpp"
#include "firmware/cli/commands.hpp"

namespace hips::cli {
namespace {

struct Point {
  int64_t t_us;
  double x, y;
};
struct Checkpoint {
  std::string name;
  Point p;
};

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> f;
  std::size_t start = 0;
  while (true) {
    std::size_t c = line.find(',', start);
    std::string s = line.substr(start, c == std::string::npos ? std::string::npos : c - start);
    while (!s.empty() && (s.back() == '\r' || s.back() == ' ')) s.pop_back();
    f.push_back(s);
    if (c == std::string::npos) return f;
    start = c + 1;
  }
}

bool parse_i64(const std::string& s, int64_t& v) {
  auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  return !s.empty() && r.ec == std::errc() && r.ptr == s.data() + s.size();
}

// Reads a CSV with a header naming at least t_us, x, y (and `name` for checkpoints).
bool read_points(const std::string& path, bool checkpoints, std::vector<Checkpoint>& out,
                 std::string* err) {
  std::ifstream in(path);
  if (!in) {
    *err = path + ": cannot open";
    return false;
  }
  std::string line;
  if (!std::getline(in, line)) {
    *err = path + ":1: empty file";
    return false;
  }
  const auto head = split(line);
  auto col = [&](const char* n) {
    auto it = std::find(head.begin(), head.end(), n);
    return it == head.end() ? -1 : static_cast<int>(it - head.begin());
  };
  const int ct = col("t_us"), cx = col("x"), cy = col("y"), cn = col("name");
  if (ct < 0 || cx < 0 || cy < 0 || (checkpoints && cn < 0)) {
    *err = path + ":1: header must name " + (checkpoints ? "name,t_us,x,y" : "t_us,x,y");
    return false;
  }
  long ln = 1;
  while (std::getline(in, line)) {
    ++ln;
    if (line.empty() || line[0] == '#') continue;
    const auto f = split(line);
    const int need = std::max({ct, cx, cy, cn}) + 1;
    Checkpoint c;
    const char* bad = nullptr;
    if (static_cast<int>(f.size()) < need) {
      bad = "too few fields";
    } else if (!parse_i64(f[static_cast<std::size_t>(ct)], c.p.t_us)) {
      bad = "field t_us: not an integer";
    } else if (!parse_double(f[static_cast<std::size_t>(cx)], c.p.x)) {
      bad = "field x: not a number";
    } else if (!parse_double(f[static_cast<std::size_t>(cy)], c.p.y)) {
      bad = "field y: not a number";
    }
    if (bad) {
      *err = path + ":" + std::to_string(ln) + ": " + bad;
      return false;
    }
    if (cn >= 0) c.name = f[static_cast<std::size_t>(cn)];
    out.push_back(c);
  }
  if (out.empty()) {
    *err = path + ": no rows";
    return false;
  }
  return true;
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

}  // namespace

int cmd_eval(int argc, char** argv) {
  if (argc < 3) {
    std::fputs("usage: hips eval CHECKPOINTS TRACK [TRACK ...]\n"
               "Prints each checkpoint's error per track (m), then mean, p75 and max.\n",
               stderr);
    return kExitUsage;
  }
  std::string err;
  std::vector<Checkpoint> cps;
  if (!read_points(argv[1], true, cps, &err)) {
    std::fprintf(stderr, "hips: %s\n", err.c_str());
    return kExitInput;
  }
  std::vector<std::vector<Checkpoint>> tracks;
  std::vector<std::string> names;
  for (int i = 2; i < argc; ++i) {
    std::vector<Checkpoint> t;
    if (!read_points(argv[i], false, t, &err)) {
      std::fprintf(stderr, "hips: %s\n", err.c_str());
      return kExitInput;
    }
    tracks.push_back(std::move(t));
    names.push_back(base_name(argv[i]));
  }
  std::printf("%-16s %10s", "checkpoint", "t_s");
  for (const auto& n : names) std::printf(" %14.14s", n.c_str());
  std::printf("\n");
  std::vector<std::vector<double>> errs(tracks.size());
  for (const auto& cp : cps) {
    std::printf("%-16.16s %10.2f", cp.name.c_str(), static_cast<double>(cp.p.t_us) * 1e-6);
    for (std::size_t k = 0; k < tracks.size(); ++k) {
      const Checkpoint* last = nullptr;
      for (const auto& r : tracks[k]) {
        if (r.p.t_us > cp.p.t_us) break;
        last = &r;
      }
      if (!last) {
        std::printf(" %14s", "-");
        continue;
      }
      const double e = std::hypot(last->p.x - cp.p.x, last->p.y - cp.p.y);
      errs[k].push_back(e);
      std::printf(" %14.2f", e);
    }
    std::printf("\n");
  }
  const char* labels[3] = {"mean", "p75", "max"};
  for (int s = 0; s < 3; ++s) {
    std::printf("%-16s %10s", labels[s], "");
    for (const auto& e : errs) {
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
  return kExitOk;
}

}  // namespace hips::cli
