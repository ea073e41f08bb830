// Helpers of the fault tests: a synthesised walk (written with hal::RecordingWriter or fed as
// InputEvents), file helpers, and a track sink that checks every row it receives.
#pragma once

#include "tests/support/scratch.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "firmware/app/track.hpp"
#include "hal/input_event.hpp"
#include "hal/playback/recording_writer.hpp"

namespace hips::faults {

/// A walk with known shape: `still_s` standing, then walking at 1.8 steps/s along a gentle
/// left curve (8 deg/s), IMU at imu_hz (acc+gyr), magnetometer at mag_hz, one tag read a
/// second and one annotation. Values as the unit logs them (RecordingWriter::quantize).
struct SynthWalk {
  double seconds = 20.0;
  double still_s = 2.0;
  double imu_hz = 100.0;
  double mag_hz = 50.0;
  int64_t t0_us = 1'000'000;
  bool tags = true;
  double first_tag_s = 0.5;  ///< then one read a second
};

/// The events of the walk, in time order.
inline std::vector<hal::InputEvent> synth_events(const SynthWalk& w) {
  std::vector<hal::InputEvent> out;
  const int64_t imu_dt = static_cast<int64_t>(std::llround(1e6 / w.imu_hz));
  const int64_t mag_dt = static_cast<int64_t>(std::llround(1e6 / w.mag_hz));
  const int64_t end = w.t0_us + static_cast<int64_t>(w.seconds * 1e6);
  const double turn = 8.0 * kDegToRad;  // rad/s while walking
  int64_t t_imu = w.t0_us, t_mag = w.t0_us + 3000,
          t_tag = w.t0_us + static_cast<int64_t>(w.first_tag_s * 1e6);
  bool noted = false;
  while (t_imu < end || t_mag < end) {
    const bool imu_next = t_imu <= t_mag;
    const int64_t t = imu_next ? t_imu : t_mag;
    const double s = static_cast<double>(t - w.t0_us) * 1e-6;
    const bool walking = s > w.still_s;
    const double tw = s - w.still_s;
    const double yaw = walking ? turn * tw : 0.0;
    hal::InputEvent e;
    if (imu_next) {
      ImuSample m;
      m.t_us = t;
      m.has_acc = m.has_gyr = true;
      if (walking) {
        const double ph = 2.0 * kPi * 1.8 * tw;
        m.acc =
            Vec3(0.8 * std::sin(ph + 0.6), 0.3 * std::sin(0.5 * ph), kGravity + 2.2 * std::sin(ph));
        m.gyr =
            Vec3(0.05 * std::sin(0.5 * ph), 0.04 * std::cos(ph), turn + 0.07 * std::sin(0.5 * ph));
      } else {
        m.acc = Vec3(0.01, -0.02, kGravity);
        m.gyr = Vec3(0.002, -0.001, 0.0015);
      }
      e.kind = hal::EventKind::kImu;
      e.imu = hal::RecordingWriter::quantize(m);
      t_imu += imu_dt;
    } else {
      // Earth field 48 uT, dip 60 deg, north = world +y; the sensor turned by yaw.
      const Vec3 h_w(0.0, 24.0, -41.57);
      const double c = std::cos(yaw), sn = std::sin(yaw);
      MagSample m;
      m.t_us = t;
      m.mag = Vec3(c * h_w.x() + sn * h_w.y(), -sn * h_w.x() + c * h_w.y(), h_w.z());
      e.kind = hal::EventKind::kMag;
      e.mag = hal::RecordingWriter::quantize(m);
      t_mag += mag_dt;
    }
    out.push_back(e);
    if (w.tags && t >= t_tag) {
      hal::InputEvent g;
      g.kind = hal::EventKind::kTag;
      g.tag.t_us = t;
      g.tag.epc.assign("E200000000C0000000000001");
      g.tag.rssi_dbm = -52.5;
      g.tag.antenna = 1;
      out.push_back(g);
      t_tag += 1'000'000;
    }
    if (!noted && s > 0.5 * w.seconds) {
      hal::InputEvent n;
      n.kind = hal::EventKind::kAnnotation;
      n.note.t_us = t;
      n.note.set("checkpoint-1");
      out.push_back(n);
      noted = true;
    }
  }
  return out;
}

/// Writes the walk as a recording; false (with a test failure) on an I/O error.
inline bool write_walk(const std::string& path, const SynthWalk& w) {
  hal::RecordingWriter wr;
  std::string err;
  if (!wr.open(path, {{"device", "tests/faults synthesised walk"}, {"step-k", "0.45"}}, &err)) {
    ADD_FAILURE() << err;
    return false;
  }
  for (const auto& e : synth_events(w)) {
    switch (e.kind) {
      case hal::EventKind::kImu: wr.write_imu(e.imu); break;
      case hal::EventKind::kMag: wr.write_mag(e.mag); break;
      case hal::EventKind::kTag: wr.write_tag(e.tag); break;
      case hal::EventKind::kAnnotation: wr.write_note(e.note); break;
    }
  }
  const bool ok = wr.flush(false) && !wr.failed();
  wr.close();
  EXPECT_TRUE(ok) << path;
  return ok;
}

inline std::string read_file(const std::string& path) { return hips::test::slurp(path); }

inline bool write_file(const std::string& path, const std::string& data) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) return false;
  const bool ok = std::fwrite(data.data(), 1, data.size(), f) == data.size();
  return std::fclose(f) == 0 && ok;
}

/// A per-test file name in the build tree (safe under ctest -j).
inline std::string temp_path(const std::string& name) {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  return std::string(HIPS_BINARY_DIR) + "/faults_" + info->test_suite_name() + "_" + info->name() +
         "_" + name;
}

/// Counts the track rows and checks that every one is finite.
class CheckingSink final : public app::TrackSink {
 public:
  void on_row(const app::TrackRow& r) override {
    ++rows;
    if (r.event == app::TrackEvent::kStart) ++starts;
    if (r.event == app::TrackEvent::kEnd) ++ends;
    if (!(std::isfinite(r.x) && std::isfinite(r.y) && std::isfinite(r.heading_deg) &&
          std::isfinite(r.var_x) && std::isfinite(r.var_y) && std::isfinite(r.cov_xy)))
      ++nonfinite;
    if (r.t_us < last_t) ++backwards;
    last_t = r.t_us;
  }
  void on_attitude(int64_t, const Quat& q) override {
    if (!(std::abs(q.norm() - 1.0) < 1e-6)) ++non_unit;
  }
  long rows = 0, starts = 0, ends = 0, nonfinite = 0, backwards = 0, non_unit = 0;
  int64_t last_t = INT64_MIN;
};

}  // namespace hips::faults
