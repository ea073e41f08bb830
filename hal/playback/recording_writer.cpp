#include "hal/playback/recording_writer.hpp"

#include <unistd.h>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>

namespace hips::hal {
namespace {

constexpr int kAccDecimals = 5;
constexpr int kGyrDecimals = 6;
constexpr int kMagDecimals = 3;
constexpr int kRssiDecimals = 1;
constexpr int kCelsiusDecimals = 2;
constexpr double kPow10[] = {1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9};
constexpr unsigned long long kPow10Int[] = {1ULL,         10ULL,        100ULL,     1000ULL,
                                            10000ULL,     100000ULL,    1000000ULL, 10000000ULL,
                                            100000000ULL, 1000000000ULL};
// Below 2^53 the scaled value is an exact integer i, and i / 10^d (one correctly rounded IEEE
// division of two exact numbers) is the double nearest the decimal text: what a parser reads.
constexpr double kExactInteger = 9007199254740992.0;

/// Appends text to [*p, end); false when it does not fit.
bool append(char*& p, char* end, const char* text, std::size_t n) {
  if (static_cast<std::size_t>(end - p) < n) return false;
  std::memcpy(p, text, n);
  p += n;
  return true;
}

bool append_int(char*& p, char* end, long long v) {
  const auto r = std::to_chars(p, end, v);
  if (r.ec != std::errc()) return false;
  p = r.ptr;
  return true;
}

bool append_fixed(char*& p, char* end, double v, int decimals, double* denoted) {
  const std::size_t n = format_fixed(v, decimals, p, static_cast<std::size_t>(end - p), denoted);
  p += n;
  return n > 0;
}

/// `t,kind,` then three fixed values and a newline; *out gets what the text denotes.
bool append_vec_row(char*& p, char* end, int64_t t_us, const char* kind, const Vec3& v,
                    int decimals, Vec3* out) {
  if (!append_int(p, end, t_us) || !append(p, end, kind, std::strlen(kind))) return false;
  for (int i = 0; i < 3; ++i) {
    if (!append_fixed(p, end, v[i], decimals, &(*out)[i])) return false;
    if (!append(p, end, i < 2 ? "," : "\n", 1)) return false;
  }
  return true;
}

/// v * 10^decimals rounded as printf rounds the exact value (to nearest, ties to even):
/// x + r is the exact product (fma), a = x - floor(x) is exact, and a - 0.5 is exact where it
/// matters (a >= 0.25), so the sign of (a - 0.5) + r is the sign of the exact remainder.
long long scaled_to_nearest(double v, double scale) {
  const double x = v * scale;
  const double r = std::fma(v, scale, -x);
  long long fl = static_cast<long long>(x);  // |x| < 2^53: exact; floor by hand (no libm call)
  if (static_cast<double>(fl) > x) --fl;
  const double above_half = ((x - static_cast<double>(fl)) - 0.5) + r;
  return fl + ((above_half > 0.0 || (above_half == 0.0 && (fl & 1) != 0)) ? 1 : 0);
}

}  // namespace

std::size_t format_fixed(double v, int decimals, char* out, std::size_t room, double* denoted) {
  if (!std::isfinite(v) || decimals < 0 || decimals > 9) return 0;
  char* p = out;
  char* const end = out + room;
  const double scale = kPow10[decimals];
  if (std::fabs(v * scale) < kExactInteger) {
    // The same text as printf("%.*f"), "-0.000" for a small negative value included.
    const long long i = scaled_to_nearest(v, scale);
    const unsigned long long a =
        i < 0 ? 0ULL - static_cast<unsigned long long>(i) : static_cast<unsigned long long>(i);
    const unsigned long long div = kPow10Int[decimals];
    const bool negative = std::signbit(v);
    if (negative && !append(p, end, "-", 1)) return 0;
    const auto r = std::to_chars(p, end, a / div);
    if (r.ec != std::errc()) return 0;
    p = r.ptr;
    if (decimals > 0) {
      if (end - p < decimals + 1) return 0;
      *p++ = '.';
      unsigned long long frac = a % div;
      for (int k = decimals - 1; k >= 0; --k) {
        p[k] = static_cast<char>('0' + frac % 10);
        frac /= 10;
      }
      p += decimals;
    }
    if (denoted) *denoted = i == 0 ? (negative ? -0.0 : 0.0) : static_cast<double>(i) / scale;
    return static_cast<std::size_t>(p - out);
  }
  // Beyond 2^53 units of the last decimal (|v| > ~9e10): the exact decimal expansion, read back.
  const auto r = std::to_chars(out, end, v, std::chars_format::fixed, decimals);
  if (r.ec != std::errc()) return 0;
  double back = v;
  if (std::from_chars(out, r.ptr, back).ec != std::errc()) return 0;
  if (denoted) *denoted = back;
  return static_cast<std::size_t>(r.ptr - out);
}

std::size_t format_imu_rows(const ImuSample& s, char* buf, std::size_t size,
                            ImuSample* as_written) {
  ImuSample q = s;
  char* p = buf;
  char* const end = buf + size;
  if (s.has_acc && !append_vec_row(p, end, s.t_us, ",acc,", s.acc, kAccDecimals, &q.acc)) return 0;
  if (s.has_gyr && !append_vec_row(p, end, s.t_us, ",gyr,", s.gyr, kGyrDecimals, &q.gyr)) return 0;
  if (as_written) *as_written = q;
  return static_cast<std::size_t>(p - buf);
}

std::size_t format_mag_row(const MagSample& s, char* buf, std::size_t size, MagSample* as_written) {
  MagSample q = s;
  char* p = buf;
  if (!append_vec_row(p, buf + size, s.t_us, ",mag,", s.mag, kMagDecimals, &q.mag)) return 0;
  if (as_written) *as_written = q;
  return static_cast<std::size_t>(p - buf);
}

std::size_t format_tag_row(const TagRead& r, char* buf, std::size_t size, TagRead* as_written) {
  TagRead q = r;
  char* p = buf;
  char* const end = buf + size;
  bool ok = append_int(p, end, r.t_us) && append(p, end, ",tag,", 5) &&
            append(p, end, r.epc.hex.data(), r.epc.len) && append(p, end, ",", 1);
  // An unknown RSSI (NaN) or antenna (-1) is an empty field.
  if (ok && std::isfinite(r.rssi_dbm))
    ok = append_fixed(p, end, r.rssi_dbm, kRssiDecimals, &q.rssi_dbm);
  ok = ok && append(p, end, ",", 1);
  if (ok && r.antenna >= 0) ok = append_int(p, end, r.antenna);
  if (!ok || !append(p, end, "\n", 1)) return 0;
  if (as_written) *as_written = q;
  return static_cast<std::size_t>(p - buf);
}

std::size_t format_note_row(const Annotation& a, char* buf, std::size_t size) {
  char* p = buf;
  char* const end = buf + size;
  const std::string_view label = a.view();
  if (!append_int(p, end, a.t_us) || !append(p, end, ",evt,", 5) ||
      !append(p, end, label.data(), label.size()) || !append(p, end, ",,\n", 3))
    return 0;
  return static_cast<std::size_t>(p - buf);
}

std::size_t format_temperature_row(int64_t t_us, const char* chip, double celsius, char* buf,
                                   std::size_t size) {
  char* p = buf;
  char* const end = buf + size;
  if (!append_int(p, end, t_us) || !append(p, end, ",tmp,", 5) ||
      !append(p, end, chip, std::strlen(chip)) || !append(p, end, ",", 1) ||
      !append_fixed(p, end, celsius, kCelsiusDecimals, nullptr) || !append(p, end, ",\n", 2))
    return 0;
  return static_cast<std::size_t>(p - buf);
}

std::string recording_header(const std::vector<std::pair<std::string, std::string>>& meta) {
  std::string head = "# hips-recording 1\n";
  for (const auto& kv : meta) head += "# " + kv.first + ": " + kv.second + "\n";
  head += "t_us,kind,v1,v2,v3\n";
  return head;
}

RecordingWriter::~RecordingWriter() { close(); }

bool RecordingWriter::open(const std::string& path,
                           const std::vector<std::pair<std::string, std::string>>& meta,
                           std::string* err) {
  close();
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) {
    if (err) *err = path + ": cannot create: " + std::strerror(errno);
    return false;
  }
  owned_ = true;
  if (!attach(f, meta)) {
    if (err) *err = path + ": write failed: " + std::strerror(errno);
    return false;
  }
  return true;
}

bool RecordingWriter::attach(std::FILE* f,
                             const std::vector<std::pair<std::string, std::string>>& meta) {
  f_ = f;
  failed_ = false;
  rows_ = 0;
  const std::string head = recording_header(meta);
  return put(head.data(), head.size());
}

bool RecordingWriter::put(const char* buf, std::size_t n) {
  if (!f_ || failed_ || n == 0) return false;
  if (std::fwrite(buf, 1, n, f_) != n) {
    failed_ = true;
    return false;
  }
  return true;
}

bool RecordingWriter::put_row(const char* buf, std::size_t n) {
  if (!put(buf, n)) return false;
  ++rows_;
  return true;
}

bool RecordingWriter::write_imu(const ImuSample& s) {
  char buf[kMaxRowBytes];
  return put_row(buf, format_imu_rows(s, buf, sizeof buf, nullptr));
}

bool RecordingWriter::write_mag(const MagSample& s) {
  char buf[kMaxRowBytes];
  return put_row(buf, format_mag_row(s, buf, sizeof buf, nullptr));
}

bool RecordingWriter::write_tag(const TagRead& r) {
  char buf[kMaxRowBytes];
  return put_row(buf, format_tag_row(r, buf, sizeof buf, nullptr));
}

bool RecordingWriter::write_note(const Annotation& a) {
  char buf[kMaxRowBytes];
  return put_row(buf, format_note_row(a, buf, sizeof buf));
}

bool RecordingWriter::flush(bool durable) {
  if (!f_ || failed_) return false;
  if (std::fflush(f_) != 0) {
    failed_ = true;
    return false;
  }
  if (durable && ::fsync(fileno(f_)) != 0 && errno != EINVAL) {
    failed_ = true;
    return false;
  }
  return true;
}

void RecordingWriter::close() {
  if (f_) {
    std::fflush(f_);
    if (owned_) std::fclose(f_);
  }
  f_ = nullptr;
  owned_ = false;
}

ImuSample RecordingWriter::quantize(const ImuSample& s) {
  char buf[kMaxRowBytes];
  ImuSample q = s;
  return format_imu_rows(s, buf, sizeof buf, &q) > 0 ? q : s;
}

MagSample RecordingWriter::quantize(const MagSample& s) {
  char buf[kMaxRowBytes];
  MagSample q = s;
  return format_mag_row(s, buf, sizeof buf, &q) > 0 ? q : s;
}

}  // namespace hips::hal
