// A log file system for tests: the real one (PosixLogFs) with faults put in front of it, as a
// slow, full, read-only or missing disk shows them: errno per operation (EROFS, ENOSPC, ...),
// a free-space figure, and a gate that holds every write (a stalled SD card) until released.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "firmware/device/log_fs.hpp"

namespace hips::device::test_support {

class FaultyFs final : public LogFs {
 public:
  std::atomic<int> mkdir_errno{0}, create_errno{0}, write_errno{0};
  /// Bytes writable before write_errno-less writes fail with ENOSPC (-1: unlimited).
  std::atomic<int64_t> space_left{-1};
  std::atomic<int64_t> free{-1};  ///< what free_bytes reports (-1 unknown)
  std::atomic<int64_t> now{2'000'000'000};
  std::atomic<int> creates{0}, create_attempts{0}, writes{0};
  std::atomic<int> calls_from_guarded_thread{0};  ///< calls made on guarded() (the loop's thread)

  /// Calls from this thread are counted (the loop thread must never call). A write it makes
  /// during a stall is not held (nobody could release it) but runs `held_on_guarded`, which
  /// models the stall in that thread's own time (e.g. moves the loop's clock on by 2 s).
  void guard_thread(std::thread::id id, std::function<void()> held_on_guarded = {}) {
    guarded_ = id;
    held_on_guarded_ = std::move(held_on_guarded);
  }
  /// Holds every write until release(); entered() tells that the writer is held.
  void stall() {
    std::lock_guard<std::mutex> lk(mu_);
    stalled_ = true;
    entered_ = false;
  }
  void release() {
    {
      std::lock_guard<std::mutex> lk(mu_);
      stalled_ = false;
    }
    cv_.notify_all();
  }
  /// Waits at most `ms` of wall time for a write to be held; true when one is.
  bool wait_entered(int ms) {
    std::unique_lock<std::mutex> lk(mu_);
    return cv_.wait_for(lk, std::chrono::milliseconds(ms), [&] { return entered_; });
  }

  int make_dirs(const std::string& dir) override {
    note();
    return mkdir_errno ? mkdir_errno.load() : real_.make_dirs(dir);
  }
  int create(const std::string& path, int* handle) override {
    note();
    ++create_attempts;
    if (create_errno) return create_errno;
    const int e = real_.create(path, handle);
    if (e == 0) ++creates;
    return e;
  }
  int write(int handle, const char* p, std::size_t n, std::size_t* written) override {
    note();
    ++writes;
    *written = 0;
    hold();
    if (write_errno) return write_errno;
    const int64_t room = space_left.load();
    if (room >= 0 && static_cast<int64_t>(n) > room) {
      const int e = room > 0 ? real_.write(handle, p, static_cast<std::size_t>(room), written) : 0;
      space_left -= static_cast<int64_t>(*written);
      return e ? e : ENOSPC;
    }
    const int e = real_.write(handle, p, n, written);
    if (room >= 0) space_left -= static_cast<int64_t>(*written);
    return e;
  }
  int sync(int handle) override {
    note();
    return real_.sync(handle);
  }
  int close(int handle) override {
    note();
    return real_.close(handle);
  }
  int list(const std::string& dir, std::vector<Entry>* out) override {
    note();
    return real_.list(dir, out);
  }
  int remove(const std::string& path) override {
    note();
    return real_.remove(path);
  }
  int64_t free_bytes(const std::string& dir) override {
    note();
    return free >= 0 ? free.load() : real_.free_bytes(dir);
  }
  int64_t now_s() override { return now; }

 private:
  void note() {
    if (std::this_thread::get_id() == guarded_) ++calls_from_guarded_thread;
  }
  void hold() {
    std::unique_lock<std::mutex> lk(mu_);
    if (!stalled_) return;
    if (std::this_thread::get_id() == guarded_) {
      if (held_on_guarded_) held_on_guarded_();
      return;
    }
    entered_ = true;
    cv_.notify_all();
    // Bounded: a test that never releases fails instead of hanging.
    cv_.wait_for(lk, std::chrono::seconds(10), [&] { return !stalled_; });
  }

  PosixLogFs real_;
  std::thread::id guarded_{};
  std::function<void()> held_on_guarded_;
  std::mutex mu_;
  std::condition_variable cv_;
  bool stalled_ = false, entered_ = false;
};

}  // namespace hips::device::test_support
