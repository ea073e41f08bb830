// Recording reader: format, damaged rows, acc/gyr merge (docs/formats.md section 1).
#include <gtest/gtest.h>

#include "tests/support/scratch.hpp"

#include <charconv>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <string>

#include "hal/playback/recording_reader.hpp"
#include "hal/playback/recording_writer.hpp"

namespace hips::hal {
namespace {

std::string write_temp(const std::string& name, const std::string& text) {
  const std::string path = hips::test::scratch_path(name);
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

std::vector<InputEvent> read_all(RecordingReader& r) {
  std::vector<InputEvent> out;
  InputEvent e;
  while (r.next(e)) out.push_back(e);
  return out;
}

/// What was written to a diagnostics tmpfile.
std::string slurp_file(std::FILE* f) {
  std::rewind(f);
  std::string text;
  char buf[256];
  while (std::fgets(buf, sizeof buf, f)) text += buf;
  return text;
}

TEST(RecordingReader, ReadsTheSpecExampleAndMergesAccGyr) {
  const auto path = write_temp("spec.csv",
                               "# hips-recording 1\n# device: test\n# mount: waist\n"
                               "t_us,kind,v1,v2,v3\n"
                               "8816,acc,-0.51701,0.40159,9.77333\n"
                               "8816,gyr,0.014733,0.005422,-0.011318\n"
                               "9732,mag,3.951,26.461,-39.451\n"
                               "250000,tag,E200000000C0000000000001,-52.5,1\n"
                               "301000,evt,checkpoint-3,,\n");
  RecordingReader r(path, nullptr);
  ASSERT_TRUE(r.ok()) << r.error();
  ASSERT_NE(r.meta("device"), nullptr);
  EXPECT_EQ(*r.meta("device"), "test");
  const auto ev = read_all(r);
  ASSERT_EQ(ev.size(), 4u);
  EXPECT_EQ(ev[0].kind, EventKind::kImu);
  EXPECT_TRUE(ev[0].imu.has_acc);
  EXPECT_TRUE(ev[0].imu.has_gyr);
  EXPECT_DOUBLE_EQ(ev[0].imu.acc.z(), 9.77333);
  EXPECT_DOUBLE_EQ(ev[0].imu.gyr.x(), 0.014733);
  EXPECT_EQ(ev[1].kind, EventKind::kMag);
  EXPECT_DOUBLE_EQ(ev[1].mag.mag.z(), -39.451);
  EXPECT_EQ(ev[2].kind, EventKind::kTag);
  EXPECT_EQ(ev[2].tag.epc.view(), "E200000000C0000000000001");
  EXPECT_DOUBLE_EQ(ev[2].tag.rssi_dbm, -52.5);
  EXPECT_EQ(ev[2].tag.antenna, 1);
  EXPECT_EQ(ev[3].kind, EventKind::kAnnotation);
  EXPECT_EQ(ev[3].note.view(), "checkpoint-3");
  EXPECT_EQ(r.stats().rows_bad, 0);
}

TEST(RecordingReader, AccelerometerOnlyRowsGiveImuSamplesWithoutGyro) {
  const auto path = write_temp("acc_only.csv",
                               "# hips-recording 1\nt_us,kind,v1,v2,v3\n"
                               "0,acc,0,0,9.8\n10000,acc,0,0,9.8\n20000,acc,0,0,9.8\n");
  RecordingReader r(path, nullptr);
  const auto ev = read_all(r);
  ASSERT_EQ(ev.size(), 3u);
  for (const auto& e : ev) {
    EXPECT_TRUE(e.imu.has_acc);
    EXPECT_FALSE(e.imu.has_gyr);
  }
}

TEST(RecordingReader, DamagedRowsAreSkippedAndCountedWithLineNumbers) {
  const auto path = write_temp("damaged.csv",
                               "# hips-recording 1\nt_us,kind,v1,v2,v3\n"
                               "8000,acc,0,0,9.8\n"     // line 3 ok
                               "10000,acc,0,nan,9.8\n"  // 4 NaN
                               "1x000,acc,0,0,9.8\n"    // 5 bad time
                               "20000,acc,0,0\n"        // 6 too few fields
                               "5000,acc,0,0,9.8\n"     // 7 backwards
                               "30000,foo,1,2,3\n"      // 8 unknown kind
                               "40000,tag,XYZ,,\n"      // 9 bad EPC
                               "50000,acc,0,0,9.8\n"    // 10 ok
                               "60000,acc,0,0,9.");     // 11 truncated (power cut)
  std::FILE* diag = std::tmpfile();
  RecordingReader r(path, diag);
  ASSERT_TRUE(r.ok());
  const auto ev = read_all(r);
  EXPECT_EQ(ev.size(), 2u);
  EXPECT_EQ(r.stats().rows_ok, 2);
  EXPECT_EQ(r.stats().rows_bad, 5);
  EXPECT_EQ(r.stats().rows_backwards, 1);
  EXPECT_EQ(r.stats().rows_unknown_kind, 1);
  EXPECT_TRUE(r.stats().truncated_last_line);
  const std::string text = slurp_file(diag);
  std::fclose(diag);
  for (const char* needle : {":4: field v2", ":5: field t_us", ":6: expected 5 fields",
                             ":7: field t_us: earlier", ":9: field v1", ":11: incomplete last row"})
    EXPECT_NE(text.find(needle), std::string::npos) << "missing '" << needle << "' in\n" << text;
}

TEST(RecordingReader, AFlippedTimestampDigitCostsOnlyItsRow) {
  const auto path = write_temp("flip.csv",
                               "# hips-recording 1\nt_us,kind,v1,v2,v3\n"
                               "10000,acc,0,0,9.8\n"
                               "20000,acc,0,0,9.8\n"
                               "90030000,acc,0,0,9.8\n"  // line 5: 30000 with a flipped digit
                               "40000,acc,0,0,9.8\n"
                               "50000,acc,0,0,9.8\n"
                               "3050000,acc,0,0,9.8\n"  // line 8: a real gap, the walk goes on
                               "3060000,acc,0,0,9.8\n");
  std::FILE* diag = std::tmpfile();
  RecordingReader r(path, diag);
  const auto ev = read_all(r);
  ASSERT_EQ(ev.size(), 6u);
  EXPECT_EQ(ev[2].imu.t_us, 40000);
  EXPECT_EQ(ev[4].imu.t_us, 3050000);
  EXPECT_EQ(r.stats().rows_bad, 1);
  EXPECT_EQ(r.stats().rows_backwards, 0);
  std::rewind(diag);
  char buf[256] = "";
  ASSERT_NE(std::fgets(buf, sizeof buf, diag), nullptr);
  std::fclose(diag);
  EXPECT_NE(std::string(buf).find(":5: field t_us: jumps ahead"), std::string::npos) << buf;
}

TEST(RecordingReader, RefusesUnknownVersionAndMissingFile) {
  const auto path = write_temp("v9.csv", "# hips-recording 9\nt_us,kind,v1,v2,v3\n");
  RecordingReader r(path, nullptr);
  EXPECT_FALSE(r.ok());
  EXPECT_NE(r.error().find("unsupported recording version"), std::string::npos);
  RecordingReader missing("/nonexistent/x.csv", nullptr);
  EXPECT_FALSE(missing.ok());
  EXPECT_NE(missing.error().find("/nonexistent/x.csv"), std::string::npos);
}

TEST(RecordingReader, EveryRowWrittenTwiceReadsAsOnce) {
  // Both ways a logger can repeat itself: each row twice, and each sample's rows twice.
  const std::string head = "# hips-recording 1\nt_us,kind,v1,v2,v3\n";
  const auto each_row =
      write_temp("dup_rows.csv", head +
                                     "10000,acc,0,0,9.8\n10000,acc,0,0,9.8\n"
                                     "10000,gyr,0.1,0,0\n10000,gyr,0.1,0,0\n"
                                     "15000,mag,20,0,-40\n15000,mag,20,0,-40\n"
                                     "16000,tag,E2001,-50,1\n16000,tag,E2001,-50,1\n"
                                     "20000,acc,0,0,9.7\n20000,acc,0,0,9.7\n"
                                     "20000,gyr,0.2,0,0\n20000,gyr,0.2,0,0\n");
  const auto each_sample =
      write_temp("dup_samples.csv", head +
                                        "10000,acc,0,0,9.8\n10000,gyr,0.1,0,0\n"
                                        "10000,acc,0,0,9.8\n10000,gyr,0.1,0,0\n"
                                        "20000,acc,0,0,9.7\n20000,gyr,0.2,0,0\n"
                                        "20000,acc,0,0,9.7\n20000,gyr,0.2,0,0\n");
  for (const auto& path : {each_row, each_sample}) {
    std::FILE* diag = std::tmpfile();
    RecordingReader r(path, diag);
    const auto ev = read_all(r);
    const bool tagged = path == each_row;
    ASSERT_EQ(ev.size(), tagged ? 4u : 2u) << path;
    for (const auto& e : ev) {
      if (e.kind != EventKind::kImu) continue;
      EXPECT_TRUE(e.imu.has_acc && e.imu.has_gyr) << "at " << e.imu.t_us << " in " << path;
    }
    EXPECT_EQ(ev.back().imu.gyr.x(), 0.2);
    EXPECT_EQ(r.stats().imu_samples, 2);
    EXPECT_EQ(r.stats().rows_duplicate, tagged ? 6 : 4);
    EXPECT_EQ(r.stats().rows_bad, 0);
    EXPECT_EQ(r.stats().rows_merged_late, tagged ? 2 : 0);
    r.report_summary();
    const std::string text = slurp_file(diag);
    std::fclose(diag);
    EXPECT_NE(text.find("exact repeats of a row dropped"), std::string::npos) << text;
  }
}

TEST(RecordingReader, ASecondSensorRowWithOtherValuesIsDroppedAndReported) {
  const auto path = write_temp("conflict.csv",
                               "# hips-recording 1\nt_us,kind,v1,v2,v3\n"
                               "10000,acc,0,0,9.8\n"
                               "10000,acc,0,0,5.0\n"  // line 4: same t, other values
                               "10000,mag,1,2,3\n"
                               "10000,gyr,0.1,0,0\n"  // line 6: completes the sample late
                               "20000,acc,0,0,9.8\n20000,gyr,0.1,0,0\n");
  std::FILE* diag = std::tmpfile();
  RecordingReader r(path, diag);
  const auto ev = read_all(r);
  const std::string text = slurp_file(diag);
  std::fclose(diag);
  ASSERT_EQ(ev.size(), 3u);
  EXPECT_EQ(ev[1].kind, EventKind::kImu);
  EXPECT_EQ(ev[1].imu.acc.z(), 9.8);
  EXPECT_TRUE(ev[1].imu.has_gyr);
  EXPECT_EQ(r.stats().rows_conflicting, 1);
  EXPECT_EQ(r.stats().rows_merged_late, 1);
  EXPECT_EQ(r.stats().imu_samples, 2);
  EXPECT_NE(text.find(":4: a second row of this kind at this t_us"), std::string::npos) << text;
}

TEST(RecordingReader, AByteOrderMarkKeepsTheHeaderAndItsMetadata) {
  const auto path = write_temp("bom.csv",
                               "\xEF\xBB\xBF# hips-recording 1\n# device: excel\n"
                               "t_us,kind,v1,v2,v3\n10000,acc,0,0,9.8\n");
  std::FILE* diag = std::tmpfile();
  RecordingReader r(path, diag);
  ASSERT_TRUE(r.ok()) << r.error();
  ASSERT_NE(r.meta("device"), nullptr);
  EXPECT_EQ(*r.meta("device"), "excel");
  EXPECT_EQ(read_all(r).size(), 1u);
  EXPECT_EQ(slurp_file(diag), "");
  std::fclose(diag);
}

TEST(RecordingReader, RandomBytesAreNotARecordingInOneLine) {
  std::string junk;
  uint32_t x = 12345;
  for (int i = 0; i < 100000; ++i) {
    x = x * 1664525u + 1013904223u;
    junk += static_cast<char>(x >> 24);
  }
  const auto path = write_temp("junk.csv", junk);
  std::FILE* diag = std::tmpfile();
  RecordingReader r(path, diag);
  EXPECT_FALSE(r.ok());
  EXPECT_NE(r.error().find("junk.csv: not a HIPS recording"), std::string::npos) << r.error();
  EXPECT_EQ(r.error().find('\n'), std::string::npos);
  EXPECT_EQ(slurp_file(diag), "");
  std::fclose(diag);
  // A damaged first line of a real recording still reads on.
  const auto damaged = write_temp("no_magic.csv",
                                  "# hips-rec\xFF\n\x01\x02garbage\n"
                                  "10000,acc,0,0,9.8\n20000,acc,0,0,9.8\n");
  RecordingReader d(damaged, nullptr);
  ASSERT_TRUE(d.ok()) << d.error();
  EXPECT_EQ(read_all(d).size(), 2u);
}

TEST(RecordingReader, TemperatureRowsAreKnownAndIgnored) {
  const auto path = write_temp("tmp.csv",
                               "# hips-recording 1\nt_us,kind,v1,v2,v3\n"
                               "10000,acc,0,0,9.8\n"
                               "12000,tmp,imu,31.25,\n"
                               "12000,tmp,mag,29.5,\n"
                               "13000,tmp,gps,20,\n"   // line 6: no such chip
                               "14000,tmp,imu,hot,\n"  // line 7: not a number
                               "20000,acc,0,0,9.8\n");
  std::FILE* diag = std::tmpfile();
  RecordingReader r(path, diag);
  const auto ev = read_all(r);
  const std::string text = slurp_file(diag);
  std::fclose(diag);
  ASSERT_EQ(ev.size(), 2u);
  EXPECT_EQ(r.stats().tmp_rows, 2);
  EXPECT_EQ(r.stats().rows_unknown_kind, 0);
  EXPECT_EQ(r.stats().rows_bad, 2);
  EXPECT_NE(text.find(":6: field v1: chip"), std::string::npos) << text;
  EXPECT_NE(text.find(":7: field v2: not a temperature"), std::string::npos) << text;
}

TEST(RecordingReader, NumbersReadAsFromCharsReadsThem) {
  // The plain-decimal fast path and from_chars give the same doubles, and the same refusals.
  const char* const ok[] = {"9.77333",
                            "-0.51701",
                            "0",
                            "-0",
                            "1.",
                            ".5",
                            "123456789012345",
                            "0.000000000000000000001",
                            "1e-7",
                            "3.4e38",
                            "1234567890123456789"};
  const char* const bad[] = {"-", ".", "1e", "--1", "1..2", "0x10", "inf", "nan", "1e999"};
  std::string text = "# hips-recording 1\nt_us,kind,v1,v2,v3\n";
  long t = 0;
  for (const char* v : ok) text += std::to_string(t += 1000) + ",mag," + v + ",0,0\n";
  for (const char* v : bad) text += std::to_string(t += 1000) + ",mag," + v + ",0,0\n";
  RecordingReader r(write_temp("numbers.csv", text), nullptr);
  const auto ev = read_all(r);
  ASSERT_EQ(ev.size(), std::size(ok));
  for (std::size_t i = 0; i < std::size(ok); ++i) {
    double want = 0.0;
    std::from_chars(ok[i], ok[i] + std::strlen(ok[i]), want);
    EXPECT_EQ(std::memcmp(&want, &ev[i].mag.mag.x(), sizeof want), 0) << ok[i];
  }
  EXPECT_EQ(r.stats().rows_bad, static_cast<long>(std::size(bad)));
}

TEST(RecordingReader, RowsLongerThanTheLimitAreSkippedAcrossBufferRefills) {
  std::string text = "# hips-recording 1\nt_us,kind,v1,v2,v3\n";
  long t = 0;
  for (int i = 0; i < 5000; ++i) {
    text += std::to_string(t += 10000) + ",acc,0,0,9.8\n";
    if (i % 500 == 0)
      text +=
          std::to_string(t) + ",evt," + std::string(static_cast<std::size_t>(512 + i), 'x') + "\n";
  }
  std::FILE* diag = std::tmpfile();
  RecordingReader r(write_temp("long.csv", text), diag, 1000);
  const auto ev = read_all(r);
  const std::string msgs = slurp_file(diag);
  std::fclose(diag);
  EXPECT_EQ(ev.size(), 5000u);
  EXPECT_EQ(r.stats().rows_bad, 10);
  EXPECT_NE(msgs.find(":4: row too long"), std::string::npos) << msgs;
  EXPECT_DOUBLE_EQ(r.progress(), 1.0);
}

TEST(RecordingWriter, WhatItWritesReadsBackAsQuantized) {
  const std::string path = hips::test::scratch_path("roundtrip.csv");
  RecordingWriter w;
  std::string err;
  ASSERT_TRUE(w.open(path, {{"device", "unit-test"}}, &err)) << err;
  ImuSample s;
  s.t_us = 123456789012;
  s.acc = Vec3(0.123456789, -9.87654321, 1e-7);
  s.gyr = Vec3(0.0123456789, -1.5, 3.0);
  s.has_acc = s.has_gyr = true;
  ASSERT_TRUE(w.write_imu(s));
  MagSample m{123456790000, Vec3(12.34567, -45.6789, 0.0001)};
  ASSERT_TRUE(w.write_mag(m));
  w.close();
  RecordingReader r(path, nullptr);
  const auto ev = read_all(r);
  ASSERT_EQ(ev.size(), 2u);
  const ImuSample q = RecordingWriter::quantize(s);
  EXPECT_EQ(ev[0].imu.t_us, s.t_us);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(ev[0].imu.acc[i], q.acc[i]);
    EXPECT_EQ(ev[0].imu.gyr[i], q.gyr[i]);
    EXPECT_EQ(ev[1].mag.mag[i], RecordingWriter::quantize(m).mag[i]);
  }
}

}  // namespace
}  // namespace hips::hal
