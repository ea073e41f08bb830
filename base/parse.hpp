// Checked number parsing (std::from_chars: the whole field, no locale, no silent truncation)
// and a bounded line reader that accepts a UTF-8 byte-order mark at the start of a file.
#pragma once

#include <cstddef>
#include <cstdint>
#include <istream>
#include <string>
#include <string_view>
#include <vector>

namespace hips::base {

/// A finite number filling all of `s` (an optional leading '+' is allowed). False otherwise.
bool parse_double(std::string_view s, double& out);
/// A decimal integer filling all of `s` (optional leading '+'); false on overflow.
bool parse_int64(std::string_view s, int64_t& out);
/// Splits "a,b,c" into finite numbers; false unless every field is one.
bool parse_number_list(std::string_view s, std::vector<double>& out);

/// Splits "HOST:PORT" or "[V6ADDR]:PORT" and checks the port is 1..65535 (ranges::kPort).
/// False with *err saying why (the text quoted, at most a few dozen characters).
bool parse_host_port(std::string_view text, std::string& host, uint16_t& port, std::string* err);

/// `s` without a leading UTF-8 byte-order mark (EF BB BF), which Excel's "CSV UTF-8" writes.
std::string_view strip_bom(std::string_view s);
/// `s` without leading/trailing spaces, tabs and a trailing CR.
std::string_view trim(std::string_view s);

/// Calls on_field(index, field) for each comma-separated field of `line`, trimmed (no quoting:
/// the project's CSV formats have none); returns the number of fields. Allocates nothing.
template <class OnField>
std::size_t for_each_field(std::string_view line, OnField&& on_field) {
  std::size_t n = 0, start = 0;
  for (;;) {
    const std::size_t comma = line.find(',', start);
    on_field(n++, trim(line.substr(start, comma == std::string_view::npos ? std::string_view::npos
                                                                          : comma - start)));
    if (comma == std::string_view::npos) return n;
    start = comma + 1;
  }
}

/// A field for an error message: quoted, at most `max` characters of it, non-printable bytes
/// shown as '?', and the full length when it was cut ("'abc...' (10485760 bytes)").
std::string quote(std::string_view s, std::size_t max = 40);

/// Cuts a message (e.g. a library's parse error quoting the input) to at most `max` bytes,
/// marking the cut, so a huge bad field is never echoed whole.
void clip_message(std::string& msg, std::size_t max = 200);

/// Reads lines of at most `max_line` bytes; a longer line is reported (too_long()), not stored.
/// The first line loses a UTF-8 BOM; every line loses a trailing CR.
class LineReader {
 public:
  LineReader(std::istream& in, std::size_t max_line);
  /// The next line (valid until the next call). False at the end of the input.
  bool next(std::string_view& line);
  /// True when the line last returned was longer than the limit (it is then empty).
  bool too_long() const { return too_long_; }
  long line_no() const { return line_no_; }
  std::size_t max_line() const { return buf_.size() - 1; }
  /// True when the input failed for another reason than its end (a read error).
  bool read_error() const { return in_.bad(); }

 private:
  std::istream& in_;
  std::string buf_;
  long line_no_ = 0;
  bool too_long_ = false;
};

}  // namespace hips::base
