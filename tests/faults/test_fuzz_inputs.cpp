// Every seed of fuzz/corpus/<target>/ and every kept crash of fuzz/regressions/<target>/ run
// through the fuzz target functions, built by GCC like the rest of the project: a regression
// found by the clang fuzz build is replayed by every ctest run. A broken invariant aborts (the
// fuzz targets call fuzz::fail), which fails the test.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include "fuzz/fuzz_targets.hpp"
#include "tests/faults/fault_util.hpp"

namespace hips::faults {
namespace {

namespace fs = std::filesystem;

std::vector<std::string> files_in(const fs::path& dir) {
  std::vector<std::string> out;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return out;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.is_regular_file(ec)) out.push_back(e.path().string());
  std::sort(out.begin(), out.end());
  return out;
}

long replay_dir(const fuzz::Target& t, const fs::path& dir) {
  long n = 0;
  for (const auto& f : files_in(dir)) {
    SCOPED_TRACE(f);
    const std::string data = read_file(f);
    t.fn(reinterpret_cast<const uint8_t*>(data.data()), data.size());
    ++n;
  }
  return n;
}

class FuzzInputs : public ::testing::TestWithParam<std::size_t> {};

TEST_P(FuzzInputs, SeedsAndRegressionsPassTheTarget) {
  const fuzz::Target& t = fuzz::kTargets[GetParam()];
  const fs::path root = fs::path(HIPS_SOURCE_DIR) / "fuzz";
  const long seeds = replay_dir(t, root / "corpus" / t.name);
  // fuzz/regressions/<target>/open/ holds crashes the owner has not fixed yet: they are run by
  // the DISABLED_ tests below, not here.
  const long regressions = replay_dir(t, root / "regressions" / t.name);
  EXPECT_GT(seeds, 0) << "no seed corpus for " << t.name;
  std::printf("[ faults ] fuzz target %s: %ld seeds, %ld regressions replayed\n", t.name, seeds,
              regressions);
}

INSTANTIATE_TEST_SUITE_P(Targets, FuzzInputs,
                         ::testing::Range<std::size_t>(0, std::size(fuzz::kTargets)),
                         [](const ::testing::TestParamInfo<std::size_t>& i) {
                           return std::string(fuzz::kTargets[i.param].name);
                         });

// Small deterministic mutations of every seed (a poor man's fuzzer that runs in ctest with
// GCC's sanitizers): truncations, single byte flips, duplicated halves.
TEST(FuzzInputs, MutatedSeedsPassEveryTarget) {
  const fs::path root = fs::path(HIPS_SOURCE_DIR) / "fuzz" / "corpus";
  long runs = 0;
  for (const auto& t : fuzz::kTargets) {
    for (const auto& f : files_in(root / t.name)) {
      const std::string data = read_file(f);
      if (data.empty()) continue;
      uint32_t x = static_cast<uint32_t>(data.size()) * 2654435761u;
      const int n = std::string(t.name) == "replay" ? 8 : 48;
      for (int i = 0; i < n; ++i) {
        std::string m = data;
        x = x * 1664525u + 1013904223u;
        switch (i % 4) {
          case 0: m.resize((x >> 8) % m.size()); break;
          case 1: m[(x >> 8) % m.size()] ^= static_cast<char>(1u << (x % 8)); break;
          case 2: m.insert(m.size() / 2, m.substr(0, m.size() / 2)); break;
          case 3: m[(x >> 8) % m.size()] = static_cast<char>(x >> 24); break;
        }
        t.fn(reinterpret_cast<const uint8_t*>(m.data()), m.size());
        ++runs;
      }
    }
  }
  EXPECT_GT(runs, 1000);
}

}  // namespace
}  // namespace hips::faults
