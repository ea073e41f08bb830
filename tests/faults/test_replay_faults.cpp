// Faults of the replay path (recording file -> hal::RecordingReader -> cli::run_replay): a power
// cut at every byte offset, single flipped bytes, and the expected cost of each in accepted rows.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <string>
#include <vector>

#include "firmware/cli/replay_session.hpp"
#include "hal/playback/recording_reader.hpp"
#include "tests/faults/fault_util.hpp"

namespace hips::faults {
namespace {

struct Outcome {
  int rc = -1;
  cli::ReplayResult r;
  CheckingSink sink;
  std::string err;
};

void replay(const std::string& path, Outcome& out) {
  cli::ReplayOptions o;
  o.recording = path;
  o.diag = nullptr;
  out.rc = cli::run_replay(o, &out.sink, &out.r, &out.err);
}

// What a prefix of the intact file must give: every complete line that is a data row is
// accepted (the rows the test wrote are all valid and in time order); the cut line is not.
struct Expect {
  long rows_ok = 0;
  long imu_samples = 0;  // distinct IMU timestamps among the complete acc/gyr rows
};

std::vector<Expect> expectations(const std::string& data) {
  // exp[k] for the prefix of length k.
  std::vector<Expect> exp(data.size() + 1);
  Expect cur;
  bool header_done = false;
  std::size_t line_start = 0;
  std::string last_imu_t;
  for (std::size_t i = 0; i < data.size(); ++i) {
    exp[i] = cur;
    if (data[i] != '\n') continue;
    const std::string line = data.substr(line_start, i - line_start);
    line_start = i + 1;
    if (!header_done) {
      if (line.rfind("t_us,", 0) == 0) header_done = true;
      continue;
    }
    if (line.empty() || line[0] == '#') continue;
    ++cur.rows_ok;
    const std::size_t c1 = line.find(',');
    const std::string t = line.substr(0, c1);
    const std::string kind = line.substr(c1 + 1, 3);
    if ((kind == "acc" || kind == "gyr") && t != last_imu_t) {
      ++cur.imu_samples;
      last_imu_t = t;
    }
  }
  exp[data.size()] = cur;
  return exp;
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// A power cut at EVERY byte offset of a short recording (all row kinds, 0.32 s; each cut is a
// whole replay, so the sweep is O(n^2) and the file must stay small): never a crash;
// exactly the complete rows before the cut are read; a track (start and end rows, finite)
// whenever one IMU sample survived, a one-line error otherwise.
TEST(ReplayTruncation, EveryByteOffsetOfAShortWalk) {
  SynthWalk w;
  w.seconds = 0.32;
  w.still_s = 0.15;
  w.first_tag_s = 0.1;
  w.imu_hz = 50.0;  // the lowest rate the format promises; keeps the O(n^2) sweep short
  w.mag_hz = 25.0;
  const std::string path = temp_path("rec.csv");
  ASSERT_TRUE(write_walk(path, w));
  const std::string data = read_file(path);
  ASSERT_GT(data.size(), 1000u);
  ASSERT_NE(data.find(",tag,"), std::string::npos);
  ASSERT_NE(data.find(",evt,"), std::string::npos);
  const std::vector<Expect> exp = expectations(data);
  const auto t0 = std::chrono::steady_clock::now();
  Outcome intact;
  replay(path, intact);
  ASSERT_EQ(intact.rc, 0) << intact.err;
  ASSERT_EQ(intact.r.rec.rows_ok, exp.back().rows_ok);
  long failures = 0;
  // Shrink the same file step by step (truncate(2)): the cut a power failure leaves.
  for (std::size_t k = data.size(); k-- > 0;) {
    ASSERT_EQ(truncate(path.c_str(), static_cast<off_t>(k)), 0);
    Outcome o;
    replay(path, o);
    const Expect& e = exp[k];
    const bool cut_mid_line = k > 0 && data[k - 1] != '\n';
    bool ok = o.r.rec.rows_ok <= intact.r.rec.rows_ok;
    if (o.rc == 0 || e.rows_ok > 0) {
      ok = ok && o.r.rec.rows_ok == e.rows_ok && o.r.rec.imu_samples == e.imu_samples &&
           o.r.rec.rows_bad <= 1 && o.r.rec.rows_backwards == 0;
      ok = ok &&
           (!cut_mid_line || e.rows_ok == 0 || o.r.rec.truncated_last_line || data[k - 1] == '\r');
    }
    if (e.imu_samples > 0) {
      ok = ok && o.rc == 0 && o.sink.starts == 1 && o.sink.ends == 1 && o.sink.nonfinite == 0 &&
           o.sink.backwards == 0 && o.r.p.allFinite();
    } else {
      ok = ok && o.rc != 0 && !o.err.empty();
    }
    if (!ok && ++failures <= 5)
      ADD_FAILURE() << "cut at byte " << k << " of " << data.size() << ": rc " << o.rc << " ("
                    << o.err << "), rows_ok " << o.r.rec.rows_ok << " (expected " << e.rows_ok
                    << "), imu " << o.r.rec.imu_samples << " (expected " << e.imu_samples
                    << "), bad " << o.r.rec.rows_bad << ", truncated_last_line "
                    << o.r.rec.truncated_last_line << ", track rows " << o.sink.rows;
  }
  EXPECT_EQ(failures, 0);
  std::printf("[ faults ] %zu cuts replayed in %.1f s\n", data.size(), seconds_since(t0));
  std::remove(path.c_str());
}

// The 20 s walk cut at a few offsets 37 kB apart (and the byte before each): the same rules,
// with the navigator running the whole walk.
TEST(ReplayTruncation, SampledOffsetsOfA20sWalk) {
  SynthWalk w;  // 20 s at 100 Hz, mag 50 Hz, tags
  const std::string path = temp_path("rec.csv");
  ASSERT_TRUE(write_walk(path, w));
  const std::string data = read_file(path);
  const std::vector<Expect> exp = expectations(data);
  Outcome intact;
  replay(path, intact);
  ASSERT_EQ(intact.rc, 0) << intact.err;
  ASSERT_EQ(intact.r.rec.rows_ok, exp.back().rows_ok);
  EXPECT_GT(intact.r.nav.steps, 20) << "the synthesised walk is walked";
  long failures = 0, cuts = 0;
  for (std::size_t k = data.size() - 1; k > 40000; k -= 37003) {
    for (std::size_t d = 0; d < 2; ++d) {  // the cut and the byte before it
      const std::size_t kk = k - d;
      ASSERT_EQ(truncate(path.c_str(), static_cast<off_t>(kk)), 0);
      Outcome o;
      replay(path, o);
      ++cuts;
      const Expect& e = exp[kk];
      const bool ok = o.rc == 0 && o.r.rec.rows_ok == e.rows_ok &&
                      o.r.rec.imu_samples == e.imu_samples &&
                      o.r.rec.rows_ok <= intact.r.rec.rows_ok && o.sink.starts == 1 &&
                      o.sink.ends == 1 && o.sink.nonfinite == 0 && o.r.p.allFinite();
      if (!ok && ++failures <= 5)
        ADD_FAILURE() << "cut at byte " << kk << ": rc " << o.rc << ", rows_ok " << o.r.rec.rows_ok
                      << " (expected " << e.rows_ok << ")";
    }
  }
  EXPECT_EQ(failures, 0) << "of " << cuts << " cuts";
  std::remove(path.c_str());
}

// Which line (0-based) holds byte k, and where lines start.
std::vector<std::size_t> line_starts(const std::string& d) {
  std::vector<std::size_t> s{0};
  for (std::size_t i = 0; i < d.size(); ++i)
    if (d[i] == '\n') s.push_back(i + 1);
  return s;
}

bool in_t_us_field(const std::string& d, const std::vector<std::size_t>& starts, std::size_t k) {
  const auto it = std::upper_bound(starts.begin(), starts.end(), k) - 1;
  const std::size_t c = d.find(',', *it);
  return c != std::string::npos && k < c;
}

long rows_ok_of(const std::string& path) {
  hal::RecordingReader r(path, nullptr);
  hal::InputEvent e;
  while (r.next(e)) {
  }
  return r.stats().rows_ok;
}

// One flipped byte (two bit positions at each of many offsets outside the t_us column) costs at
// most the rows it touches: one, or two when the flip hits the newline between them. Reader only
// (cheap); every 50th flip also runs the whole replay, which must complete with a finite track.
TEST(ReplayBitFlips, AFlipCostsAtMostTheRowsItTouches) {
  SynthWalk w;
  w.seconds = 2.0;
  const std::string path = temp_path("rec.csv");
  ASSERT_TRUE(write_walk(path, w));
  const std::string data = read_file(path);
  const auto starts = line_starts(data);
  const long intact = rows_ok_of(path);
  long flips = 0, failures = 0, replays = 0;
  const std::size_t first_data = data.find("\n", data.find("t_us,")) + 1;
  const int fd = open(path.c_str(), O_WRONLY);
  ASSERT_GE(fd, 0);
  for (std::size_t k = first_data; k < data.size(); k += 53) {
    if (in_t_us_field(data, starts, k)) continue;  // t_us flips: the test below
    for (int bit : {static_cast<int>(k % 8), static_cast<int>((k + 3) % 8)}) {
      const char orig = data[k];
      const char flip = static_cast<char>(static_cast<unsigned char>(orig) ^ (1u << bit));
      ASSERT_EQ(pwrite(fd, &flip, 1, static_cast<off_t>(k)), 1);
      const long got = rows_ok_of(path);
      const long cost = orig == '\n' ? 2 : 1;
      ++flips;
      if ((got < intact - cost || got > intact + 1) && ++failures <= 5)
        ADD_FAILURE() << "flip of bit " << bit << " at byte " << k << " ('" << orig << "'): " << got
                      << " rows accepted of " << intact;
      if (flips % 50 == 0) {
        Outcome o;
        replay(path, o);
        ++replays;
        EXPECT_EQ(o.rc, 0) << o.err;
        EXPECT_EQ(o.sink.nonfinite, 0);
        EXPECT_EQ(o.sink.ends, 1);
        EXPECT_TRUE(o.r.p.allFinite());
      }
      ASSERT_EQ(pwrite(fd, &orig, 1, static_cast<off_t>(k)), 1);
    }
  }
  close(fd);
  EXPECT_EQ(failures, 0) << "of " << flips << " flips";
  EXPECT_GT(flips, 500);
  EXPECT_GT(replays, 10);
  std::remove(path.c_str());
}

// A flip in a t_us digit can move one row minutes into the future. Were every row judged against
// the one before, each later row would be "a `t_us` earlier than the row before" (docs/formats.md
// section 1.3) until the clock caught up, and ONE flipped byte would cost the rest of the
// recording: the reader lets a lone forward outlier go, so the flip costs only its row.
TEST(ReplayBitFlips, AFlipInTheTimestampCostsOnlyItsRow) {
  SynthWalk w;
  const std::string path = temp_path("rec.csv");
  ASSERT_TRUE(write_walk(path, w));
  std::string data = read_file(path);
  const long intact = rows_ok_of(path);
  const std::size_t k = data.find("\n", data.find("t_us,")) + 1 + 200 * 40;  // mid-file
  const std::size_t row = data.rfind('\n', k) + 1;
  // "10xxxxx,acc,..." -> "90xxxxx,...": the row jumps 8 s ahead.
  ASSERT_EQ(data[row], '1');
  data[row] = static_cast<char>('1' ^ 0x08);
  const std::string flipped = temp_path("flipped.csv");
  ASSERT_TRUE(write_file(flipped, data));
  EXPECT_GE(rows_ok_of(flipped), intact - 1);
  std::remove(path.c_str());
  std::remove(flipped.c_str());
}

// The same flip measured (enabled): how many rows one forward-flipped timestamp costs today.
TEST(ReplayBitFlips, TimestampFlipCostIsReportedAndTheReplayCompletes) {
  SynthWalk w;
  const std::string path = temp_path("rec.csv");
  ASSERT_TRUE(write_walk(path, w));
  std::string data = read_file(path);
  const long intact = rows_ok_of(path);
  const std::size_t first = data.find("\n", data.find("t_us,")) + 1;
  const std::size_t row = data.rfind('\n', first + 200 * 40) + 1;
  ASSERT_EQ(data[row], '1');
  data[row] = static_cast<char>('1' ^ 0x08);
  const std::string flipped = temp_path("flipped.csv");
  ASSERT_TRUE(write_file(flipped, data));
  const long got = rows_ok_of(flipped);
  std::printf("[ faults ] one t_us flip (+8 s): %ld of %ld rows accepted (%ld lost)\n", got, intact,
              intact - got);
  Outcome o;
  replay(flipped, o);
  EXPECT_EQ(o.rc, 0) << o.err;
  EXPECT_EQ(o.sink.nonfinite, 0);
  EXPECT_TRUE(o.r.p.allFinite());
  EXPECT_EQ(o.sink.ends, 1);
  std::remove(path.c_str());
  std::remove(flipped.c_str());
}

// Flood of garbage: a file of random bytes after a valid header replays to an error or a
// finite track, never a crash (the fuzzers do this at scale; here it runs in every ctest).
TEST(ReplayGarbage, BinaryNoiseAfterTheHeader) {
  std::string d = "# hips-recording 1\nt_us,kind,v1,v2,v3\n";
  uint32_t x = 12345;
  for (int i = 0; i < 200000; ++i) {
    x = x * 1664525u + 1013904223u;
    d.push_back(static_cast<char>(x >> 24));
  }
  const std::string path = temp_path("noise.csv");
  ASSERT_TRUE(write_file(path, d));
  Outcome o;
  replay(path, o);
  EXPECT_NE(o.rc, 0);
  EXPECT_FALSE(o.err.empty());
  EXPECT_GT(o.r.rec.rows_bad, 0);
  std::remove(path.c_str());
}

// Full disk: /dev/full accepts the open and fails every write with ENOSPC. The writers turn that
// into a status (failed(), flush() == false), never an exception or a crash, and stop writing.
TEST(StorageFaults, FullDiskIsAStatusOfTheRecordingWriter) {
  hal::RecordingWriter w;
  std::string err;
  ASSERT_TRUE(w.open("/dev/full", {{"device", "full disk test"}}, &err)) << err;
  SynthWalk walk;
  walk.seconds = 3.0;
  long accepted = 0;
  for (const auto& e : synth_events(walk))
    if (e.kind == hal::EventKind::kImu && w.write_imu(e.imu)) ++accepted;
  EXPECT_FALSE(w.flush(true));
  EXPECT_TRUE(w.failed());
  EXPECT_FALSE(w.write_imu(ImuSample{})) << "writes after the failure are refused";
  EXPECT_LT(accepted, 300) << "the failure is seen within a stdio buffer or so";
  w.close();
}

TEST(StorageFaults, FullDiskIsAStatusOfTheTrackWriter) {
  std::FILE* f = std::fopen("/dev/full", "w");
  ASSERT_NE(f, nullptr);
  app::CsvTrackWriter tw(f, nullptr);
  app::TrackRow r;
  for (int i = 0; i < 5000 && !tw.failed(); ++i) {
    r.t_us = i;
    tw.on_row(r);
  }
  EXPECT_TRUE(tw.failed());
  std::fclose(f);
}

}  // namespace
}  // namespace hips::faults
