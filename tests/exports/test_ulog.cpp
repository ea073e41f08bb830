#include <gtest/gtest.h>

#include "firmware/exports/ulog_writer.hpp"
#include "tests/exports/ulog_reader.hpp"
#include "tests/exports/ulog_sample.hpp"

namespace hips::exports {
namespace {

std::string out_path(const char* name) {
  return std::string(HIPS_BINARY_DIR) + "/tests/exports/" + name;
}

TEST(ExportUlog, WrittenFileParsesBack) {
  const std::string path = out_path("sample.ulg");
  std::string err;
  ASSERT_TRUE(test::write_ulog_sample(path, err)) << err;
  const test::UlogFile u = test::read_ulog(path);
  ASSERT_TRUE(u.error.empty()) << u.error;
  EXPECT_EQ(u.version, 1);
  EXPECT_EQ(u.start_us, 5'000'000u);
  EXPECT_TRUE(u.flag_bits_first);  // the spec requires 'B' right after the header
  EXPECT_EQ(u.flag_bits_size, 40u);
  EXPECT_EQ(u.info.at("sys_name"), "HIPS");
  EXPECT_EQ(u.info_type.at("sys_name"), "char[4]");
  EXPECT_EQ(u.info.at("ver_sw"), "test-1234");
  EXPECT_EQ(u.info.at("hips_recording"), "walk_01.csv");
  EXPECT_FLOAT_EQ(u.params.at("HIPS_STEP_K"), 0.48f);

  ASSERT_EQ(u.formats.count(kEstimatorStateName), 1u);
  const auto& fs = u.formats.at(kEstimatorStateName);
  ASSERT_FALSE(fs.empty());
  EXPECT_EQ(fs[0].name, "timestamp");  // data messages must start with the uint64 timestamp
  EXPECT_EQ(fs[0].type, "uint64_t");
  for (const auto& f : fs) EXPECT_GT(test::ulog_type_size(f.type), 0u) << f.type;
  EXPECT_EQ(test::ulog_record_size(fs), kEstimatorStateSize);

  ASSERT_EQ(u.subscriptions.count(0), 1u);
  EXPECT_EQ(u.subscriptions.at(0), kEstimatorStateName);
  const auto& recs = u.data.at(0);
  ASSERT_EQ(recs.size(), static_cast<std::size_t>(test::kUlogSampleRows));
  const std::size_t o_q = test::ulog_offset(fs, "q"), o_pos = test::ulog_offset(fs, "pos"),
                    o_steps = test::ulog_offset(fs, "steps"),
                    o_flags = test::ulog_offset(fs, "flags"),
                    o_tag = test::ulog_offset(fs, "tag_gate"),
                    o_cov = test::ulog_offset(fs, "pos_cov");
  uint64_t prev = 0;
  for (int i = 0; i < test::kUlogSampleRows; ++i) {
    const std::string& r = recs[static_cast<std::size_t>(i)];
    const EstimatorStateRow want = test::ulog_sample_row(i);
    ASSERT_EQ(r.size(), kEstimatorStateSize);
    const uint64_t ts = test::le(r, 0, 8);
    EXPECT_EQ(ts, want.t_us);
    EXPECT_GT(ts, prev);
    prev = ts;
    EXPECT_FLOAT_EQ(test::ulog_float(r, o_q), want.q[0]);
    EXPECT_FLOAT_EQ(test::ulog_float(r, o_q + 12), want.q[3]);
    EXPECT_FLOAT_EQ(test::ulog_float(r, o_pos + 4), want.pos[1]);
    EXPECT_FLOAT_EQ(test::ulog_float(r, o_cov + 8), want.pos_cov[2]);
    EXPECT_EQ(test::le(r, o_steps, 4), want.steps);
    EXPECT_EQ(test::le(r, o_flags, 1), want.flags);
    if (std::isnan(want.tag_gate)) {
      EXPECT_TRUE(std::isnan(test::ulog_float(r, o_tag)));
    }
  }
  ASSERT_EQ(u.logs.size(), 1u);
  EXPECT_EQ(u.logs[0].second, "tag E200 corrected");
  EXPECT_EQ(u.logs[0].first, test::ulog_sample_row(150).t_us);
}

TEST(ExportUlog, FailuresAreStatusesNotCrashes) {
  UlogWriter w;
  std::string err;
  EXPECT_FALSE(w.open("/nonexistent/dir/x.ulg", 0, UlogOptions{}, err));
  EXPECT_NE(err.find("/nonexistent/dir/x.ulg"), std::string::npos) << err;
  EXPECT_EQ(w.write(EstimatorStateRow{}), UlogStatus::kNotOpen);
  EXPECT_EQ(w.log_text('6', 0, "x"), UlogStatus::kNotOpen);
}

TEST(ExportUlog, DiskFullIsCountedAndReported) {
  UlogWriter w;
  std::string err;
  // /dev/full accepts the open and fails every write with ENOSPC once the buffer flushes.
  if (!w.open("/dev/full", 0, UlogOptions{}, err)) GTEST_SKIP() << "no /dev/full: " << err;
  EstimatorStateRow r;
  long failures = 0;
  for (int i = 0; i < 2000; ++i) {
    r.t_us = static_cast<uint64_t>(i);
    if (w.write(r) != UlogStatus::kOk) ++failures;
  }
  const bool closed_ok = w.close();
  EXPECT_FALSE(closed_ok);
  EXPECT_GT(w.io_errors(), 0);
  EXPECT_GT(failures, 0);  // 2000 rows * 113 bytes overflow the 64 KiB buffer
}

}  // namespace
}  // namespace hips::exports
