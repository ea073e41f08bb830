#include "firmware/device/state_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <string_view>

#include "base/checked_int.hpp"
#include "base/parse.hpp"
#include "base/ranges.hpp"
#include "base/text_file.hpp"
#include "base/text_writer.hpp"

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

namespace {

/// The state file's text; false when it does not fit or a name would break the line format.
bool format_state(const SavedPose& s, char* buf, std::size_t cap, std::size_t& n) {
  for (const std::string* name : {&s.unit_id, &s.recording})
    for (const char c : *name)
      if (static_cast<unsigned char>(c) < 0x20) return false;
  base::TextWriter w(buf, cap);
  w.put("hips-state 1\nunit=").put(s.unit_id).put("\nwall_ns=").integer(s.wall_ns);
  w.put("\nt_us=").integer(s.t_us).put("\nx=").shortest(s.x).put("\ny=").shortest(s.y);
  w.put("\nheading_deg=").shortest(s.heading_deg).put("\nheading_valid=");
  w.put(s.heading_valid ? '1' : '0').put("\nsigma_m=").shortest(s.sigma_m);
  w.put("\nsteps=").integer(s.steps).put("\nrecording=").put(s.recording).put('\n');
  n = w.size();
  return w.ok();
}

/// Creates `tmp` afresh: O_EXCL | O_NOFOLLOW, so a planted symlink (or any file left there) is
/// never written through; a leftover of an earlier crash is removed (unlink removes the link
/// itself, not its target) and the creation tried once more.
int create_fresh(const std::string& tmp) {
  const int flags = O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC;
  int fd = ::open(tmp.c_str(), flags, 0644);
  if (fd < 0 && errno == EEXIST && ::unlink(tmp.c_str()) == 0)
    fd = ::open(tmp.c_str(), flags, 0644);
  return fd;
}

}  // namespace

bool save_pose(const std::string& path, const SavedPose& s, std::string* err) {
  char buf[1024];
  std::size_t n = 0;
  if (!format_state(s, buf, sizeof buf, n)) {
    if (err) *err = path + ": state too long or a name holds a control character";
    return false;
  }
  const std::string tmp = path + ".tmp";
  const int fd = create_fresh(tmp);
  if (fd < 0) {
    if (err) *err = tmp + ": cannot create: " + std::strerror(errno);
    return false;
  }
  const bool ok = write_all(fd, buf, n) && ::fsync(fd) == 0;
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
  const std::string dir =
      slash == std::string::npos ? "." : (slash == 0 ? "/" : path.substr(0, slash));
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd >= 0) {
    (void)::fsync(dfd);
    ::close(dfd);
  }
  return true;
}

namespace {

enum : unsigned { kWall = 1, kT = 2, kX = 4, kY = 8, kH = 16, kHv = 32, kS = 64, kSteps = 128 };

/// One `key=value` line into s; empty, or why the line is refused ("x: ...").
std::string parse_state_line(std::string_view key, std::string_view val, SavedPose& s,
                             unsigned& seen) {
  auto number = [&](double& out, unsigned bit, const base::Range& range) -> std::string {
    if (!base::parse_double(val, out)) return base::quote(val) + " is not a number";
    if (std::string why = base::range_error(range, out); !why.empty()) return why;
    seen |= bit;
    return std::string();
  };
  auto integer = [&](int64_t& out, unsigned bit, int64_t lo) -> std::string {
    if (!base::parse_int64(val, out) || out < lo)
      return base::quote(val) + " is not an integer" + (lo == 0 ? " >= 0" : "");
    seen |= bit;
    return std::string();
  };
  int64_t iv = 0;
  std::string why;
  if (key == "unit") {
    s.unit_id = std::string(val);
  } else if (key == "recording") {
    s.recording = std::string(val);
  } else if (key == "wall_ns") {
    why = integer(s.wall_ns, kWall, INT64_MIN);
  } else if (key == "t_us") {
    why = integer(s.t_us, kT, INT64_MIN);
  } else if (key == "x") {
    why = number(s.x, kX, base::ranges::kPositionXY);
  } else if (key == "y") {
    why = number(s.y, kY, base::ranges::kPositionXY);
  } else if (key == "heading_deg") {
    why = number(s.heading_deg, kH, base::ranges::kHeadingDeg);
  } else if (key == "heading_valid") {
    if (val != "0" && val != "1") return "expected 0 or 1";
    s.heading_valid = val == "1";
    seen |= kHv;
  } else if (key == "sigma_m") {
    why = number(s.sigma_m, kS, base::ranges::kSigma);
  } else if (key == "steps") {
    why = integer(iv, kSteps, 0);
    s.steps = static_cast<long>(iv);
  } else {
    return "unknown key";
  }
  return why;
}

}  // namespace

std::optional<SavedPose> load_pose(const std::string& path, std::string* err) {
  std::string text;
  base::TextFileLimits limits;
  limits.max_bytes = 64 * 1024;  // the file is ~200 bytes
  if (!base::read_text_file(path, limits, text, err)) return std::nullopt;
  long line_no = 0;
  auto fail = [&](const std::string& why) -> std::optional<SavedPose> {
    if (err) *err = path + ":" + std::to_string(line_no) + ": " + why;
    return std::nullopt;
  };
  SavedPose s;
  unsigned seen = 0;
  std::size_t start = 0;
  while (start < text.size()) {
    std::size_t nl = text.find('\n', start);
    if (nl == std::string::npos) nl = text.size();
    std::string_view line(text.data() + start, nl - start);
    start = nl + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (line_no == 1) {
      if (line != "hips-state 1")
        return fail("not a hips state file (first line must be 'hips-state 1')");
      continue;
    }
    if (line.empty()) continue;
    const std::size_t eq = line.find('=');
    if (eq == std::string_view::npos) return fail("expected key=value, got " + base::quote(line));
    const std::string_view key = line.substr(0, eq);
    if (const std::string why = parse_state_line(key, line.substr(eq + 1), s, seen); !why.empty())
      return fail(std::string(key.substr(0, 24)) + ": " + why);
  }
  if (line_no == 0) return fail("not a hips state file (empty)");
  const unsigned all = kWall | kT | kX | kY | kH | kHv | kS | kSteps;
  if (seen != all) {
    line_no = 0;
    return fail("incomplete state file (a key is missing)");
  }
  return s;
}

ResumeDecision decide_resume(const SavedPose& s, int64_t now_wall_ns, const ResumePolicy& p) {
  ResumeDecision d;
  // Saturated: a damaged or hostile wall_ns (INT64_MIN) gives the longest downtime, not UB.
  double down = static_cast<double>(base::saturating_sub(now_wall_ns, s.wall_ns)) * 1e-9;
  if (down < 0.0) {
    d.why = "saved pose is from the future (clock set back?): downtime taken as 0 s; ";
    down = 0.0;
  }
  d.downtime_s = down;
  if (down > p.max_downtime_s) {
    d.why += base::format_string("saved pose is %.0f s old (limit %.0f s): starting a new mission",
                                 down, p.max_downtime_s);
    return d;
  }
  d.resume = true;
  // Linear growth: the wearer may have walked anywhere within speed x downtime, in any direction.
  d.sigma_m = s.sigma_m + p.walk_speed_mps * down;
  d.why += base::format_string(
      "resuming from x=%.2f y=%.2f heading %.1f deg after %.1f s down: sigma %.2f -> %.2f m", s.x,
      s.y, s.heading_deg, down, s.sigma_m, d.sigma_m);
  return d;
}

}  // namespace hips::device
