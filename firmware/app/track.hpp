// The navigator's output: the sink interface and the CSV writer of the track format
// (docs/formats.md section 3; its row and formatting are firmware/exports/track.hpp).
#pragma once

#include <cstdio>
#include <string>

#include "firmware/estimation/types.hpp"
#include "firmware/exports/track.hpp"

namespace hips::app {

// The row and its formatting are the track format's (firmware/exports/track.hpp).
using exports::format_track_row;
using exports::kTrackHeader;
using exports::kTrackRowMax;
using exports::TrackEvent;
using exports::TrackRow;

/// Receives what the navigator produces. Implementations must not block the loop.
class TrackSink {
 public:
  virtual ~TrackSink() = default;
  virtual void on_row(const TrackRow& row) = 0;
  /// The attitude after every IMU sample (q_ws), for --attitude-out. Default: ignored.
  virtual void on_attitude(int64_t /*t_us*/, const Quat& /*q_ws*/) {}
};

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
