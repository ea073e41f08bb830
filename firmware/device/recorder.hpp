// Recording of every loop input (formats.md section 1) with power-cut safety, and the background
// I/O thread that does the slow, blocking parts (fdatasync, the state file) off the loop.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdio>
#include <mutex>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "firmware/device/state_file.hpp"
#include "hal/playback/recording_writer.hpp"

namespace hips::device {

/// Runs fdatasync() of the open logs and the atomic state-file write on its own thread, so a
/// slow SD card never stalls the loop. threaded = false does the work inline (tests).
/// Note: the state write builds strings (allocates) -- on this thread, never on the loop's.
class BackgroundIo {
 public:
  explicit BackgroundIo(bool threaded = true);
  ~BackgroundIo();
  BackgroundIo(const BackgroundIo&) = delete;
  BackgroundIo& operator=(const BackgroundIo&) = delete;

  /// Asks for fdatasync(fd) (slot 0: recording, 1: track). Never blocks the caller.
  void request_sync(int slot, int fd);
  /// Forgets a slot; waits for a sync of it in progress (call before closing the fd).
  void drop(int slot);
  /// Hands over the pose to save (copied into fixed storage; never blocks: skipped when the
  /// thread is busy with it, counted).
  void post_pose(const std::string* path, int64_t wall_ns, int64_t t_us, double x, double y,
                 double heading_deg, bool heading_valid, double sigma_m, long steps);
  void set_state_target(const std::string& path, const std::string& unit_id,
                        const std::string& recording);
  /// Waits until everything requested so far is done.
  void wait_idle();

  uint64_t syncs() const { return syncs_.load(); }
  uint64_t sync_errors() const { return sync_errors_.load(); }
  /// Slot whose last sync failed (-1 none): the owner stops writing it.
  bool sync_failed(int slot) const { return slot_failed_[slot].load(); }
  uint64_t state_writes() const { return state_writes_.load(); }
  uint64_t state_errors() const { return state_errors_.load(); }
  uint64_t state_skipped() const { return state_skipped_.load(); }
  std::string last_error() const;

 private:
  void run();
  void do_work(std::unique_lock<std::mutex>& lk);

  bool threaded_;
  mutable std::mutex mu_;
  std::condition_variable cv_, idle_cv_;
  std::thread thread_;
  bool stop_ = false, busy_ = false;
  int fd_[2] = {-1, -1};
  bool want_sync_[2] = {false, false};
  std::atomic<bool> slot_failed_[2];
  bool want_state_ = false;
  SavedPose pose_;  ///< strings sized once by set_state_target
  std::string state_path_;
  std::string error_;
  std::atomic<uint64_t> syncs_{0}, sync_errors_{0}, state_writes_{0}, state_errors_{0},
      state_skipped_{0};
};

struct RecorderStats {
  uint64_t rows = 0;          ///< rows written
  uint64_t dropped_rows = 0;  ///< rows not written because logging stopped
  uint64_t write_errors = 0;  ///< failed writes / flushes / syncs (the first one stops logging)
  uint64_t flushes = 0;
  bool stopped = false;       ///< logging stopped after an error
};

class Recorder {
 public:
  Recorder(BackgroundIo* io, std::FILE* diag) : io_(io), diag_(diag) {}
  ~Recorder();
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  /// Creates the first free <dir>/<prefix>-NNNN.csv (O_EXCL: never overwrites a file) and writes
  /// the header. *path_out gets its name. False with *err.
  bool open_new(const std::string& dir, const std::string& prefix,
                const std::vector<std::pair<std::string, std::string>>& meta, std::string* err);
  int number() const { return number_; }
  /// Writes to an already open stream (tests: a stream on /dev/full). Owned from now on.
  bool attach(std::FILE* f, const std::string& name,
              const std::vector<std::pair<std::string, std::string>>& meta);

  void write_imu(const ImuSample& s);
  void write_mag(const MagSample& s);
  void write_tag(const TagRead& r);
  /// Called every loop tick: fflush once per flush_period_us and asks the I/O thread for the
  /// fdatasync, so a power cut loses at most about one period.
  void tick(int64_t now_us);
  /// Final fflush + fsync (inline) and close.
  void close();

  bool active() const { return f_ != nullptr && !stats_.stopped; }
  const RecorderStats& stats() const { return stats_; }
  const std::string& path() const { return path_; }
  int64_t flush_period_us = 1'000'000;

 private:
  void check(bool ok, const char* what);
  void stop(const char* what);

  BackgroundIo* io_;
  std::FILE* diag_;
  std::FILE* f_ = nullptr;
  hal::RecordingWriter w_;
  std::string path_;
  int number_ = 0;
  RecorderStats stats_;
  int64_t next_flush_us_ = INT64_MIN;
};

/// Opens the first free <dir>/<prefix>-NNNN<suffix> with NNNN >= first, exclusively (O_EXCL:
/// an existing file is never overwritten). nullptr with *err.
std::FILE* create_numbered(const std::string& dir, const std::string& prefix,
                           const std::string& suffix, int first, std::string* path_out,
                           std::string* err, int* number_out = nullptr);

}  // namespace hips::device
