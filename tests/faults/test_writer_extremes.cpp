// Property test (issue 14): the extremes of every numeric field (+-0, subnormals, +-1e308,
// +-max, +-inf, NaN, the int64 limits) through every writer. Run under ASan/UBSan (the asan
// preset) it shows that no writer reads or writes past its buffer and no arithmetic overflows;
// in every build it shows the output is whole (one line, no stray bytes) or refused, and that
// the map formats never contain a NaN or infinity.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "base/text_writer.hpp"
#include "firmware/app/track.hpp"
#include "firmware/device/pose_stream.hpp"
#include "firmware/device/state_file.hpp"
#include "firmware/exports/cot.hpp"
#include "firmware/exports/iso_time.hpp"
#include "firmware/exports/map_formats.hpp"
#include "firmware/exports/ulog_writer.hpp"
#include "tests/exports/mini_json.hpp"
#include "tests/faults/fault_util.hpp"

namespace hips::faults {
namespace {

using L = std::numeric_limits<double>;
const double kDoubles[] = {0.0,
                           -0.0,
                           L::denorm_min(),
                           -L::denorm_min(),
                           L::min(),
                           1e308,
                           -1e308,
                           L::max(),
                           -L::max(),
                           L::infinity(),
                           -L::infinity(),
                           L::quiet_NaN(),
                           -L::quiet_NaN(),
                           12.345};
const int64_t kInts[] = {0, -1, 1, std::numeric_limits<int64_t>::min(),
                         std::numeric_limits<int64_t>::max()};

bool whole_line(const char* buf, std::size_t n) {
  return n > 0 && buf[n - 1] == '\n' && std::memchr(buf, '\0', n) == nullptr &&
         std::memchr(buf, '\n', n) == buf + n - 1;
}

TEST(WriterExtremes, TextWriterNeverPassesItsBuffer) {
  for (std::size_t cap = 0; cap < 40; ++cap) {
    for (const double v : kDoubles) {
      for (int decimals : {0, 3, 17}) {
        std::vector<char> buf(cap + 8, '#');  // 8 canary bytes after the buffer
        base::TextWriter w(buf.data(), cap);
        w.put("x=").fixed(v, decimals).put(',').shortest(v).put(',').integer(kInts[3]).hex(~0ull);
        for (std::size_t i = cap; i < buf.size(); ++i) ASSERT_EQ(buf[i], '#') << cap;
        EXPECT_LE(w.size() + (cap > 0 ? 1 : 0), cap);
        if (cap > 0) {
          EXPECT_EQ(buf[w.size()], '\0');
        }
      }
    }
  }
}

const long kTrackSeparators = [] {
  const std::string header = app::kTrackHeader;
  return static_cast<long>(std::count(header.begin(), header.end(), ','));
}();

TEST(WriterExtremes, TrackRowIsWholeForEveryExtreme) {
  for (const double v : kDoubles) {
    for (const int64_t t : kInts) {
      app::TrackRow r;
      r.t_us = t;
      r.x = r.y = r.z = r.heading_deg = r.var_x = r.cov_xy = r.var_y = r.step_len_m = r.mount_deg =
          v;
      r.steps = static_cast<long>(t);
      char buf[app::kTrackRowMax];
      const std::size_t n = app::format_track_row(r, buf, sizeof buf);
      ASSERT_TRUE(whole_line(buf, n)) << v << " " << t;
      EXPECT_EQ(std::count(buf, buf + n, ','), kTrackSeparators);
    }
  }
}

TEST(WriterExtremes, AttitudeRowIsWholeOrRefused) {
  for (const double v : kDoubles) {
    const std::string path = temp_path("extremes_att.csv");
    std::FILE* f = std::fopen(path.c_str(), "wb");
    ASSERT_NE(f, nullptr);
    app::CsvTrackWriter w(nullptr, f);
    w.on_attitude(kInts[3], Quat(v, v, v, v));
    std::fclose(f);
    const std::string text = read_file(path);
    const std::string body = text.substr(std::strlen("t_us,qw,qx,qy,qz\n"));
    if (w.failed()) {
      EXPECT_TRUE(body.empty()) << v;
    } else {
      EXPECT_TRUE(whole_line(body.data(), body.size())) << v;
    }
  }
}

exports::Track extreme_track(double v, int64_t t) {
  exports::Track track;
  for (int i = 0; i < 3; ++i) {
    exports::TrackRow r;
    r.t_us = i == 1 ? t : i;
    r.x = r.y = r.z = r.heading_deg = r.var_x = r.cov_xy = r.var_y = r.step_len_m = v;
    r.steps = t;
    r.event = exports::TrackEvent::kStep;
    track.rows.push_back(r);
  }
  exports::TrackRow ok;  // one ordinary row, so every format has something to place
  ok.t_us = 5;
  track.rows.push_back(ok);
  return track;
}

TEST(WriterExtremes, MapFormatsNeverWriteNanOrInfinity) {
  const exports::EnuFrame frame({48.1, 11.5, 520.0});
  for (const double v : kDoubles) {
    for (const int64_t t : kInts) {
      const exports::Track track = extreme_track(v, t);
      exports::MapExportOptions opt;
      opt.has_start_time = true;
      opt.start_unix_us = t;
      for (const exports::MapFormat f :
           {exports::MapFormat::kGeoJson, exports::MapFormat::kGpx, exports::MapFormat::kCsv}) {
        std::ostringstream os;
        exports::write_map(f, os, track, frame, opt);
        const std::string out = os.str();
        EXPECT_EQ(out.find("nan"), std::string::npos) << v << " " << t << "\n"
                                                      << out.substr(0, 300);
        EXPECT_EQ(out.find("inf"), std::string::npos) << v << " " << t;
        EXPECT_EQ(out.find('\0'), std::string::npos);
        if (f == exports::MapFormat::kGeoJson) {
          test::JValue j;
          std::string err;
          EXPECT_TRUE(test::parse_json(out, j, err)) << err << " " << v << " " << t;
        }
      }
    }
  }
}

TEST(WriterExtremes, CotEventFitsOrIsRefused) {
  for (const double v : kDoubles) {
    for (const int64_t t : kInts) {
      exports::CotIdentity id;
      id.stale_us = t;
      exports::CotPose p;
      p.time_unix_us = t;
      p.lat_deg = p.lon_deg = p.hae_m = p.heading_deg = p.speed_mps = v;
      p.cov_en = Mat2::Constant(v);
      std::vector<char> buf(2048 + 8, '#');
      const std::size_t n = exports::format_cot_event(id, p, buf.data(), 2048);
      for (std::size_t i = 2048; i < buf.size(); ++i) ASSERT_EQ(buf[i], '#');
      if (n > 0) {
        EXPECT_EQ(buf[n], '\0');
        EXPECT_EQ(std::string(buf.data(), n).rfind("</event>"), n - 8);
      }
    }
  }
}

TEST(WriterExtremes, IsoTimeOfTheInt64Limits) {
  for (const int64_t t : kInts) {
    char buf[40];
    const std::size_t n = exports::format_iso8601_utc(t, 6, buf, sizeof buf);
    if (n > 0) {
      EXPECT_EQ(buf[n - 1], 'Z');
    }
  }
}

TEST(WriterExtremes, UlogRowsOfExtremes) {
  exports::UlogWriter w;
  std::string err;
  ASSERT_TRUE(w.open(temp_path("extremes.ulg"), 0, {}, err)) << err;
  for (const double v : kDoubles) {
    exports::EstimatorStateRow r;
    const auto f = static_cast<float>(v);
    r.t_us = static_cast<uint64_t>(kInts[4]);
    for (float& q : r.q) q = f;
    r.pos[0] = r.pos[1] = r.heading = r.step_len = f;
    EXPECT_EQ(w.write(r), exports::UlogStatus::kOk);
  }
  EXPECT_TRUE(w.close());
}

// The state file: every extreme is saved whole and read back as the same value, or refused
// on reading (outside the physical ranges): never resumed as garbage.
TEST(WriterExtremes, StateFileRoundTripsOrRefuses) {
  const std::string d = hips::test::fresh_dir("extremes_state");
  for (const double v : kDoubles) {
    for (const int64_t t : kInts) {
      device::SavedPose s;
      s.wall_ns = t;
      s.t_us = t;
      s.x = s.y = s.heading_deg = s.sigma_m = v;
      std::string err;
      ASSERT_TRUE(device::save_pose(d + "/state.txt", s, &err)) << err;
      const auto got = device::load_pose(d + "/state.txt", &err);
      const bool physical = std::isfinite(v) && std::abs(v) <= 360.0 && v >= 0.0;
      if (!physical) {
        EXPECT_FALSE(got) << v;
        continue;
      }
      ASSERT_TRUE(got) << err;
      EXPECT_EQ(got->x, v);
      EXPECT_EQ(got->wall_ns, t);
      (void)device::decide_resume(*got, kInts[3], {});  // UBSan: no overflow at the limits
      (void)device::decide_resume(*got, kInts[4], {});
    }
  }
}

// The pose sentence (firmware/device/pose_stream.cpp, owned by `package`): never past its
// buffer; a whole sentence or 0. (0 for a huge value means no pose goes out: the state file
// and the other inputs now refuse such values before they reach it.)
TEST(WriterExtremes, PoseSentenceStaysInItsBuffer) {
  for (const double v : kDoubles) {
    device::PoseReport p;
    p.t_us = kInts[3];
    p.x = p.y = p.heading_deg = p.sigma_m = v;
    std::vector<char> buf(256 + 8, '#');
    const std::size_t n = device::format_pose("u1", p, buf.data(), 256);
    for (std::size_t i = 256; i < buf.size(); ++i) ASSERT_EQ(buf[i], '#');
    if (n > 0) {
      EXPECT_EQ(std::string(buf.data() + n - 2, 2), "\r\n");
    }
  }
}

// The recording writer (hal/playback/recording_writer.cpp): an IMU, magnetometer and tag row of
// any value is a whole line with its fields, or not written. Before issue 14 an acc+gyr row
// of |acc| >= ~1e80 summed snprintf's lengths past its 256-byte buffer.
TEST(WriterExtremes, RecordingRowsAreWholeForEveryExtreme) {
  const std::string path = temp_path("extremes_rec.csv");
  hal::RecordingWriter w;
  std::string err;
  ASSERT_TRUE(w.open(path, {{"device", "extremes"}}, &err)) << err;
  for (const double v : kDoubles) {
    for (const int64_t t : {kInts[2], kInts[4]}) {
      ImuSample s;
      s.t_us = t;
      s.acc = Vec3(v, -v, v);
      s.gyr = Vec3(-v, v, 1e300);
      s.has_acc = s.has_gyr = true;
      MagSample m;
      m.t_us = t;
      m.mag = Vec3(v, 1e300, -v);
      TagRead r;
      r.t_us = t;
      r.epc.assign(std::string(Epc::kMaxHex, 'E'));
      r.rssi_dbm = v;
      r.antenna = 255;
      w.write_imu(s);  // an acc and a gyr row, or refused
      w.write_mag(m);
      w.write_tag(r);
    }
  }
  w.close();
  const std::string text = read_file(path);
  ASSERT_EQ(text.find('\0'), std::string::npos);
  std::istringstream in(text);
  std::string line;
  int rows = 0;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#' || line.rfind("t_us", 0) == 0) continue;
    ++rows;
    ASSERT_EQ(line.find_first_not_of("0123456789.,-acgyrmtE"), std::string::npos) << line;
    EXPECT_EQ(std::count(line.begin(), line.end(), ','), 4) << line;
  }
  EXPECT_GT(rows, 0);  // the finite values are written
}

}  // namespace
}  // namespace hips::faults
