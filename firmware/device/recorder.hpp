// The unit's logs off the loop thread (docs/device.md "Logs"): the loop formats each recording,
// track and journal row into a fixed-size single-producer/single-consumer ring (no allocation,
// no lock, no system call; a row that does not fit is dropped and counted), and BackgroundIo,
// on its own thread, does every write, fdatasync, rotation, retention and the state file.
// A failing disk (missing, read-only, full, not a folder) never stops the loop: the rows wait in
// the ring while the I/O thread retries with back-off, reporting each failure on the journal.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <cstdio>
#include <mutex>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "firmware/app/track.hpp"
#include "firmware/device/byte_ring.hpp"
#include "firmware/device/log_fs.hpp"
#include "firmware/device/state_file.hpp"

namespace hips::device {

/// [device] log_* keys (docs/device.md).
struct LogPolicy {
  int64_t max_file_bytes = 64LL << 20;  ///< a log file this big is continued in the next number
  double retention_days = 30.0;         ///< older closed logs are deleted (0 = keep)
  int64_t min_free_bytes =
      128LL << 20;  ///< free-space floor: oldest logs go first, then writing pauses
  int64_t retry_min_us = 1'000'000;  ///< first retry after a failure, doubled up to retry_max_us
  int64_t retry_max_us = 60'000'000;
  int64_t sync_period_us = 1'000'000;  ///< fdatasync period (a power cut loses about this much)
  std::size_t recording_ring_bytes =
      8u << 20;  ///< ~12 min of a 104 Hz recording held while the disk fails
  std::size_t track_ring_bytes = 1u << 20;
};

/// What a channel reports (atomics: read from any thread).
struct LogStats {
  std::atomic<uint64_t> rows{0};           ///< rows accepted into the ring (loop)
  std::atomic<uint64_t> overflow_rows{0};  ///< rows dropped: the ring was full (loop)
  std::atomic<uint64_t> bytes_written{0};
  std::atomic<uint64_t> write_errors{0};  ///< failed creates, writes and syncs
  std::atomic<uint64_t> files_created{0};
  std::atomic<uint64_t> files_removed{0};  ///< by retention or the free-space floor
  std::atomic<uint64_t> syncs{0};
  std::atomic<bool> failing{false};  ///< the last attempt failed; retrying
  std::atomic<int> last_errno{0};
};

/// One log stream: <dir>/<prefix>-NNNN<suffix>. The loop pushes, BackgroundIo writes.
class LogChannel {
 public:
  LogChannel(std::string suffix, std::size_t ring_bytes)
      : suffix_(std::move(suffix)), ring_(ring_bytes) {}
  /// Loop thread: one or more whole rows. False (counted) when the ring has no room.
  bool push(const char* p, std::size_t n) {
    if (!ring_.push(p, n)) {
      stats_.overflow_rows.fetch_add(1, std::memory_order_relaxed);
      return false;
    }
    stats_.rows.fetch_add(1, std::memory_order_relaxed);
    return true;
  }
  const LogStats& stats() const { return stats_; }
  /// The file being written ("" before the first one).
  std::string path() const;
  std::size_t pending_bytes() const { return ring_.size(); }

 private:
  friend class BackgroundIo;
  std::string suffix_;
  ByteRing ring_;
  LogStats stats_;
  // I/O thread only:
  std::vector<std::pair<std::string, std::string>>
      meta_;  ///< recording header (empty: plain_header_)
  std::string plain_header_;
  std::string pending_;  ///< the header of a new file, written before the rows
  std::size_t pending_off_ = 0;
  bool skip_partial_ = false;  ///< the last file ended inside a row: drop its rest
  int handle_ = -1;
  int number_ = 0;
  int64_t next_floor_us_ = 0;
  int64_t bytes_in_file_ = 0;
  bool at_row_start_ = true;  ///< the last byte out was a newline
  bool dirty_ = false;
  int64_t next_sync_us_ = 0, next_retry_us_ = 0, backoff_us_ = 0;
  mutable std::mutex path_mu_;  ///< path_ only (never taken by the loop)
  std::string path_;
};

/// Rows of the track into a LogChannel (formatted on the loop thread, written off it).
class ChannelTrackSink final : public app::TrackSink {
 public:
  explicit ChannelTrackSink(LogChannel& ch) : ch_(ch) {}
  void on_row(const app::TrackRow& row) override;

 private:
  LogChannel& ch_;
  char buf_[512] = {};
};

/// Where the logs go (BackgroundIo::set_logs, before start()).
struct LogSettings {
  std::string dir;
  std::string prefix;                                     ///< the unit id
  std::vector<std::pair<std::string, std::string>> meta;  ///< the recording's header
  bool track = true;
  LogPolicy policy;
};

/// The pose the loop hands over for the state file (the unit id and the recording's path are
/// the I/O thread's own).
struct PoseToSave {
  int64_t wall_ns = 0;  ///< CLOCK_REALTIME now
  int64_t t_us = 0;     ///< the loop's time of the pose
  double x = 0.0, y = 0.0, heading_deg = 0.0, sigma_m = 0.0;
  bool heading_valid = false;  ///< false while the attitude is still aligning
  long steps = 0;
};

/// The I/O thread: writes the channels, syncs them, rotates and prunes the log folder, writes
/// the journal (diag) and the state file. threaded = false does the work inline, from tick()
/// once per sync period and from finish() (tests: deterministic).
/// Note: building file names and the state file allocates -- on this thread, never the loop's.
class BackgroundIo {
 public:
  explicit BackgroundIo(bool threaded = true, LogFs* fs = nullptr, std::FILE* diag = nullptr);
  ~BackgroundIo();
  BackgroundIo(const BackgroundIo&) = delete;
  BackgroundIo& operator=(const BackgroundIo&) = delete;

  void set_logs(const LogSettings& s);
  void set_state_target(const std::string& path, const std::string& unit_id);
  /// Starts the thread (threaded mode).
  void start();
  LogChannel& recording() { return rec_; }
  LogChannel* track() { return track_on_ ? &track_ : nullptr; }

  /// Loop thread: the loop's time (the clock of retries and syncs); inline mode does the work.
  void tick(int64_t now_us);
  /// Loop thread: a line for the journal (stderr). Dropped when the ring is full.
  void journal(const char* line, std::size_t n);
  /// Loop thread: the pose to save (copied; never blocks: skipped when the thread is busy
  /// with the previous one, counted).
  void post_pose(const PoseToSave& p);
  /// End of the mission: every row out, the files synced and closed, the state saved. Waits
  /// at most max_wait_ms for a disk that does not answer.
  void finish(int64_t max_wait_ms = 10'000);

  uint64_t state_writes() const { return state_writes_.load(); }
  uint64_t state_errors() const { return state_errors_.load(); }
  uint64_t state_skipped() const { return state_skipped_.load(); }
  uint64_t passes() const { return passes_.load(); }

 private:
  void run();
  void service(int64_t now_us, bool final_pass);
  void service_channel(LogChannel& c, int64_t now_us, bool final_pass);
  bool open_file(LogChannel& c, int64_t now_us, const std::string& continues);
  bool write_some(LogChannel& c, int64_t now_us);
  bool write_pending(LogChannel& c, int64_t now_us);
  void drop_partial_row(LogChannel& c);
  bool floor_allows(LogChannel& c, int64_t now_us);
  void set_path(LogChannel& c, const std::string& p);
  void close_file(LogChannel& c);
  void fail(LogChannel& c, int err, const char* what, int64_t now_us, bool keep_file);
  void recovered(LogChannel& c);
  void prune(const LogChannel* keep_a, const LogChannel* keep_b);
  bool below_floor();
  void write_state();
  void write_journal();
  void say(const std::string& line);

  bool threaded_;
  PosixLogFs posix_;
  LogFs& fs_;
  std::FILE* diag_;
  LogSettings set_;
  LogChannel rec_{".csv", 64};
  LogChannel track_{".track.csv", 64};
  bool track_on_ = false;
  ByteRing journal_{64u << 10};
  std::atomic<uint64_t> journal_dropped_{0};
  std::atomic<int64_t> now_us_{0};
  int64_t next_inline_us_ = INT64_MIN;
  int64_t next_prune_us_ = 0;

  std::mutex mu_;  ///< the pose slot and the thread's wake-up; the loop only try_locks it
  std::condition_variable cv_, idle_cv_;
  std::thread thread_;
  bool stop_ = false, final_ = false, final_done_ = false;
  bool want_state_ = false;
  SavedPose pose_;
  std::string state_path_;
  std::atomic<uint64_t> state_writes_{0}, state_errors_{0}, state_skipped_{0}, passes_{0};
};

}  // namespace hips::device
