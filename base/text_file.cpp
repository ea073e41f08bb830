#include "base/text_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

#include "base/parse.hpp"

namespace hips::base {
namespace {

struct Fd {
  int fd = -1;
  ~Fd() {
    if (fd >= 0) ::close(fd);
  }
};

std::string first_long_line(const std::string& text, std::size_t max_line) {
  std::size_t start = 0;
  long line = 1;
  while (start < text.size()) {
    std::size_t nl = text.find('\n', start);
    if (nl == std::string::npos) nl = text.size();
    if (nl - start > max_line) {
      return std::to_string(line) + ": line longer than " + std::to_string(max_line) + " bytes";
    }
    start = nl + 1;
    ++line;
  }
  return std::string();
}

}  // namespace

bool is_regular_file(const std::string& path, std::string* err) {
  if (path == "-") return true;
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    if (err) *err = path + ": cannot open: " + std::strerror(errno);
    return false;
  }
  if (!S_ISREG(st.st_mode)) {
    if (err) *err = path + ": not a regular file";
    return false;
  }
  return true;
}

void remove_partial_output(const std::string& path) {
  if (path != "-" && is_regular_file(path, nullptr)) std::remove(path.c_str());
}

bool read_text_file(const std::string& path, const TextFileLimits& limits, std::string& text,
                    std::string* err) {
  auto fail = [&](const std::string& why) {
    if (err) *err = path + why;
    return false;
  };
  Fd f;
  // O_NONBLOCK: opening a FIFO must not wait for a writer; a non-regular file is refused below.
  f.fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK | O_NOCTTY);
  if (f.fd < 0) return fail(std::string(": cannot open: ") + std::strerror(errno));
  struct stat st {};
  if (::fstat(f.fd, &st) != 0) return fail(std::string(": cannot stat: ") + std::strerror(errno));
  if (!S_ISREG(st.st_mode)) return fail(": not a regular file");
  if (static_cast<unsigned long long>(st.st_size) > limits.max_bytes) {
    return fail(": " + std::to_string(st.st_size) + " bytes, more than the limit of " +
                std::to_string(limits.max_bytes));
  }
  text.assign(static_cast<std::size_t>(st.st_size), '\0');
  std::size_t got = 0;
  while (got < text.size()) {
    const ssize_t n = ::read(f.fd, &text[got], text.size() - got);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return fail(std::string(": read error: ") + std::strerror(errno));
    if (n == 0) break;  // the file shrank while being read
    got += static_cast<std::size_t>(n);
  }
  text.resize(got);
  if (text.size() >= 3 && strip_bom(text).size() + 3 == text.size()) text.erase(0, 3);
  if (const std::string bad = first_long_line(text, limits.max_line); !bad.empty())
    return fail(":" + bad);
  return true;
}

}  // namespace hips::base
