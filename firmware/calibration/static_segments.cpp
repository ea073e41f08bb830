#include "firmware/calibration/static_segments.hpp"

#include <cstdio>

#include "hal/playback/recording_reader.hpp"

namespace hips::calibration {
namespace {

int64_t us_of(double s) { return static_cast<int64_t>(s * 1e6 + 0.5); }

Vec3 std_of(const Vec3& m2, long n) {
  if (n < 2) return Vec3::Zero();
  return (m2 / static_cast<double>(n - 1)).cwiseSqrt();
}

Segment to_segment(const SegmentFinder::Stats& s) {
  Segment g;
  g.t0_us = s.t0_us;
  g.t1_us = s.t1_us;
  g.n = s.n;
  g.acc_mean = s.acc_mean;
  g.acc_std = std_of(s.acc_m2, s.n);
  g.has_gyr = s.n_gyr > 0;
  g.gyr_mean = s.gyr_mean;
  g.gyr_std = std_of(s.gyr_m2, s.n_gyr);
  return g;
}

}  // namespace

const char* reject_reason_name(RejectReason r) {
  switch (r) {
    case RejectReason::kMoving: return "moving";
    case RejectReason::kTooShort: return "too short";
  }
  return "?";
}

void SegmentFinder::Stats::add(const ImuSample& s) {
  if (n == 0) t0_us = s.t_us;
  t1_us = s.t_us;
  ++n;
  const Vec3 d = s.acc - acc_mean;
  acc_mean += d / static_cast<double>(n);
  acc_m2 += d.cwiseProduct(s.acc - acc_mean);
  if (s.has_gyr) {
    ++n_gyr;
    const Vec3 dg = s.gyr - gyr_mean;
    gyr_mean += dg / static_cast<double>(n_gyr);
    gyr_m2 += dg.cwiseProduct(s.gyr - gyr_mean);
  }
}

// Chan et al. pairwise combination of mean and sum of squared deviations.
void SegmentFinder::Stats::merge(const Stats& o) {
  if (o.n == 0) return;
  if (n == 0) {
    *this = o;
    return;
  }
  const double na = static_cast<double>(n), nb = static_cast<double>(o.n);
  const Vec3 d = o.acc_mean - acc_mean;
  acc_mean += d * (nb / (na + nb));
  acc_m2 += o.acc_m2 + d.cwiseProduct(d) * (na * nb / (na + nb));
  if (o.n_gyr > 0) {
    if (n_gyr == 0) {
      gyr_mean = o.gyr_mean;
      gyr_m2 = o.gyr_m2;
    } else {
      const double ga = static_cast<double>(n_gyr), gb = static_cast<double>(o.n_gyr);
      const Vec3 dg = o.gyr_mean - gyr_mean;
      gyr_mean += dg * (gb / (ga + gb));
      gyr_m2 += o.gyr_m2 + dg.cwiseProduct(dg) * (ga * gb / (ga + gb));
    }
    n_gyr += o.n_gyr;
  }
  n += o.n;
  t0_us = std::min(t0_us, o.t0_us);
  t1_us = std::max(t1_us, o.t1_us);
}

void SegmentFinder::add(const ImuSample& s) {
  if (!s.has_acc) return;
  ++samples_;
  if (have_cur_) {
    const bool gap = s.t_us - cur_.t1_us > us_of(p_.max_gap_s);
    if (gap || s.t_us - cur_.t0_us >= us_of(p_.block_s)) {
      blocks_.push_back(cur_);
      cur_ = Stats{};
      have_cur_ = false;
    }
  }
  cur_.add(s);
  have_cur_ = true;
}

bool SegmentFinder::block_quiet(const Stats& b) const {
  if (b.n < 3) return false;
  const Vec3 sa = std_of(b.acc_m2, b.n);
  if (sa.maxCoeff() > p_.acc_std_max) return false;
  if (b.n_gyr >= 3 && std_of(b.gyr_m2, b.n_gyr).maxCoeff() > p_.gyro_std_max) return false;
  return true;
}

SegmentReport SegmentFinder::finish() const {
  SegmentReport rep;
  rep.imu_samples = samples_;
  std::vector<Stats> blocks = blocks_;
  if (have_cur_) blocks.push_back(cur_);
  const int64_t gap_us = us_of(p_.max_gap_s), trim_us = us_of(p_.trim_s);
  std::size_t i = 0;
  while (i < blocks.size()) {
    if (!block_quiet(blocks[i])) {
      ++i;
      continue;
    }
    std::size_t j = i + 1;  // run [i, j) of quiet, contiguous blocks
    while (j < blocks.size() && block_quiet(blocks[j]) &&
           blocks[j].t0_us - blocks[j - 1].t1_us <= gap_us)
      ++j;
    const int64_t run_t0 = blocks[i].t0_us, run_t1 = blocks[j - 1].t1_us;
    Stats seg;
    for (std::size_t k = i; k < j; ++k)
      if (blocks[k].t0_us >= run_t0 + trim_us && blocks[k].t1_us <= run_t1 - trim_us)
        seg.merge(blocks[k]);
    const double run_s = 1e-6 * static_cast<double>(run_t1 - run_t0);
    const double seg_s = 1e-6 * static_cast<double>(seg.t1_us - seg.t0_us);
    if (seg.n == 0 || seg_s < p_.min_duration_s) {
      // A quiet moment during handling is no pose: only runs of 0.5 s or more are reported.
      if (run_s >= 0.5) {
        RejectedSegment r;
        Stats whole;
        for (std::size_t k = i; k < j; ++k) whole.merge(blocks[k]);
        r.seg = to_segment(whole);
        r.reason = RejectReason::kTooShort;
        char buf[160];
        std::snprintf(buf, sizeof buf, "too short: %.2f s after trimming, need %.2f s",
                      seg.n ? seg_s : 0.0, p_.min_duration_s);
        r.why = buf;
        rep.rejected.push_back(std::move(r));
      }
    } else {
      const Segment g = to_segment(seg);
      char buf[200];
      buf[0] = '\0';
      if (g.acc_std.maxCoeff() > p_.acc_std_max)
        std::snprintf(buf, sizeof buf, "moving: acc std %.3f m/s^2 > %.3f over the segment",
                      g.acc_std.maxCoeff(), p_.acc_std_max);
      else if (g.has_gyr && g.gyr_std.maxCoeff() > p_.gyro_std_max)
        std::snprintf(buf, sizeof buf, "moving: gyro std %.3f deg/s > %.3f over the segment",
                      g.gyr_std.maxCoeff() * kRadToDeg, p_.gyro_std_max * kRadToDeg);
      if (buf[0] != '\0') {
        RejectedSegment r;
        r.seg = g;
        r.reason = RejectReason::kMoving;
        r.why = buf;
        rep.rejected.push_back(std::move(r));
      } else {
        rep.accepted.push_back(g);
      }
    }
    i = j;
  }
  return rep;
}

bool find_segments(const std::string& path, const SegmentParams& p, SegmentReport* out,
                   std::string* err, std::vector<MagSample>* mag, std::vector<ImuSample>* imu) {
  hal::RecordingReader reader(path, stderr, 5);
  if (!reader.ok()) {
    if (err) *err = reader.error();
    return false;
  }
  SegmentFinder finder(p);
  hal::InputEvent e;
  while (reader.next(e)) {
    if (e.kind == hal::EventKind::kImu) {
      finder.add(e.imu);
      if (imu && e.imu.has_acc) imu->push_back(e.imu);
    } else if (e.kind == hal::EventKind::kMag && mag) {
      mag->push_back(e.mag);
    }
  }
  reader.report_summary();
  *out = finder.finish();
  if (out->imu_samples == 0 && (!mag || mag->empty())) {
    if (err) *err = path + ": no usable accelerometer or magnetometer samples";
    return false;
  }
  return true;
}

}  // namespace hips::calibration
