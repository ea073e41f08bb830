// The track format (docs/formats.md section 3), the estimator's output: its row, the writer's
// formatting (app::CsvTrackWriter and the unit's recorder use it) and the reader.
// Header-driven: columns may come in any order, unknown columns are ignored, optional columns
// may be absent or empty. A bad row is reported as "file:line: field 'name': reason", skipped,
// and counted; the read fails only when the header is unusable or no row is left. Values outside
// the physical ranges (base/ranges.hpp: positions, heading, variances) are bad rows; a UTF-8
// BOM is accepted; lines are read bounded (64 KiB).
#pragma once

#include <cmath>
#include <cstdint>
#include <functional>
#include <iosfwd>
#include <limits>
#include <string>
#include <vector>

#include "firmware/estimation/types.hpp"

namespace hips::exports {

/// Why a row was written. kOther: a name this reader does not know (formats may grow).
enum class TrackEvent : uint8_t { kNone, kStart, kStep, kTag, kActivity, kEnd, kOther };

const char* to_string(TrackEvent e);  ///< "", "start", "step", "tag", "activity", "end", "other"

/// One row of a track. Optional values that the file does not give are NaN (or kUnknown); the
/// navigator sets every field it writes.
struct TrackRow {
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  int64_t t_us = 0;          ///< monotonic clock of the recording, microseconds
  double x = 0.0;            ///< m, world ENU east
  double y = 0.0;            ///< m, world ENU north
  double z = kNaN;           ///< m, up (NaN when the track has no z)
  double heading_deg = 0.0;  ///< CCW from +x, (-180, 180]
  double var_x = kNaN;       ///< m^2
  double cov_xy = kNaN;      ///< m^2
  double var_y = kNaN;       ///< m^2
  Activity activity = Activity::kUnknown;
  int64_t steps = 0;         ///< cumulative foot contacts since the start
  double step_len_m = kNaN;  ///< set on step rows only
  TrackEvent event = TrackEvent::kNone;
  /// The estimated mounting: the walking direction's angle from the body x axis, deg, as the
  /// gait has shown it so far (MountEstimator); NaN (an empty field) until it is found.
  double mount_deg = kNaN;

  /// True when var_x and var_y are finite (cov_xy missing counts as 0).
  bool has_cov() const { return std::isfinite(var_x) && std::isfinite(var_y); }
  /// The 2x2 position covariance (NaN-filled when has_cov() is false).
  Mat2 cov() const;
};

/// Formats one row as CSV (fixed decimals: deterministic, byte for byte) through the bounded
/// writer of base/text_writer.hpp. Returns its length, 0 when it does not fit in `size`.
std::size_t format_track_row(const TrackRow& r, char* buf, std::size_t size);
/// Room for any row: thirteen fields of at most ~320 characters (a finite double in fixed form).
inline constexpr std::size_t kTrackRowMax = 4096;
inline constexpr const char* kTrackHeader =
    "t_us,x,y,z,heading_deg,var_x,cov_xy,var_y,activity,steps,step_len_m,event,mount_deg\n";

struct Track {
  std::vector<TrackRow> rows;
  bool has_z = false, has_cov = false, has_activity = false, has_step_len = false;
};

struct TrackReadReport {
  std::vector<std::string> errors;  ///< "file:line: ..." messages, at most max_messages kept
  long rows_ok = 0;
  long rows_bad = 0;  ///< includes rows whose time went backwards
  long rows_backwards = 0;
  std::string fatal;  ///< why the read failed (empty on success)
};

/// Reads a track from `in`; `name` is used in messages. Returns false (report.fatal says why)
/// when the header lacks a required column or no usable row is left.
bool read_track_csv(std::istream& in, const std::string& name, Track& out, TrackReadReport& report,
                    std::size_t max_messages = 50);
/// The same, streaming: each good row goes to on_row instead of out.rows (out gets the header's
/// has_* flags only), so memory does not grow with the file.
bool read_track_csv_rows(std::istream& in, const std::string& name, Track& out,
                         const std::function<void(const TrackRow&)>& on_row,
                         TrackReadReport& report, std::size_t max_messages = 50);
/// Same, from a file path (a file that cannot be opened is fatal).
bool read_track_csv(const std::string& path, Track& out, TrackReadReport& report,
                    std::size_t max_messages = 50);

}  // namespace hips::exports
