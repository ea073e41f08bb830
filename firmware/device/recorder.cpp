#include "firmware/device/recorder.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace hips::device {

// ---------------------------------------------------------------- BackgroundIo

BackgroundIo::BackgroundIo(bool threaded) : threaded_(threaded) {
  slot_failed_[0] = false;
  slot_failed_[1] = false;
  if (threaded_) thread_ = std::thread([this] { run(); });
}

BackgroundIo::~BackgroundIo() {
  if (threaded_) {
    {
      std::lock_guard<std::mutex> lk(mu_);
      stop_ = true;
    }
    cv_.notify_all();
    thread_.join();
  }
}

void BackgroundIo::request_sync(int slot, int fd) {
  std::unique_lock<std::mutex> lk(mu_);
  fd_[slot] = fd;
  want_sync_[slot] = true;
  if (!threaded_) {
    do_work(lk);
    return;
  }
  lk.unlock();
  cv_.notify_one();
}

void BackgroundIo::drop(int slot) {
  std::unique_lock<std::mutex> lk(mu_);
  idle_cv_.wait(lk, [&] { return !busy_; });
  fd_[slot] = -1;
  want_sync_[slot] = false;
}

void BackgroundIo::set_state_target(const std::string& path, const std::string& unit_id,
                                    const std::string& recording) {
  std::lock_guard<std::mutex> lk(mu_);
  state_path_ = path;
  pose_.unit_id = unit_id;
  pose_.recording = recording;
}

void BackgroundIo::post_pose(const std::string* path, int64_t wall_ns, int64_t t_us, double x,
                             double y, double heading_deg, bool heading_valid, double sigma_m,
                             long steps) {
  (void)path;
  std::unique_lock<std::mutex> lk(mu_, std::try_to_lock);
  if (!lk.owns_lock() || (busy_ && want_state_)) {
    ++state_skipped_;  // the previous save is still running: the next period tries again
    return;
  }
  pose_.wall_ns = wall_ns;
  pose_.t_us = t_us;
  pose_.x = x;
  pose_.y = y;
  pose_.heading_deg = heading_deg;
  pose_.heading_valid = heading_valid;
  pose_.sigma_m = sigma_m;
  pose_.steps = steps;
  want_state_ = true;
  if (!threaded_) {
    do_work(lk);
    return;
  }
  lk.unlock();
  cv_.notify_one();
}

void BackgroundIo::wait_idle() {
  std::unique_lock<std::mutex> lk(mu_);
  idle_cv_.wait(lk, [&] { return !busy_ && !want_sync_[0] && !want_sync_[1] && !want_state_; });
}

std::string BackgroundIo::last_error() const {
  std::lock_guard<std::mutex> lk(mu_);
  return error_;
}

void BackgroundIo::run() {
  std::unique_lock<std::mutex> lk(mu_);
  while (!stop_) {
    cv_.wait(lk, [&] { return stop_ || want_sync_[0] || want_sync_[1] || want_state_; });
    do_work(lk);
  }
  do_work(lk);  // what was asked before the stop
}

// Called with the lock held; releases it around the blocking calls.
void BackgroundIo::do_work(std::unique_lock<std::mutex>& lk) {
  busy_ = true;
  for (int slot = 0; slot < 2; ++slot) {
    if (!want_sync_[slot] || fd_[slot] < 0) {
      want_sync_[slot] = false;
      continue;
    }
    const int fd = fd_[slot];
    want_sync_[slot] = false;
    lk.unlock();
    const int rc = ::fdatasync(fd);
    const int e = errno;
    lk.lock();
    // EINVAL: the file cannot be synced (a pipe, /dev/null): nothing to make durable.
    if (rc != 0 && e != EINVAL) {
      ++sync_errors_;
      slot_failed_[slot] = true;
      error_ = std::string("fdatasync: ") + std::strerror(e);
    } else {
      ++syncs_;
    }
  }
  if (want_state_ && !state_path_.empty()) {
    SavedPose copy = pose_;
    const std::string path = state_path_;
    want_state_ = false;
    lk.unlock();
    std::string err;
    const bool ok = save_pose(path, copy, &err);
    lk.lock();
    if (ok) {
      ++state_writes_;
    } else {
      ++state_errors_;
      error_ = err;
    }
  }
  want_state_ = false;
  busy_ = false;
  idle_cv_.notify_all();
}

// ---------------------------------------------------------------- Recorder

std::FILE* create_numbered(const std::string& dir, const std::string& prefix,
                           const std::string& suffix, int first, std::string* path_out,
                           std::string* err, int* number_out) {
  for (int n = first < 1 ? 1 : first; n < 100000; ++n) {
    char num[16];
    std::snprintf(num, sizeof num, "%04d", n);
    const std::string path = dir + "/" + prefix + "-" + num + suffix;
    const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
    if (fd < 0) {
      if (errno == EEXIST) continue;
      if (err) *err = path + ": cannot create: " + std::strerror(errno);
      return nullptr;
    }
    std::FILE* f = ::fdopen(fd, "wb");
    if (!f) {
      ::close(fd);
      if (err) *err = path + ": fdopen: " + std::strerror(errno);
      return nullptr;
    }
    if (path_out) *path_out = path;
    if (number_out) *number_out = n;
    return f;
  }
  if (err) *err = dir + ": no free file number for " + prefix;
  return nullptr;
}

Recorder::~Recorder() { close(); }

bool Recorder::open_new(const std::string& dir, const std::string& prefix,
                        const std::vector<std::pair<std::string, std::string>>& meta,
                        std::string* err) {
  std::string path;
  std::FILE* f = create_numbered(dir, prefix, ".csv", 1, &path, err, &number_);
  if (!f) return false;
  if (!attach(f, path, meta)) {
    if (err) *err = path + ": cannot write the header";
    return false;
  }
  return true;
}

bool Recorder::attach(std::FILE* f, const std::string& name,
                      const std::vector<std::pair<std::string, std::string>>& meta) {
  close();
  f_ = f;
  path_ = name;
  stats_ = RecorderStats{};
  // A stream without a descriptor (tests: fopencookie) cannot be fsynced; it is flushed only.
  const bool ok = w_.attach(f, meta) && w_.flush(fileno(f) >= 0);
  check(ok, "header");
  return ok;
}

void Recorder::stop(const char* what) {
  if (stats_.stopped) return;
  stats_.stopped = true;
  ++stats_.write_errors;
  if (diag_)
    std::fprintf(diag_, "hips run: recording %s: %s failed (%s): logging stopped, the loop goes on\n",
                 path_.c_str(), what, std::strerror(errno));
  if (io_) io_->drop(0);
  w_.close();
  if (f_) std::fclose(f_);
  f_ = nullptr;
}

void Recorder::check(bool ok, const char* what) {
  if (!ok || w_.failed()) stop(what);
}

void Recorder::write_imu(const ImuSample& s) {
  if (!active()) {
    ++stats_.dropped_rows;
    return;
  }
  check(w_.write_imu(s), "write");
  if (active()) ++stats_.rows;
}

void Recorder::write_mag(const MagSample& s) {
  if (!active()) {
    ++stats_.dropped_rows;
    return;
  }
  check(w_.write_mag(s), "write");
  if (active()) ++stats_.rows;
}

void Recorder::write_tag(const TagRead& r) {
  if (!active()) {
    ++stats_.dropped_rows;
    return;
  }
  check(w_.write_tag(r), "write");
  if (active()) ++stats_.rows;
}

void Recorder::tick(int64_t now_us) {
  if (!active()) return;
  if (io_ && io_->sync_failed(0)) {
    errno = EIO;
    stop("fdatasync");
    return;
  }
  if (next_flush_us_ == INT64_MIN) next_flush_us_ = now_us + flush_period_us;
  if (now_us < next_flush_us_) return;
  next_flush_us_ = now_us + flush_period_us;
  // fflush here (a copy into the page cache: fast); the fdatasync on the I/O thread.
  check(w_.flush(io_ == nullptr && fileno(f_) >= 0), "flush");
  if (!active()) return;
  ++stats_.flushes;
  if (io_ && fileno(f_) >= 0) io_->request_sync(0, fileno(f_));
}

void Recorder::close() {
  if (!f_) return;
  if (io_) io_->drop(0);
  check(w_.flush(fileno(f_) >= 0), "final flush");
  if (!f_) return;
  w_.close();
  if (std::fclose(f_) != 0) {
    ++stats_.write_errors;
    if (diag_) std::fprintf(diag_, "hips run: recording %s: close failed: %s\n", path_.c_str(), std::strerror(errno));
  }
  f_ = nullptr;
}

}  // namespace hips::device
