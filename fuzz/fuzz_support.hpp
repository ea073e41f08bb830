// Shared helpers of the fuzz targets (fuzz/targets/*.cpp). The targets are plain functions so
// that the same code runs under libFuzzer (clang, fuzz/entry.cpp) and in the GCC unit tests of
// tests/faults, which replay every seed and every kept regression input.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace hips::fuzz {

/// A broken invariant: prints "fuzz invariant failed: <target>: <what>" and aborts, so that
/// libFuzzer keeps the input as a crash and a unit test replaying it fails loudly.
[[noreturn]] void fail(const char* target, const char* what);

/// Aborts with `what` unless `cond` holds.
inline void check(bool cond, const char* target, const char* what) {
  if (!cond) fail(target, what);
}

/// An anonymous in-memory file (memfd) holding the latest input, reachable by a path
/// (/proc/self/fd/N) for the parsers that only take a path. One per process, reused.
class InputFile {
 public:
  /// Replaces the content; false if the memfd cannot be created or written.
  bool write(const uint8_t* data, std::size_t size);
  const std::string& path() const { return path_; }
  static InputFile& instance();

 private:
  int fd_ = -1;
  std::string path_;
};

/// True when every character is an upper-case hex digit and the length is 1..124 (an Epc).
bool valid_epc_hex(std::string_view s);

/// Deterministic pseudo-random numbers drawn from the input (split points, idle calls).
class Splitter {
 public:
  explicit Splitter(uint32_t seed) : s_(seed * 2654435761u + 0x9E3779B9u) {}
  uint32_t next() {
    s_ ^= s_ << 13;
    s_ ^= s_ >> 17;
    s_ ^= s_ << 5;
    return s_;
  }

 private:
  uint32_t s_;
};

}  // namespace hips::fuzz
