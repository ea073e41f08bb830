// The unit's last pose on disk, for a restart mid-mission (a crash, a watchdog restart, a
// battery swap). Written atomically (temp file + fsync + rename + fsync of the folder) so a power
// cut leaves the old or the new file, never a torn one. Text, one `key=value` per line.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

namespace hips::device {

struct SavedPose {
  int64_t wall_ns = 0;      ///< CLOCK_REALTIME at the save (the monotonic clock restarts on reboot)
  int64_t t_us = 0;         ///< the loop's monotonic time of the pose
  double x = 0.0, y = 0.0;  ///< m
  double heading_deg = 0.0;
  bool heading_valid = false;  ///< false while the attitude was still aligning
  double sigma_m = 0.0;
  long steps = 0;
  std::string unit_id;
  std::string recording;  ///< the recording this pose came from
};

/// Writes `path` atomically (path + ".tmp", fsync, rename, fsync of the folder). False with *err.
bool save_pose(const std::string& path, const SavedPose& s, std::string* err);
/// Reads a file written by save_pose. nullopt with *err naming file, line and key when it is
/// absent or damaged (a damaged file is never trusted).
std::optional<SavedPose> load_pose(const std::string& path, std::string* err);

struct ResumePolicy {
  double walk_speed_mps = 1.5;   ///< how fast the wearer may have moved while the unit was down
  double max_downtime_s = 3600;  ///< older than this: a new mission, start fresh
};

struct ResumeDecision {
  bool resume = false;
  double downtime_s = 0.0;
  double sigma_m = 0.0;  ///< saved sigma grown by walk_speed x downtime
  std::string why;       ///< one line for the log
};

/// Whether and how to resume from `s` at wall time now_wall_ns. A saved time in the future
/// (the clock was set back) is taken as zero downtime, noted in `why`.
ResumeDecision decide_resume(const SavedPose& s, int64_t now_wall_ns, const ResumePolicy& p);

int64_t wall_clock_ns();

}  // namespace hips::device
