// Finder of the segments of a recording where the IMU readings are steady: at rest (static
// poses of a six-position test) or turning at a constant rate (turntable). Thresholds are in
// physical units and windows in seconds (docs/math.md section 1): any rate from 50 to 500 Hz.
#pragma once

#include <string>
#include <vector>

#include "firmware/estimation/types.hpp"

namespace hips::calibration {

// Defaults: a real IMU at rest (BROAD's, 286 Hz) shows 0.06 m/s^2 and 0.002 rad/s per axis;
// a slow hand wobble of 2 deg shows 0.04 rad/s over a pose, so the gyro limit carries the
// motion test when the accelerometer limit must stay above the noise.
struct SegmentParams {
  double block_s = 0.1;         ///< block over which the local spread is judged
  double min_duration_s = 2.0;  ///< shortest accepted segment (after trimming)
  double trim_s = 0.5;          ///< dropped at each end of a run (handling transients)
  double acc_std_max = 0.15;    ///< m/s^2, per axis, over a block and over the whole segment
  double gyro_std_max = 0.01;   ///< rad/s, per axis, idem
  double max_gap_s = 0.5;       ///< a longer gap in the samples splits a run
};

enum class RejectReason : uint8_t { kMoving, kTooShort };

/// One steady segment: statistics over all its samples.
struct Segment {
  int64_t t0_us = 0, t1_us = 0;                          ///< first and last sample
  long n = 0;                                            ///< IMU samples
  Vec3 acc_mean = Vec3::Zero(), acc_std = Vec3::Zero();  ///< m/s^2
  Vec3 gyr_mean = Vec3::Zero(), gyr_std = Vec3::Zero();  ///< rad/s (zero when no gyro)
  bool has_gyr = false;
  double duration_s() const { return 1e-6 * static_cast<double>(t1_us - t0_us); }
};

struct RejectedSegment {
  Segment seg;
  RejectReason reason = RejectReason::kMoving;
  std::string why;  ///< e.g. "moving: acc std 0.21 m/s^2 > 0.05 over the segment"
};

struct SegmentReport {
  std::vector<Segment> accepted;
  std::vector<RejectedSegment> rejected;
  long imu_samples = 0;
};

/// Accumulates IMU samples (in time order) into blocks, then finds the steady segments.
/// Offline tool code: it keeps one small record per block (not per sample).
class SegmentFinder {
 public:
  explicit SegmentFinder(const SegmentParams& p = SegmentParams{}) : p_(p) {}
  void add(const ImuSample& s);
  SegmentReport finish() const;

  /// Welford statistics of one block (public for the merge helpers).
  struct Stats {
    long n = 0;
    Vec3 acc_mean = Vec3::Zero(), acc_m2 = Vec3::Zero();
    Vec3 gyr_mean = Vec3::Zero(), gyr_m2 = Vec3::Zero();
    long n_gyr = 0;
    int64_t t0_us = 0, t1_us = 0;
    void add(const ImuSample& s);
    void merge(const Stats& o);
  };

 private:
  bool block_quiet(const Stats& b) const;
  SegmentParams p_;
  std::vector<Stats> blocks_;
  Stats cur_;
  bool have_cur_ = false;
  long samples_ = 0;
};

const char* reject_reason_name(RejectReason r);

/// Runs the finder over a recording file. False (with *err naming the file) when the file is
/// unreadable or holds no accelerometer samples. Mag samples are collected into *mag if given.
bool find_segments(const std::string& path, const SegmentParams& p, SegmentReport* out,
                   std::string* err, std::vector<MagSample>* mag = nullptr,
                   std::vector<ImuSample>* imu = nullptr);

}  // namespace hips::calibration
