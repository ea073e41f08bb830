#include "firmware/device/recorder.hpp"

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>

#include "hal/playback/recording_writer.hpp"

namespace hips::device {

std::string LogChannel::path() const {
  std::lock_guard<std::mutex> lk(path_mu_);
  return path_;
}

void ChannelTrackSink::on_row(const app::TrackRow& row) {
  const std::size_t n = app::format_track_row(row, buf_, sizeof buf_);
  if (n > 0 && n < sizeof buf_) ch_.push(buf_, n);
}

BackgroundIo::BackgroundIo(bool threaded, LogFs* fs, std::FILE* diag)
    : threaded_(threaded), fs_(fs ? *fs : posix_), diag_(diag) {}

BackgroundIo::~BackgroundIo() {
  if (thread_.joinable()) {
    {
      std::lock_guard<std::mutex> lk(mu_);
      stop_ = true;
    }
    cv_.notify_all();
    thread_.join();
  }
  close_file(rec_);
  close_file(track_);
}

void BackgroundIo::set_logs(const LogSettings& s) {
  set_ = s;
  rec_.ring_.allocate(s.policy.recording_ring_bytes);
  rec_.meta_ = s.meta;
  track_on_ = s.track;
  track_.ring_.allocate(s.track ? s.policy.track_ring_bytes : 64);
  track_.plain_header_ = app::kTrackHeader;
}

void BackgroundIo::set_state_target(const std::string& path, const std::string& unit_id) {
  std::lock_guard<std::mutex> lk(mu_);
  state_path_ = path;
  pose_.unit_id = unit_id;
}

void BackgroundIo::start() {
  if (threaded_ && !thread_.joinable()) thread_ = std::thread([this] { run(); });
}

void BackgroundIo::tick(int64_t now_us) {
  now_us_.store(now_us, std::memory_order_relaxed);
  if (threaded_) return;
  if (next_inline_us_ == INT64_MIN) next_inline_us_ = now_us + set_.policy.sync_period_us;
  if (now_us < next_inline_us_) return;
  next_inline_us_ = now_us + set_.policy.sync_period_us;
  service(now_us, false);
}

void BackgroundIo::journal(const char* line, std::size_t n) {
  if (!journal_.push(line, n)) journal_dropped_.fetch_add(1, std::memory_order_relaxed);
}

void BackgroundIo::post_pose(const PoseToSave& p) {
  std::unique_lock<std::mutex> lk(mu_, std::try_to_lock);
  if (!lk.owns_lock() || want_state_) {
    ++state_skipped_;  // the previous save is still pending: the next period tries again
    return;
  }
  pose_.wall_ns = p.wall_ns;
  pose_.t_us = p.t_us;
  pose_.x = p.x;
  pose_.y = p.y;
  pose_.heading_deg = p.heading_deg;
  pose_.heading_valid = p.heading_valid;
  pose_.sigma_m = p.sigma_m;
  pose_.steps = p.steps;
  want_state_ = true;
  lk.unlock();
  if (!threaded_) write_state();
}

void BackgroundIo::finish(int64_t max_wait_ms) {
  if (!threaded_ || !thread_.joinable()) {
    service(now_us_.load(), true);
    return;
  }
  std::unique_lock<std::mutex> lk(mu_);
  final_ = true;
  cv_.notify_all();
  idle_cv_.wait_for(lk, std::chrono::milliseconds(max_wait_ms), [&] { return final_done_; });
  if (!final_done_ && diag_)
    std::fprintf(diag_, "hips run: logs: the disk did not answer within %lld ms at the end\n",
                 static_cast<long long>(max_wait_ms));
}

void BackgroundIo::run() {
  std::unique_lock<std::mutex> lk(mu_);
  while (!stop_) {
    const bool fin = final_ && !final_done_;
    lk.unlock();
    service(now_us_.load(std::memory_order_relaxed), fin);
    lk.lock();
    if (fin) {
      final_done_ = true;
      idle_cv_.notify_all();
    }
    cv_.wait_for(lk, std::chrono::milliseconds(20),
                 [&] { return stop_ || want_state_ || (final_ && !final_done_); });
  }
}

void BackgroundIo::service(int64_t now_us, bool final_pass) {
  passes_.fetch_add(1, std::memory_order_relaxed);
  write_journal();
  service_channel(rec_, now_us, final_pass);
  if (track_on_) service_channel(track_, now_us, final_pass);
  if (now_us >= next_prune_us_ && (rec_.handle_ >= 0 || track_.handle_ >= 0)) {
    next_prune_us_ = now_us + 60'000'000;
    prune(&rec_, &track_);
  }
  write_state();
  write_journal();
}

void BackgroundIo::service_channel(LogChannel& c, int64_t now_us, bool final_pass) {
  const bool due = final_pass || now_us >= c.next_retry_us_;
  if (c.handle_ < 0) {
    if (c.ring_.size() == 0 || !due) return;  // no file before the first row
    // After a failure that closed the file, the next one names it: together they are complete.
    if (!open_file(c, now_us, c.number_ > 0 ? c.path() : "")) return;
  }
  if (!due || !floor_allows(c, now_us) || !write_some(c, now_us)) {
    if (final_pass) close_file(c);
    return;
  }
  if (c.dirty_ && (final_pass || now_us >= c.next_sync_us_)) {
    c.next_sync_us_ = now_us + set_.policy.sync_period_us;
    const int e = fs_.sync(c.handle_);
    if (e != 0) {
      // What the kernel could not write back may be lost: continue in a new file.
      fail(c, e, "fdatasync", now_us, e == ENOSPC || e == EDQUOT);
      if (final_pass) close_file(c);
      return;
    }
    c.dirty_ = false;
    c.stats_.syncs.fetch_add(1, std::memory_order_relaxed);
  }
  if (final_pass) close_file(c);
}

void BackgroundIo::set_path(LogChannel& c, const std::string& p) {
  std::lock_guard<std::mutex> lk(c.path_mu_);
  c.path_ = p;
}

bool BackgroundIo::open_file(LogChannel& c, int64_t now_us, const std::string& continues) {
  const int de = fs_.make_dirs(set_.dir);
  if (de != 0) {
    fail(c, de, "log folder", now_us, false);
    return false;
  }
  // The track takes the number of the recording it belongs to (or the next free one).
  const int first = (&c == &track_ && rec_.number_ > 0) ? rec_.number_ : std::max(1, c.number_);
  for (int n = first; n < 100000; ++n) {
    char num[16];
    std::snprintf(num, sizeof num, "-%04d", n);
    const std::string path = set_.dir + "/" + set_.prefix + num + c.suffix_;
    int h = -1;
    const int e = fs_.create(path, &h);
    if (e == EEXIST) continue;
    if (e != 0) {
      set_path(c, path);
      fail(c, e, "create", now_us, false);
      return false;
    }
    c.handle_ = h;
    c.number_ = n;
    set_path(c, path);
    c.bytes_in_file_ = 0;
    c.stats_.files_created.fetch_add(1, std::memory_order_relaxed);
    if (c.plain_header_.empty()) {
      auto meta = c.meta_;
      if (!continues.empty()) meta.emplace_back("continues", continues);
      c.pending_ = hal::recording_header(meta);
    } else {
      c.pending_ = c.plain_header_;
    }
    c.pending_off_ = 0;
    if (c.skip_partial_) drop_partial_row(c);
    c.next_sync_us_ = now_us + set_.policy.sync_period_us;
    if (diag_ && c.stats_.files_created.load() == 1 && &c == &rec_)
      say("hips run: recording " + path);
    return true;
  }
  fail(c, ENFILE, "no free file number", now_us, false);
  return false;
}

void BackgroundIo::drop_partial_row(LogChannel& c) {
  c.skip_partial_ = false;
  const char* p = nullptr;
  std::size_t n;
  while ((n = c.ring_.peek(&p)) > 0) {
    const void* nl = std::memchr(p, '\n', n);
    if (nl) {
      c.ring_.consume(static_cast<std::size_t>(static_cast<const char*>(nl) - p) + 1);
      return;
    }
    c.ring_.consume(n);
  }
}

bool BackgroundIo::write_pending(LogChannel& c, int64_t now_us) {
  while (c.pending_off_ < c.pending_.size()) {
    std::size_t w = 0;
    const int e = fs_.write(c.handle_, c.pending_.data() + c.pending_off_,
                            c.pending_.size() - c.pending_off_, &w);
    c.pending_off_ += w;
    c.bytes_in_file_ += static_cast<int64_t>(w);
    if (w > 0) c.dirty_ = true;
    if (e != 0) {
      fail(c, e, "write", now_us, e == ENOSPC || e == EDQUOT);
      return false;
    }
  }
  return true;
}

bool BackgroundIo::write_some(LogChannel& c, int64_t now_us) {
  if (!write_pending(c, now_us)) return false;
  const char* p = nullptr;
  std::size_t n;
  while ((n = c.ring_.peek(&p)) > 0) {
    if (c.bytes_in_file_ >= set_.policy.max_file_bytes) {
      if (c.at_row_start_) {  // rotation: the next part names the one it continues
        const std::string prev = c.path();
        close_file(c);
        if (!open_file(c, now_us, prev) || !write_pending(c, now_us)) return false;
        continue;
      }
      const void* nl = std::memchr(p, '\n', n);  // finish the row first
      if (nl) n = static_cast<std::size_t>(static_cast<const char*>(nl) - p) + 1;
    }
    std::size_t w = 0;
    const int e = fs_.write(c.handle_, p, n, &w);
    if (w > 0) {
      c.at_row_start_ = p[w - 1] == '\n';
      c.ring_.consume(w);
      c.bytes_in_file_ += static_cast<int64_t>(w);
      c.dirty_ = true;
      c.stats_.bytes_written.fetch_add(w, std::memory_order_relaxed);
    }
    if (e != 0) {
      // A full disk keeps the file (the rest follows when there is room again); any other
      // error continues in a new file.
      fail(c, e, "write", now_us, e == ENOSPC || e == EDQUOT);
      return false;
    }
  }
  recovered(c);
  return true;
}

bool BackgroundIo::floor_allows(LogChannel& c, int64_t now_us) {
  if (set_.policy.min_free_bytes <= 0 || now_us < c.next_floor_us_) return true;
  c.next_floor_us_ = now_us + set_.policy.sync_period_us;
  if (!below_floor()) return true;
  prune(&rec_, &track_);
  if (below_floor()) {
    fail(c, ENOSPC, "free-space floor", now_us, true);
    c.next_floor_us_ = 0;  // check again at the retry
    return false;
  }
  return true;
}

void BackgroundIo::close_file(LogChannel& c) {
  if (c.handle_ < 0) return;
  fs_.close(c.handle_);
  c.handle_ = -1;
  c.pending_.clear();
  c.pending_off_ = 0;
  if (!c.at_row_start_) c.skip_partial_ = true;
  c.at_row_start_ = true;
  c.dirty_ = false;
}

void BackgroundIo::fail(LogChannel& c, int err, const char* what, int64_t now_us, bool keep_file) {
  c.stats_.write_errors.fetch_add(1, std::memory_order_relaxed);
  c.stats_.last_errno.store(err, std::memory_order_relaxed);
  c.stats_.failing.store(true, std::memory_order_relaxed);
  const LogPolicy& p = set_.policy;
  c.backoff_us_ = c.backoff_us_ == 0 ? p.retry_min_us : std::min(2 * c.backoff_us_, p.retry_max_us);
  c.next_retry_us_ = now_us + c.backoff_us_;
  if (!keep_file && c.handle_ >= 0) {
    close_file(c);
    // A file that never got a byte is no log: gone, so that retries do not pile files up.
    if (c.bytes_in_file_ == 0 && fs_.remove(c.path()) == 0) set_path(c, "");
  }
  const std::string where = c.path().empty() ? set_.dir : c.path();
  say("hips run: log " + where + ": " + what + " failed: " + std::strerror(err) + "; " +
      std::to_string(c.ring_.size() / 1024) + " kB held in memory, retrying in " +
      std::to_string(c.backoff_us_ / 1'000'000) + " s (navigation goes on)");
}

void BackgroundIo::recovered(LogChannel& c) {
  if (!c.stats_.failing.load(std::memory_order_relaxed)) return;
  c.stats_.failing.store(false, std::memory_order_relaxed);
  c.backoff_us_ = 0;
  say("hips run: log " + c.path() + ": writing again");
}

bool BackgroundIo::below_floor() {
  if (set_.policy.min_free_bytes <= 0) return false;
  const int64_t free = fs_.free_bytes(set_.dir);
  return free >= 0 && free < set_.policy.min_free_bytes;
}

void BackgroundIo::prune(const LogChannel* keep_a, const LogChannel* keep_b) {
  std::vector<LogFs::Entry> files;
  if (fs_.list(set_.dir, &files) != 0) return;
  const std::string head = set_.prefix + "-";
  const std::string open_a = keep_a->handle_ >= 0 ? keep_a->path() : "";
  const std::string open_b = keep_b->handle_ >= 0 ? keep_b->path() : "";
  std::vector<LogFs::Entry> logs;
  for (auto& f : files) {
    const std::string path = set_.dir + "/" + f.name;
    const bool ours = f.name.rfind(head, 0) == 0 && f.name.size() > 4 &&
                      f.name.compare(f.name.size() - 4, 4, ".csv") == 0;
    if (ours && path != open_a && path != open_b) logs.push_back(f);
  }
  std::sort(logs.begin(), logs.end(), [](const LogFs::Entry& a, const LogFs::Entry& b) {
    return a.mtime_s != b.mtime_s ? a.mtime_s < b.mtime_s : a.name < b.name;
  });
  const int64_t max_age_s = static_cast<int64_t>(set_.policy.retention_days * 86400.0);
  const int64_t now_s = fs_.now_s();
  for (const auto& f : logs) {
    const bool too_old = max_age_s > 0 && now_s - f.mtime_s > max_age_s;
    if (!too_old && !below_floor()) break;  // oldest first: the rest is younger
    if (fs_.remove(set_.dir + "/" + f.name) == 0) {
      rec_.stats_.files_removed.fetch_add(1, std::memory_order_relaxed);
      say("hips run: log " + set_.dir + "/" + f.name + ": removed (" +
          (too_old ? "older than log_retention_days" : "below log_min_free_mb") + ")");
    }
  }
}

void BackgroundIo::write_state() {
  std::unique_lock<std::mutex> lk(mu_);
  if (!want_state_ || state_path_.empty()) {
    want_state_ = false;
    return;
  }
  SavedPose copy = pose_;
  const std::string path = state_path_;
  lk.unlock();
  copy.recording = rec_.path();
  std::string err;
  const bool ok = save_pose(path, copy, &err);
  lk.lock();
  want_state_ = false;
  if (ok) {
    ++state_writes_;
  } else {
    if (state_errors_++ == 0) say("hips run: state file: " + err + " (retried every period)");
  }
}

void BackgroundIo::write_journal() {
  const char* p = nullptr;
  std::size_t n;
  while ((n = journal_.peek(&p)) > 0) {
    if (diag_) std::fwrite(p, 1, n, diag_);
    journal_.consume(n);
  }
  if (diag_) std::fflush(diag_);
}

void BackgroundIo::say(const std::string& line) {
  if (!diag_) return;
  std::fprintf(diag_, "%s\n", line.c_str());
  std::fflush(diag_);
}

}  // namespace hips::device
