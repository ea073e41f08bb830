#include "firmware/device/state_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fstream>

namespace hips::device {
namespace {

bool write_all(int fd, const char* p, std::size_t n) {
  while (n > 0) {
    const ssize_t w = ::write(fd, p, n);
    if (w < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    p += w;
    n -= static_cast<std::size_t>(w);
  }
  return true;
}

}  // namespace

int64_t wall_clock_ns() {
  timespec ts{};
  ::clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

bool save_pose(const std::string& path, const SavedPose& s, std::string* err) {
  char buf[1024];
  const int n = std::snprintf(
      buf, sizeof buf,
      "hips-state 1\nunit=%s\nwall_ns=%lld\nt_us=%lld\nx=%.17g\ny=%.17g\nheading_deg=%.17g\n"
      "heading_valid=%d\nsigma_m=%.17g\nsteps=%ld\nrecording=%s\n",
      s.unit_id.c_str(), static_cast<long long>(s.wall_ns), static_cast<long long>(s.t_us), s.x,
      s.y, s.heading_deg, s.heading_valid ? 1 : 0, s.sigma_m, s.steps, s.recording.c_str());
  if (n <= 0 || static_cast<std::size_t>(n) >= sizeof buf) {
    if (err) *err = path + ": state too long";
    return false;
  }
  const std::string tmp = path + ".tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) {
    if (err) *err = tmp + ": cannot create: " + std::strerror(errno);
    return false;
  }
  const bool ok = write_all(fd, buf, static_cast<std::size_t>(n)) && ::fsync(fd) == 0;
  const int saved_errno = errno;
  ::close(fd);
  if (!ok) {
    ::unlink(tmp.c_str());
    if (err) *err = tmp + ": write failed: " + std::strerror(saved_errno);
    return false;
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    if (err) *err = path + ": rename failed: " + std::strerror(errno);
    ::unlink(tmp.c_str());
    return false;
  }
  // The rename itself is durable only once the folder is synced.
  const std::size_t slash = path.rfind('/');
  const std::string dir = slash == std::string::npos ? "." : (slash == 0 ? "/" : path.substr(0, slash));
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd >= 0) {
    (void)::fsync(dfd);
    ::close(dfd);
  }
  return true;
}

std::optional<SavedPose> load_pose(const std::string& path, std::string* err) {
  std::ifstream in(path);
  if (!in) {
    if (err) *err = path + ": cannot open: " + std::strerror(errno);
    return std::nullopt;
  }
  std::string line;
  long line_no = 0;
  auto fail = [&](const std::string& why) -> std::optional<SavedPose> {
    if (err) *err = path + ":" + std::to_string(line_no) + ": " + why;
    return std::nullopt;
  };
  if (!std::getline(in, line) || (++line_no, line != "hips-state 1"))
    return fail("not a hips state file (first line must be 'hips-state 1')");
  SavedPose s;
  unsigned seen = 0;
  enum : unsigned { kWall = 1, kT = 2, kX = 4, kY = 8, kH = 16, kHv = 32, kS = 64, kSteps = 128 };
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty()) continue;
    const std::size_t eq = line.find('=');
    if (eq == std::string::npos) return fail("expected key=value");
    const std::string key = line.substr(0, eq), val = line.substr(eq + 1);
    const char* b = val.data();
    const char* e = b + val.size();
    auto as_double = [&](double& out, unsigned bit) {
      auto r = std::from_chars(b, e, out);
      if (val.empty() || r.ec != std::errc() || r.ptr != e || !std::isfinite(out)) return false;
      seen |= bit;
      return true;
    };
    auto as_int = [&](long long& out, unsigned bit) {
      auto r = std::from_chars(b, e, out);
      if (val.empty() || r.ec != std::errc() || r.ptr != e) return false;
      seen |= bit;
      return true;
    };
    long long iv = 0;
    if (key == "unit") {
      s.unit_id = val;
    } else if (key == "recording") {
      s.recording = val;
    } else if (key == "wall_ns") {
      if (!as_int(iv, kWall)) return fail("wall_ns: expected an integer");
      s.wall_ns = iv;
    } else if (key == "t_us") {
      if (!as_int(iv, kT)) return fail("t_us: expected an integer");
      s.t_us = iv;
    } else if (key == "x") {
      if (!as_double(s.x, kX)) return fail("x: expected a number");
    } else if (key == "y") {
      if (!as_double(s.y, kY)) return fail("y: expected a number");
    } else if (key == "heading_deg") {
      if (!as_double(s.heading_deg, kH)) return fail("heading_deg: expected a number");
    } else if (key == "heading_valid") {
      if (!as_int(iv, kHv) || (iv != 0 && iv != 1)) return fail("heading_valid: expected 0 or 1");
      s.heading_valid = iv == 1;
    } else if (key == "sigma_m") {
      if (!as_double(s.sigma_m, kS) || s.sigma_m < 0.0) return fail("sigma_m: expected a number >= 0");
    } else if (key == "steps") {
      if (!as_int(iv, kSteps) || iv < 0) return fail("steps: expected an integer >= 0");
      s.steps = static_cast<long>(iv);
    } else {
      return fail("unknown key '" + key + "'");
    }
  }
  const unsigned all = kWall | kT | kX | kY | kH | kHv | kS | kSteps;
  if (seen != all) {
    line_no = 0;
    return fail("incomplete state file (a key is missing)");
  }
  return s;
}

ResumeDecision decide_resume(const SavedPose& s, int64_t now_wall_ns, const ResumePolicy& p) {
  ResumeDecision d;
  double down = static_cast<double>(now_wall_ns - s.wall_ns) * 1e-9;
  if (down < 0.0) {
    d.why = "saved pose is from the future (clock set back?): downtime taken as 0 s; ";
    down = 0.0;
  }
  d.downtime_s = down;
  if (down > p.max_downtime_s) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "saved pose is %.0f s old (limit %.0f s): starting a new mission",
                  down, p.max_downtime_s);
    d.why += buf;
    return d;
  }
  d.resume = true;
  // Linear growth: the wearer may have walked anywhere within speed x downtime, in any direction.
  d.sigma_m = s.sigma_m + p.walk_speed_mps * down;
  char buf[200];
  std::snprintf(buf, sizeof buf,
                "resuming from x=%.2f y=%.2f heading %.1f deg after %.1f s down: sigma %.2f -> %.2f m",
                s.x, s.y, s.heading_deg, down, s.sigma_m, d.sigma_m);
  d.why += buf;
  return d;
}

}  // namespace hips::device
