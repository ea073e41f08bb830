#include "fuzz/fuzz_support.hpp"

#include <sys/mman.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>

namespace hips::fuzz {

void fail(const char* target, const char* what) {
  std::fprintf(stderr, "fuzz invariant failed: %s: %s\n", target, what);
  std::fflush(stderr);
  std::abort();
}

InputFile& InputFile::instance() {
  static InputFile f;
  return f;
}

bool InputFile::write(const uint8_t* data, std::size_t size) {
  if (fd_ < 0) {
    fd_ = memfd_create("hips-fuzz-input", 0);
    if (fd_ < 0) return false;
    path_ = "/proc/self/fd/" + std::to_string(fd_);
  }
  if (ftruncate(fd_, 0) != 0) return false;
  std::size_t done = 0;
  while (done < size) {
    const ssize_t n = pwrite(fd_, data + done, size - done, static_cast<off_t>(done));
    if (n <= 0) return false;
    done += static_cast<std::size_t>(n);
  }
  return true;
}

bool valid_epc_hex(std::string_view s) {
  if (s.empty() || s.size() > 124) return false;
  for (char c : s)
    if (!((c >= '0' && c <= '9') || (c >= 'A' && c <= 'F'))) return false;
  return true;
}

}  // namespace hips::fuzz
