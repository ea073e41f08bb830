// The one audited way to format text into a fixed buffer: every piece goes through
// std::to_chars with the room checked, so nothing is written past the buffer and a text that
// does not fit is reported (ok() false), never truncated silently or read past its end.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace hips::base {

class TextWriter {
 public:
  /// Writes into buf[0, cap); the text stays NUL-terminated (so it holds at most cap - 1 chars).
  TextWriter(char* buf, std::size_t cap);
  template <std::size_t N>
  explicit TextWriter(char (&buf)[N]) : TextWriter(buf, N) {}

  TextWriter& put(std::string_view s);
  TextWriter& put(char c);
  /// Decimal integer; zero-padded to at least min_width digits (sign not counted).
  TextWriter& integer(long long v, int min_width = 0);
  /// Hexadecimal, upper case, zero-padded to at least min_width digits.
  TextWriter& hex(unsigned long long v, int min_width = 0);
  /// Fixed-point with `decimals` digits after the point (as printf "%.Nf"); nan/inf as to_chars.
  TextWriter& fixed(double v, int decimals);
  /// The shortest text that reads back as the same double (round trip).
  TextWriter& shortest(double v);

  bool ok() const { return ok_; }
  std::size_t size() const { return len_; }
  const char* data() const { return buf_; }
  std::string_view view() const { return {buf_, len_}; }
  /// Undoes everything after `size` (for an optional part that did not fit).
  void truncate(std::size_t size);
  /// Marks the text as not fitting (a caller's own check failed).
  void fail() { ok_ = false; }

 private:
  char* room_begin() { return buf_ + len_; }
  char* room_end() { return buf_ + (cap_ > 0 ? cap_ - 1 : 0); }
  void advance_to(char* p);

  char* buf_;
  std::size_t cap_;
  std::size_t len_ = 0;
  bool ok_ = true;
};

/// printf-style text of any length for messages and summaries (not for the loop: it allocates).
/// The length is measured first, so nothing is cut; an encoding error gives "".
__attribute__((format(printf, 1, 2))) std::string format_string(const char* fmt, ...);

}  // namespace hips::base
