#include "base/text_writer.hpp"

#include <charconv>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <system_error>

namespace hips::base {

TextWriter::TextWriter(char* buf, std::size_t cap) : buf_(buf), cap_(cap) {
  if (cap_ > 0)
    buf_[0] = '\0';
  else
    ok_ = false;
}

void TextWriter::advance_to(char* p) {
  len_ = static_cast<std::size_t>(p - buf_);
  buf_[len_] = '\0';
}

void TextWriter::truncate(std::size_t size) {
  if (size >= len_ || cap_ == 0) return;
  len_ = size;
  buf_[len_] = '\0';
}

TextWriter& TextWriter::put(std::string_view s) {
  if (!ok_) return *this;
  if (s.size() > static_cast<std::size_t>(room_end() - room_begin())) {
    ok_ = false;
    return *this;
  }
  std::memcpy(room_begin(), s.data(), s.size());
  advance_to(room_begin() + s.size());
  return *this;
}

TextWriter& TextWriter::put(char c) { return put(std::string_view(&c, 1)); }

TextWriter& TextWriter::integer(long long v, int min_width) {
  char tmp[24];
  const auto r = std::to_chars(tmp, tmp + sizeof tmp, v);
  std::string_view digits(tmp, static_cast<std::size_t>(r.ptr - tmp));
  if (!digits.empty() && digits.front() == '-') {
    put('-');
    digits.remove_prefix(1);
  }
  for (int i = static_cast<int>(digits.size()); i < min_width; ++i) put('0');
  return put(digits);
}

TextWriter& TextWriter::hex(unsigned long long v, int min_width) {
  char tmp[20];
  const auto r = std::to_chars(tmp, tmp + sizeof tmp, v, 16);
  for (char* p = tmp; p < r.ptr; ++p)
    if (*p >= 'a' && *p <= 'f') *p = static_cast<char>(*p - 'a' + 'A');
  for (int i = static_cast<int>(r.ptr - tmp); i < min_width; ++i) put('0');
  return put(std::string_view(tmp, static_cast<std::size_t>(r.ptr - tmp)));
}

TextWriter& TextWriter::fixed(double v, int decimals) {
  if (!ok_) return *this;
  const auto r = std::to_chars(room_begin(), room_end(), v, std::chars_format::fixed, decimals);
  if (r.ec != std::errc()) {
    ok_ = false;
    return *this;
  }
  advance_to(r.ptr);
  return *this;
}

TextWriter& TextWriter::shortest(double v) {
  if (!ok_) return *this;
  const auto r = std::to_chars(room_begin(), room_end(), v);
  if (r.ec != std::errc()) {
    ok_ = false;
    return *this;
  }
  advance_to(r.ptr);
  return *this;
}

std::string format_string(const char* fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  va_list again;
  va_copy(again, ap);
  const int n = std::vsnprintf(nullptr, 0, fmt, ap);
  va_end(ap);
  std::string out;
  if (n > 0) {
    out.resize(static_cast<std::size_t>(n) + 1);
    const int m = std::vsnprintf(&out[0], out.size(), fmt, again);
    out.resize(m == n ? static_cast<std::size_t>(n) : 0);
  }
  va_end(again);
  return out;
}

}  // namespace hips::base
