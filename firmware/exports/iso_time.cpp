#include "firmware/exports/iso_time.hpp"

#include <time.h>

#include "base/text_writer.hpp"

namespace hips::exports {
namespace {

// Proleptic Gregorian calendar <-> days since 1970-01-01, by counting 400-year eras
// (146097 days each) from 0000-03-01 so that the leap day falls at the end of a year.
int64_t days_from_civil(int64_t y, int64_t m, int64_t d) {
  y -= m <= 2 ? 1 : 0;
  const int64_t era = (y >= 0 ? y : y - 399) / 400;
  const int64_t yoe = y - era * 400;
  const int64_t doy = (153 * (m > 2 ? m - 3 : m + 9) + 2) / 5 + d - 1;
  const int64_t doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
  return era * 146097 + doe - 719468;
}

void civil_from_days(int64_t z, int64_t& y, int64_t& m, int64_t& d) {
  z += 719468;
  const int64_t era = (z >= 0 ? z : z - 146096) / 146097;
  const int64_t doe = z - era * 146097;
  const int64_t yoe = (doe - doe / 1460 + doe / 36524 - doe / 146096) / 365;
  const int64_t doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
  const int64_t mp = (5 * doy + 2) / 153;
  d = doy - (153 * mp + 2) / 5 + 1;
  m = mp < 10 ? mp + 3 : mp - 9;
  y = yoe + era * 400 + (m <= 2 ? 1 : 0);
}

int64_t floor_div(int64_t a, int64_t b) {
  return a / b - ((a % b != 0 && ((a < 0) != (b < 0))) ? 1 : 0);
}

bool digits(std::string_view s, std::size_t pos, std::size_t n, int64_t& v) {
  if (pos + n > s.size()) return false;
  v = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const char c = s[pos + i];
    if (c < '0' || c > '9') return false;
    v = v * 10 + (c - '0');
  }
  return true;
}

}  // namespace

std::size_t format_iso8601_utc(int64_t unix_us, int decimals, char* buf, std::size_t cap) {
  if (decimals < 0) decimals = 0;
  if (decimals > 6) decimals = 6;
  const int64_t secs = floor_div(unix_us, 1000000);
  // unix_us - secs * 1e6 would overflow at INT64_MIN (found by tests/faults WriterExtremes).
  const int64_t frac_us = unix_us % 1000000 < 0 ? unix_us % 1000000 + 1000000 : unix_us % 1000000;
  const int64_t days = floor_div(secs, 86400);
  const int64_t sod = secs - days * 86400;
  int64_t y = 0, mo = 0, d = 0;
  civil_from_days(days, y, mo, d);
  base::TextWriter w(buf, cap);
  w.integer(y, 4).put('-').integer(mo, 2).put('-').integer(d, 2).put('T');
  w.integer(sod / 3600, 2).put(':').integer((sod / 60) % 60, 2).put(':').integer(sod % 60, 2);
  if (decimals > 0) {
    int64_t div = 1;
    for (int i = decimals; i < 6; ++i) div *= 10;
    w.put('.').integer(frac_us / div, decimals);
  }
  w.put('Z');
  return w.ok() ? w.size() : 0;
}

namespace {

struct CivilTime {
  int64_t year = 0, month = 0, day = 0, hour = 0, minute = 0, second = 0;
};

// "YYYY-MM-DDThh:mm:ss" (T also t or a space), each field in its calendar range (a leap
// second allowed).
bool parse_date_time(std::string_view s, CivilTime& c) {
  struct Field {
    std::size_t pos, len;
    int64_t* value;
  };
  const Field fields[] = {{0, 4, &c.year},  {5, 2, &c.month},   {8, 2, &c.day},
                          {11, 2, &c.hour}, {14, 2, &c.minute}, {17, 2, &c.second}};
  if (s.size() < 19) return false;
  for (const Field& f : fields) {
    if (!digits(s, f.pos, f.len, *f.value)) return false;
  }
  const bool separators = s[4] == '-' && s[7] == '-' && s[13] == ':' && s[16] == ':' &&
                          (s[10] == 'T' || s[10] == 't' || s[10] == ' ');
  return separators && c.month >= 1 && c.month <= 12 && c.day >= 1 && c.day <= 31 && c.hour <= 23 &&
         c.minute <= 59 && c.second <= 60;
}

// Optional ".digits" at pos (at least one digit; those past microseconds are dropped).
bool parse_fraction(std::string_view s, std::size_t& pos, int64_t& frac_us) {
  frac_us = 0;
  if (pos >= s.size() || s[pos] != '.') return true;
  ++pos;
  int64_t scale = 100000;
  std::size_t n_digits = 0;
  while (pos < s.size() && s[pos] >= '0' && s[pos] <= '9') {
    frac_us += (s[pos] - '0') * scale;
    scale /= 10;
    ++pos;
    ++n_digits;
  }
  return n_digits > 0;
}

// "Z" or "+hh:mm" / "-hh:mm" at pos: required (a time without a zone is ambiguous).
bool parse_zone(std::string_view s, std::size_t& pos, int64_t& offset_s) {
  offset_s = 0;
  if (pos >= s.size()) return false;
  if (s[pos] == 'Z' || s[pos] == 'z') {
    ++pos;
    return true;
  }
  if (s[pos] != '+' && s[pos] != '-') return false;
  int64_t oh, om;
  if (!digits(s, pos + 1, 2, oh) || pos + 3 >= s.size() || s[pos + 3] != ':' ||
      !digits(s, pos + 4, 2, om)) {
    return false;
  }
  offset_s = (oh * 3600 + om * 60) * (s[pos] == '+' ? 1 : -1);
  pos += 6;
  return true;
}

}  // namespace

bool parse_iso8601_utc(std::string_view s, int64_t& unix_us) {
  CivilTime c;
  if (!parse_date_time(s, c)) return false;
  std::size_t pos = 19;
  int64_t frac_us = 0, offset_s = 0;
  if (!parse_fraction(s, pos, frac_us) || !parse_zone(s, pos, offset_s) || pos != s.size())
    return false;
  const int64_t secs = days_from_civil(c.year, c.month, c.day) * 86400 + c.hour * 3600 +
                       c.minute * 60 + c.second - offset_s;
  unix_us = secs * 1000000 + frac_us;
  return true;
}

int64_t utc_now_us() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1000000 + ts.tv_nsec / 1000;
}

int64_t monotonic_now_us() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1000000 + ts.tv_nsec / 1000;
}

}  // namespace hips::exports
