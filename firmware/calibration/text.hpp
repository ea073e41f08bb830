// printf-style formatting into std::string (messages and summaries of the calibration tools).
#pragma once

#include <cstdarg>
#include <cstdio>
#include <string>

namespace hips::calib {

__attribute__((format(printf, 1, 2))) inline std::string strf(const char* f, ...) {
  char buf[512];
  va_list ap;
  va_start(ap, f);
  const int n = std::vsnprintf(buf, sizeof buf, f, ap);
  va_end(ap);
  return n < 0 ? std::string() : std::string(buf);
}

}  // namespace hips::calib
