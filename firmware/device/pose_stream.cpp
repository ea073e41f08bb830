#include "firmware/device/pose_stream.hpp"

#include "base/parse.hpp"
#include "base/text_writer.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netdb.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <vector>

namespace hips::device {
namespace {

// Appends "*HH\r\n" (the checksum of everything after '$') to a complete sentence body.
std::size_t finish_sentence(base::TextWriter& w) {
  if (!w.ok() || w.size() < 2) return 0;
  const uint8_t c = sentence_checksum(w.data() + 1, w.size() - 1);
  w.put('*').hex(c, 2).put("\r\n");
  return w.ok() ? w.size() : 0;
}

// "$<address>," at the start of the line.
bool has_address(const std::string& line, const char* address) {
  const std::size_t n = std::strlen(address);
  return line.size() > n + 1 && line[0] == '$' && line.compare(1, n, address) == 0 &&
         line[n + 1] == ',';
}

// -0.00 would read oddly on a display: print zero for anything that rounds to zero.
double tidy(double v, double resolution) { return std::fabs(v) < 0.5 * resolution ? 0.0 : v; }

}  // namespace

uint8_t sentence_checksum(const char* body, std::size_t n) {
  uint8_t c = 0;
  for (std::size_t i = 0; i < n && body[i] != '*'; ++i)
    c = static_cast<uint8_t>(c ^ static_cast<uint8_t>(body[i]));
  return c;
}

std::size_t format_pose(const char* unit_id, const PoseReport& p, char* buf, std::size_t size) {
  base::TextWriter w(buf, size);
  w.put('$').put(kPoseAddress).put(',').put(unit_id).put(',').integer(p.t_us).put(',');
  w.fixed(tidy(p.x, 0.01), 2).put(',').fixed(tidy(p.y, 0.01), 2).put(',');
  w.fixed(tidy(p.heading_deg, 0.1), 1).put(',').fixed(p.sigma_m, 2).put(',');
  w.put(p.walking ? "walk" : "still").put(',').integer(p.steps).put(',').hex(p.flags);
  return finish_sentence(w);
}

std::size_t format_health(const char* unit_id, const HealthReport& h, char* buf, std::size_t size) {
  base::TextWriter w(buf, size);
  const auto field = [&w](unsigned long long v) { w.put(',').integer(static_cast<long long>(v)); };
  w.put('$').put(kHealthAddress).put(',').put(unit_id).put(',').integer(h.t_us);
  field(h.samples);
  field(h.missed);
  field(h.overruns);
  field(h.imu_errors);
  field(h.drdy_timeouts);
  field(h.polling ? 1 : 0);
  field(h.tags);
  field(h.reader_down ? 1 : 0);
  field(h.log_rows);
  field(h.log_errors);
  w.put(',').hex(h.flags);
  return finish_sentence(w);
}

namespace {

// The sentence body before '*' once the address and the checksum are checked; empty with *why
// otherwise. Trailing CR/LF are optional.
bool checked_body(const std::string& line_in, std::string& body, std::string& why) {
  std::string line = line_in;
  while (!line.empty() && (line.back() == '\n' || line.back() == '\r')) line.pop_back();
  if (!has_address(line, kPoseAddress) && !has_address(line, kLegacyPoseAddress)) {
    why = std::string("does not start with $") + kPoseAddress + ", (or the old $" +
          kLegacyPoseAddress + ",)";
    return false;
  }
  const std::size_t star = line.find('*');
  if (star == std::string::npos || star + 3 != line.size()) {
    why = "no *HH checksum at the end";
    return false;
  }
  unsigned want = 0;
  auto r = std::from_chars(line.data() + star + 1, line.data() + line.size(), want, 16);
  if (r.ec != std::errc() || r.ptr != line.data() + line.size()) {
    why = "checksum is not hex";
    return false;
  }
  if (sentence_checksum(line.data() + 1, star - 1) != want) {
    why = "checksum mismatch";
    return false;
  }
  body = line.substr(0, star);
  return true;
}

std::vector<std::string> split_commas(const std::string& body) {
  std::vector<std::string> f;
  std::size_t s = 0;
  while (true) {
    const std::size_t c = body.find(',', s);
    f.push_back(body.substr(s, c == std::string::npos ? std::string::npos : c - s));
    if (c == std::string::npos) break;
    s = c + 1;
  }
  return f;
}

bool parse_hex(const std::string& s, long long& v) {
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v, 16);
  return !s.empty() && r.ec == std::errc() && r.ptr == s.data() + s.size();
}

// The fields after the address; empty, or the first bad field and why.
std::string pose_fields(const std::vector<std::string>& f, PoseReport& p) {
  if (f[1].empty()) return "field 2 (unit id) is empty";
  if (!base::parse_int64(f[2], p.t_us)) return "field 3 (t_us) is not an integer";
  const std::pair<const char*, double*> numbers[] = {
      {"x", &p.x}, {"y", &p.y}, {"heading", &p.heading_deg}, {"sigma", &p.sigma_m}};
  std::size_t i = 3;
  for (const auto& [name, value] : numbers) {
    if (!base::parse_double(f[i], *value))
      return "field " + std::to_string(i + 1) + " (" + name + ") is not a number";
    ++i;
  }
  if (f[7] != "walk" && f[7] != "still") return "field 8 (activity) is not walk/still";
  int64_t steps = 0;
  long long flags = 0;
  if (!base::parse_int64(f[8], steps)) return "field 9 (steps) is not an integer";
  if (!parse_hex(f[9], flags)) return "field 10 (flags) is not hex";
  p.walking = f[7] == "walk";
  p.steps = static_cast<long>(steps);
  p.flags = static_cast<uint32_t>(flags);
  return "";
}

}  // namespace

bool parse_pose(const std::string& line_in, std::string* unit_id, PoseReport* out,
                std::string* err) {
  std::string body, why;
  PoseReport p;
  std::vector<std::string> f;
  if (checked_body(line_in, body, why)) {
    f = split_commas(body);
    why =
        f.size() != 10 ? "expected 10 fields, got " + std::to_string(f.size()) : pose_fields(f, p);
  }
  if (!why.empty()) {
    if (err) *err = "pose line: " + why;
    return false;
  }
  if (unit_id) *unit_id = f[1];
  if (out) *out = p;
  return true;
}

UdpPoseOutput::~UdpPoseOutput() {
  if (fd_ >= 0) ::close(fd_);
}

bool UdpPoseOutput::open(const std::string& target, std::string* err) {
  const std::size_t colon = target.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 >= target.size()) {
    if (err) *err = "udp target '" + target + "': expected host:port";
    return false;
  }
  std::string host = target.substr(0, colon);
  const std::string port = target.substr(colon + 1);
  if (host.size() > 2 && host.front() == '[' && host.back() == ']')
    host = host.substr(1, host.size() - 2);  // [v6]:port
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_DGRAM;
  addrinfo* res = nullptr;
  const int rc = ::getaddrinfo(host.c_str(), port.c_str(), &hints, &res);
  if (rc != 0 || !res) {
    if (err) *err = "udp target '" + target + "': " + ::gai_strerror(rc);
    return false;
  }
  if (res->ai_addrlen > sizeof addr_) {
    ::freeaddrinfo(res);
    if (err) *err = "udp target '" + target + "': address too long";
    return false;
  }
  std::memcpy(addr_, res->ai_addr, res->ai_addrlen);
  addr_len_ = static_cast<unsigned>(res->ai_addrlen);
  const int family = res->ai_family;
  ::freeaddrinfo(res);
  fd_ = ::socket(family, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd_ < 0) {
    if (err) *err = std::string("udp socket: ") + std::strerror(errno);
    return false;
  }
  // Broadcast addresses (x.x.x.255) are a common way to reach whoever listens on the site LAN.
  int one = 1;
  (void)::setsockopt(fd_, SOL_SOCKET, SO_BROADCAST, &one, sizeof one);
  return true;
}

bool UdpPoseOutput::send(const char* line, std::size_t n) {
  if (fd_ < 0) {
    ++errors_;
    return false;
  }
  sockaddr_storage ss{};
  std::memcpy(&ss, addr_, addr_len_);
  const ssize_t r = ::sendto(fd_, line, n, MSG_DONTWAIT | MSG_NOSIGNAL,
                             reinterpret_cast<const sockaddr*>(&ss), addr_len_);
  if (r != static_cast<ssize_t>(n)) {
    ++errors_;  // EAGAIN (queue full), ENETUNREACH (no link yet), ECONNREFUSED: drop the line
    return false;
  }
  ++sent_;
  return true;
}

bool StreamPoseOutput::send(const char* line, std::size_t n) {
  if (!stream_.is_open()) {
    if (now_us_ < next_reopen_us_ || !stream_.reopen()) {
      if (now_us_ >= next_reopen_us_) next_reopen_us_ = now_us_ + reopen_period_us_;
      ++errors_;
      return false;
    }
  }
  const hal::IoResult r = stream_.write(reinterpret_cast<const uint8_t*>(line), n);
  if (!r.ok() || r.bytes != n) {
    ++errors_;
    if (r.status == hal::IoStatus::kClosed) next_reopen_us_ = now_us_ + reopen_period_us_;
    return false;
  }
  ++sent_;
  return true;
}

bool CotPoseOutput::send_pose(const PoseReport& p, const char*, std::size_t) {
  timespec ts{};
  ::clock_gettime(CLOCK_REALTIME, &ts);
  exports::CotFix fix;
  fix.time_unix_us = static_cast<int64_t>(ts.tv_sec) * 1'000'000 + ts.tv_nsec / 1000;
  fix.x = p.x;
  fix.y = p.y;
  fix.heading_deg = p.heading_deg;
  fix.sigma_m = p.sigma_m;
  fix.rfid_corrected = p.rfid_corrected;
  if (have_last_ && p.t_us > last_.t_us)  // speed over the last pose interval (IMU clock)
    fix.speed_mps = std::hypot(p.x - last_.x, p.y - last_.y) /
                    (1e-6 * static_cast<double>(p.t_us - last_.t_us));
  last_ = p;
  have_last_ = true;
  if (cot_.send(fix, now_us_) != exports::SendStatus::kSent) {
    ++errors_;
    return false;
  }
  ++sent_;
  return true;
}

}  // namespace hips::device
