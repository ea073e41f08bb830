#include "base/parse.hpp"

#include <charconv>
#include <cmath>
#include <limits>
#include <system_error>

namespace hips::base {

namespace {

/// A plain decimal ("-12.345": digits, then optionally '.' and digits; at most 15 digits): the
/// digits as an integer divided by a power of ten. Both are exact doubles (below 2^53 and
/// 1e22), so the one division rounds correctly and gives the double from_chars gives (Clinger's
/// fast path), at a fraction of its cost. False for any other text (from_chars decides).
bool parse_plain_decimal(std::string_view s, double& out) {
  static constexpr double kPow10[] = {1e0, 1e1, 1e2,  1e3,  1e4,  1e5,  1e6,  1e7,
                                      1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15};
  const bool negative = !s.empty() && s.front() == '-';
  std::size_t i = negative ? 1 : 0;
  uint64_t mantissa = 0;
  int digits = 0, decimals = 0, before_point = -1;
  for (; i < s.size(); ++i) {
    const char c = s[i];
    if (c == '.' && before_point < 0 && digits > 0) {
      before_point = digits;
    } else if (c >= '0' && c <= '9' && digits < 15) {
      mantissa = mantissa * 10 + static_cast<uint64_t>(c - '0');
      ++digits;
      if (before_point >= 0) ++decimals;
    } else {
      return false;
    }
  }
  if (digits == 0 || (before_point >= 0 && decimals == 0)) return false;
  const double v = static_cast<double>(mantissa) / kPow10[decimals];
  out = negative ? -v : v;
  return true;
}

}  // namespace

bool parse_double(std::string_view s, double& out) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  if (s.empty() || s.front() == '+' || s.front() == ' ') return false;
  if (parse_plain_decimal(s, out)) return true;
  double v = 0.0;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  if (r.ec != std::errc() || r.ptr != s.data() + s.size() || !std::isfinite(v)) return false;
  out = v;
  return true;
}

bool parse_int64(std::string_view s, int64_t& out) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  if (s.empty() || s.front() == '+') return false;
  int64_t v = 0;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  if (r.ec != std::errc() || r.ptr != s.data() + s.size()) return false;
  out = v;
  return true;
}

bool parse_number_list(std::string_view s, std::vector<double>& out) {
  out.clear();
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = s.find(',', start);
    double v = 0.0;
    if (!parse_double(s.substr(start, comma == std::string_view::npos ? std::string_view::npos
                                                                      : comma - start),
                      v))
      return false;
    out.push_back(v);
    if (comma == std::string_view::npos) return true;
    start = comma + 1;
  }
}

bool parse_host_port(std::string_view text, std::string& host, uint16_t& port, std::string* err) {
  std::string_view h, p;
  if (!text.empty() && text.front() == '[') {
    const std::size_t close = text.find(']');
    if (close == std::string_view::npos || close + 1 >= text.size() || text[close + 1] != ':') {
      if (err) *err = "address " + quote(text) + ": expected [V6ADDR]:PORT";
      return false;
    }
    h = text.substr(1, close - 1);
    p = text.substr(close + 2);
  } else {
    const std::size_t colon = text.rfind(':');
    if (colon == std::string_view::npos || colon == 0) {
      if (err) *err = "address " + quote(text) + ": expected HOST:PORT";
      return false;
    }
    h = text.substr(0, colon);
    p = text.substr(colon + 1);
  }
  int64_t v = 0;
  if (!parse_int64(p, v) || v < 1 || v > 65535) {
    if (err) *err = "address " + quote(text) + ": port " + quote(p) + " is not in 1..65535";
    return false;
  }
  host = std::string(h);
  port = static_cast<uint16_t>(v);
  return true;
}

std::string_view strip_bom(std::string_view s) {
  if (s.size() >= 3 && s.substr(0, 3) == "\xEF\xBB\xBF") s.remove_prefix(3);
  return s;
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r'))
    s.remove_suffix(1);
  return s;
}

std::string quote(std::string_view s, std::size_t max) {
  std::string q = "'";
  const std::size_t n = s.size() < max ? s.size() : max;
  for (std::size_t i = 0; i < n; ++i) {
    const auto c = static_cast<unsigned char>(s[i]);
    q += (c >= 0x20 && c < 0x7F) ? static_cast<char>(c) : '?';
  }
  if (n < s.size()) return q + "...' (" + std::to_string(s.size()) + " bytes)";
  return q + "'";
}

void clip_message(std::string& msg, std::size_t max) {
  if (msg.size() <= max) return;
  msg.resize(max > 3 ? max - 3 : 0);
  msg += "...";
}

LineReader::LineReader(std::istream& in, std::size_t max_line)
    : in_(in), buf_(max_line + 1, '\0') {}

bool LineReader::next(std::string_view& line) {
  too_long_ = false;
  in_.getline(buf_.data(), static_cast<std::streamsize>(buf_.size()));
  const auto got = static_cast<std::size_t>(in_.gcount());
  if (in_.bad()) return false;
  if (in_.fail()) {
    if (in_.eof()) return false;  // nothing left
    // The buffer filled before the newline: a line over the limit, skipped to its end.
    in_.clear();
    in_.ignore(std::numeric_limits<std::streamsize>::max(), '\n');
    too_long_ = true;
    ++line_no_;
    line = std::string_view();
    return true;
  }
  // gcount counts the newline getline extracted; a last line without one ends at EOF.
  std::string_view l(buf_.data(), in_.eof() ? got : got - 1);
  ++line_no_;
  if (line_no_ == 1) l = strip_bom(l);
  if (!l.empty() && l.back() == '\r') l.remove_suffix(1);
  line = l;
  return true;
}

}  // namespace hips::base
