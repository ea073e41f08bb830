// Every seed of fuzz/corpus/<target>/ and every kept crash of fuzz/regressions/<target>/ run
// through the fuzz target functions, built by GCC like the rest of the project: a regression
// found by the clang fuzz build is replayed by every ctest run. A broken invariant aborts (the
// fuzz targets call fuzz::fail), which fails the test.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "firmware/app/config.hpp"
#include "firmware/calibration/calibration_file.hpp"
#include "fuzz/fuzz_targets.hpp"
#include "hal/playback/recording_reader.hpp"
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
  const bool trace = std::getenv("HIPS_FAULTS_TRACE") != nullptr;
  const std::string trace_path = std::string(HIPS_BINARY_DIR) + "/faults_last_mutated_input";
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
        // The input about to run is left on disk: if it aborts the test, it is the reproducer.
        if (trace) write_file(trace_path, m);
        t.fn(reinterpret_cast<const uint8_t*>(m.data()), m.size());
        ++runs;
      }
    }
  }
  EXPECT_GT(runs, 1000);
}

// Findings of the `recording` fuzz target in hal/playback/recording_reader.cpp (the "no
// column line" branch of read_header(), fixed): (a) a NUL byte in the first data row, or (b) a
// row longer than the 512-byte line buffer, was taken for "the file ends mid-row" (the summary
// then reported a power cut) and, in (b), the rest of the overlong row was read as a new row.
hal::RecordingStats read_all(const std::string& path) {
  hal::RecordingReader r(path, nullptr);
  hal::InputEvent e;
  while (r.next(e)) {
  }
  return r.stats();
}

TEST(FuzzRegressions, RecordingNulInFirstRowWithoutColumnLineIsNotAPowerCut) {
  const std::string f = std::string(HIPS_SOURCE_DIR) +
                        "/fuzz/regressions/recording/nul_in_first_row_without_column_line";
  const hal::RecordingStats s = read_all(f);
  EXPECT_FALSE(s.truncated_last_line);
  EXPECT_EQ(s.rows_bad, 1);
  EXPECT_EQ(s.rows_ok, 1);
}

TEST(FuzzRegressions, RecordingOverlongFirstRowWithoutColumnLineIsOneBadRow) {
  const std::string f = std::string(HIPS_SOURCE_DIR) +
                        "/fuzz/regressions/recording/overlong_first_row_without_column_line";
  const hal::RecordingStats s = read_all(f);
  EXPECT_FALSE(s.truncated_last_line);
  EXPECT_EQ(s.rows_bad, 1);
  EXPECT_EQ(s.rows_ok, 1) << "the tail of the overlong row was accepted as a row";
}

// Findings in toml++ 3.3.0 (Debian 12), reached through app::load_config and
// calibration::parse_calibration (inputs in fuzz/regressions/{config,calibration}/): a table header
// whose key does not start with a key character ("[\bwalker]", "[[[1]]]"), a '}' where an
// array expects a value ("a = [}]"), both broken TOML_ASSERT_ASSUMEs (an abort in Debug,
// undefined behaviour with NDEBUG), and a non-ASCII code point where whitespace may stand
// (TOML_UNREACHABLE). base/toml.hpp turns the library's checks into
// exceptions and toml_guard.hpp refuses non-ASCII text: each is an error naming the file.
TEST(FuzzRegressions, ConfigToml330FindingsAreErrors) {
  for (const auto& f : files_in(fs::path(HIPS_SOURCE_DIR) / "fuzz/regressions/config")) {
    SCOPED_TRACE(f);
    app::Config cfg;
    std::string err;
    EXPECT_FALSE(app::load_config(f, cfg, &err));
    EXPECT_FALSE(err.empty());
  }
}

TEST(FuzzRegressions, CalibrationToml330FindingsAreErrors) {
  for (const auto& f : files_in(fs::path(HIPS_SOURCE_DIR) / "fuzz/regressions/calibration")) {
    SCOPED_TRACE(f);
    calibration::Calibration c;
    std::string err;
    EXPECT_FALSE(calibration::parse_calibration(read_file(f), "cal.toml", &c, &err));
    EXPECT_FALSE(err.empty());
  }
}

}  // namespace
}  // namespace hips::faults
