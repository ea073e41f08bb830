// Helpers shared by the reader tests: hex vectors and draining a codec.
#pragma once

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "drivers/rfid/reader_codec.hpp"

namespace hips::drivers::rfid::test {

/// "FF 00 03 1d0c" -> bytes (spaces optional, case-insensitive). Throws on a bad digit, which
/// only a typo in a test can cause.
inline std::vector<uint8_t> hex(const std::string& text) {
  std::vector<uint8_t> out;
  int hi = -1;
  for (char ch : text) {
    if (std::isspace(static_cast<unsigned char>(ch))) continue;
    int v = 0;
    if (ch >= '0' && ch <= '9')
      v = ch - '0';
    else if (ch >= 'a' && ch <= 'f')
      v = ch - 'a' + 10;
    else if (ch >= 'A' && ch <= 'F')
      v = ch - 'A' + 10;
    else
      throw std::invalid_argument("bad hex digit in test vector: " + text);
    if (hi < 0) {
      hi = v;
    } else {
      out.push_back(static_cast<uint8_t>(hi * 16 + v));
      hi = -1;
    }
  }
  if (hi >= 0) throw std::invalid_argument("odd number of hex digits: " + text);
  return out;
}

inline std::vector<uint8_t> bytes_of(const Command& c) {
  return std::vector<uint8_t>(c.bytes.begin(), c.bytes.begin() + c.len);
}

inline std::vector<uint8_t> ascii(const std::string& s) {
  return std::vector<uint8_t>(s.begin(), s.end());
}

/// Feeds all bytes (in chunks of `chunk`, 0 = all at once), collecting every event.
inline std::vector<ReaderEvent> decode_all(ReaderCodec& codec, const std::vector<uint8_t>& data,
                                           std::size_t chunk = 0, bool idle_at_end = true) {
  std::vector<ReaderEvent> events;
  ReaderEvent ev;
  std::size_t off = 0;
  if (chunk == 0) chunk = data.size() > 0 ? data.size() : 1;
  while (off < data.size()) {
    std::size_t n = std::min(chunk, data.size() - off);
    while (n > 0) {
      const std::size_t k = codec.feed(data.data() + off, n);
      off += k;
      n -= k;
      while (codec.next(ev)) events.push_back(ev);
      if (k == 0) break;
    }
  }
  if (idle_at_end) {
    codec.on_idle();
    while (codec.next(ev)) events.push_back(ev);
  }
  return events;
}

inline std::vector<ReaderEvent> tags_of(const std::vector<ReaderEvent>& evs) {
  std::vector<ReaderEvent> out;
  for (const auto& e : evs)
    if (e.kind == EventKind::kTag) out.push_back(e);
  return out;
}

}  // namespace hips::drivers::rfid::test
