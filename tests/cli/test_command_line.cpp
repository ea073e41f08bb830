// base::CommandLine, the parser every subcommand uses: what it accepts, how it refuses, and the
// stdin copy of the commands that read their input twice.
#include <gtest/gtest.h>

#include <sys/stat.h>
#include <cstdio>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

#include "base/command_line.hpp"
#include "tests/support/scratch.hpp"

namespace hips::base {
namespace {

/// Runs a parser declared by `declare` on `args`; its exit code (nullopt: go on), stderr in *err.
template <typename Declare>
std::optional<int> parse(std::vector<std::string> args, Declare& declare, std::string* err) {
  CommandLine cl("demo", "A demonstration command.");
  declare(cl);
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  ::testing::internal::CaptureStderr();
  const std::optional<int> rc = cl.parse(static_cast<int>(argv.size()), argv.data());
  *err = ::testing::internal::GetCapturedStderr();
  return rc;
}

/// FILE and --step-k K, the declaration most tests use.
struct FileAndK {
  std::string file;
  double k = 0.0;
  void operator()(CommandLine& cl) {
    cl.input("FILE", file, "the input");
    cl.number("--step-k", k, ranges::kStepK, "the step constant");
  }
};

TEST(CommandLine, TakesAFileANumberAndAFlag) {
  std::string err;
  FileAndK fk;
  bool quiet = false;
  const auto declare = [&](CommandLine& cl) {
    fk(cl);
    cl.flag("-q,--quiet", quiet, "quiet");
  };
  EXPECT_EQ(parse({"demo", "in.csv", "--step-k=0.5", "-q"}, declare, &err), std::nullopt) << err;
  EXPECT_EQ(fk.file, "in.csv");
  EXPECT_EQ(fk.k, 0.5);
  EXPECT_TRUE(quiet);
  EXPECT_EQ(parse({"demo", "-", "--step-k", "0.4"}, declare, &err), std::nullopt) << err;
  EXPECT_EQ(input_path(fk.file), "/dev/stdin");
}

TEST(CommandLine, ANumberOutsideItsRangeIsAUsageErrorNamingTheRange) {
  std::string err;
  FileAndK declare;
  EXPECT_EQ(parse({"demo", "in.csv", "--step-k", "3"}, declare, &err), kExitUsage);
  EXPECT_EQ(err.rfind("hips demo: --step-k: ", 0), 0u) << err;
  EXPECT_NE(err.find("(0, 2]"), std::string::npos) << err;
  EXPECT_NE(err.find("Run 'hips demo --help' for the options."), std::string::npos) << err;
  EXPECT_EQ(parse({"demo", "in.csv", "--step-k", "nan"}, declare, &err), kExitUsage);
  EXPECT_EQ(parse({"demo", "in.csv", "--step-k", "0.5x"}, declare, &err), kExitUsage);
}

TEST(CommandLine, AnUnknownOptionIsNamedBeforeAMissingArgument) {
  std::string file, err;
  const auto declare = [&](CommandLine& cl) { cl.input("FILE", file, "the input"); };
  EXPECT_EQ(parse({"demo", "--colour"}, declare, &err), kExitUsage);
  EXPECT_EQ(err.rfind("hips demo: unknown option '--colour'\n", 0), 0u) << err;
  EXPECT_EQ(parse({"demo"}, declare, &err), kExitUsage);
  EXPECT_EQ(err.rfind("hips demo: FILE is required\n", 0), 0u) << err;
  EXPECT_EQ(parse({"demo", "a", "b"}, declare, &err), kExitUsage);
  EXPECT_EQ(err.rfind("hips demo: unexpected argument 'b'\n", 0), 0u) << err;
}

TEST(CommandLine, HelpIsExitZeroWithTheRangeAndUnitOfEachNumber) {
  std::string err;
  FileAndK declare;
  ::testing::internal::CaptureStdout();
  const std::optional<int> rc = parse({"demo", "--help"}, declare, &err);
  const std::string out = ::testing::internal::GetCapturedStdout();
  EXPECT_EQ(rc, kExitOk);
  EXPECT_TRUE(err.empty()) << err;
  EXPECT_NE(out.find("Usage: hips demo"), std::string::npos) << out;
  EXPECT_NE(out.find("(0, 2] m/(m/s^2)^0.25"), std::string::npos) << out;
  EXPECT_NE(out.find("- for stdin"), std::string::npos) << out;
}

TEST(StdinCopy, CopiesStdinIntoAFileRemovedAfterwards) {
  const std::string in = test::scratch_path("stdin_copy_in.csv");
  const std::string text(200000, 'x');  // longer than one copy buffer
  std::ofstream(in, std::ios::binary) << text;
  ASSERT_NE(std::freopen(in.c_str(), "rb", stdin), nullptr);
  std::string copy;
  {
    StdinCopy c;
    std::string err;
    EXPECT_EQ(c.path_for("named.csv", &err), "named.csv");
    copy = c.path_for("-", &err);
    ASSERT_FALSE(copy.empty()) << err;
    std::ifstream f(copy, std::ios::binary);
    const std::string got((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    EXPECT_EQ(got, text);
  }
  struct stat st {};
  EXPECT_NE(::stat(copy.c_str(), &st), 0) << copy << " was left behind";
}

TEST(OutputFile, AFileOfAFailedCommandIsRemovedAKeptOneStays) {
  const std::string failed = test::scratch_path("output_failed.csv");
  const std::string kept = test::scratch_path("output_kept.csv");
  std::string err;
  {
    OutputFile a, b;
    ASSERT_TRUE(a.open(failed, &err)) << err;
    ASSERT_TRUE(b.open(kept, &err)) << err;
    std::fputs("half\n", a.get());
    std::fputs("whole\n", b.get());
    b.keep();
  }
  struct stat st {};
  EXPECT_NE(::stat(failed.c_str(), &st), 0);
  EXPECT_EQ(::stat(kept.c_str(), &st), 0);
  OutputFile out;
  EXPECT_TRUE(out.open("-", &err));
  EXPECT_TRUE(out.on_stdout());
  EXPECT_FALSE(out.open("/nonexistent/dir/x.csv", &err));
  EXPECT_EQ(err.rfind("/nonexistent/dir/x.csv: cannot create: ", 0), 0u) << err;
}

}  // namespace
}  // namespace hips::base
