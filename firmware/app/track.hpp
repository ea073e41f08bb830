// The track (docs/formats.md section 3): what the navigator outputs, and the CSV writer.
#pragma once

#include <cstdio>
#include <string>

#include "firmware/estimation/activity.hpp"
#include "firmware/estimation/types.hpp"

namespace hips::app {

enum class TrackEvent : uint8_t { kNone, kStart, kStep, kTag, kActivity, kEnd };

inline const char* track_event_name(TrackEvent e) {
  switch (e) {
    case TrackEvent::kStart: return "start";
    case TrackEvent::kStep: return "step";
    case TrackEvent::kTag: return "tag";
    case TrackEvent::kActivity: return "activity";
    case TrackEvent::kEnd: return "end";
    case TrackEvent::kNone: break;
  }
  return "";
}

struct TrackRow {
  int64_t t_us = 0;
  double x = 0.0, y = 0.0, z = 0.0;
  double heading_deg = 0.0;
  double var_x = 0.0, cov_xy = 0.0, var_y = 0.0;
  est::Activity activity = est::Activity::kStill;
  long steps = 0;
  double step_len_m = std::nan("");  ///< set on step rows only
  TrackEvent event = TrackEvent::kNone;
};

/// Receives what the navigator produces. Implementations must not block the loop.
class TrackSink {
 public:
  virtual ~TrackSink() = default;
  virtual void on_row(const TrackRow& row) = 0;
  /// The attitude after every IMU sample (q_ws), for --attitude-out. Default: ignored.
  virtual void on_attitude(int64_t /*t_us*/, const Quat& /*q_ws*/) {}
};

/// Formats one row as CSV (fixed decimals: deterministic, byte for byte) through the bounded
/// writer of base/text_writer.hpp. Returns its length, 0 when it does not fit in `size`.
std::size_t format_track_row(const TrackRow& r, char* buf, std::size_t size);
/// Room for any row: twelve fields of at most ~320 characters (a finite double in fixed form).
inline constexpr std::size_t kTrackRowMax = 4096;
inline constexpr const char* kTrackHeader =
    "t_us,x,y,z,heading_deg,var_x,cov_xy,var_y,activity,steps,step_len_m,event\n";

/// Writes rows (and optionally attitudes) to stdio streams.
class CsvTrackWriter final : public TrackSink {
 public:
  CsvTrackWriter(std::FILE* track, std::FILE* attitude);
  void on_row(const TrackRow& row) override;
  void on_attitude(int64_t t_us, const Quat& q) override;
  bool failed() const { return failed_; }
  long rows() const { return rows_; }

 private:
  std::FILE* track_;
  std::FILE* attitude_;
  bool failed_ = false;
  long rows_ = 0;
};

}  // namespace hips::app
