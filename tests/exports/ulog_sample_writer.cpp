// Writes the sample ULog (tests/exports/ulog_sample.hpp) for the pyulog cross-check.
#include <cstdio>

#include "tests/exports/ulog_sample.hpp"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: ulog_sample_writer OUT.ulg\n");
    return 2;
  }
  std::string err;
  if (!hips::test::write_ulog_sample(argv[1], err)) {
    std::fprintf(stderr, "error: %s\n", err.empty() ? "write failed" : err.c_str());
    return 1;
  }
  return 0;
}
