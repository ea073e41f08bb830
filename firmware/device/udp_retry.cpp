#include "firmware/device/udp_retry.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>

#include <algorithm>
#include <chrono>
#include <string_view>

#include "base/parse.hpp"

namespace hips::device {

bool is_literal_udp_target(const std::string& target) {
  std::string_view t = target;
  if (t.substr(0, 6) == "udp://") t.remove_prefix(6);
  std::string host;
  uint16_t port = 0;
  if (!base::parse_host_port(t, host, port, nullptr)) return false;
  unsigned char addr[sizeof(in6_addr)];
  return ::inet_pton(AF_INET, host.c_str(), addr) == 1 ||
         ::inet_pton(AF_INET6, host.c_str(), addr) == 1;
}

RetryingOpen::RetryingOpen(std::string what, OpenFn open, bool now, std::FILE* diag,
                           int64_t retry_min_ms, int64_t retry_max_ms)
    : what_(std::move(what)),
      open_(std::move(open)),
      diag_(diag),
      retry_min_ms_(retry_min_ms),
      retry_max_ms_(retry_max_ms) {
  if (now && attempt(nullptr)) return;
  thread_ = std::thread([this] { run(); });
}

RetryingOpen::~RetryingOpen() {
  {
    std::lock_guard<std::mutex> lk(mu_);
    stop_ = true;
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
}

bool RetryingOpen::attempt(std::string* err) {
  attempts_.fetch_add(1);
  if (!open_(err)) return false;
  done_.store(true, std::memory_order_release);
  return true;
}

void RetryingOpen::run() {
  int64_t wait_ms = retry_min_ms_;
  std::string last_err;
  std::unique_lock<std::mutex> lk(mu_);
  while (!stop_) {
    lk.unlock();
    std::string err;
    const bool ok = attempt(&err);
    lk.lock();
    if (ok) {
      if (diag_ && !last_err.empty())
        std::fprintf(diag_, "hips run: %s: open, sending\n", what_.c_str());
      return;
    }
    if (diag_ && err != last_err)
      std::fprintf(diag_, "hips run: %s: %s (retrying, navigation goes on)\n", what_.c_str(),
                   err.c_str());
    last_err = err;
    cv_.wait_for(lk, std::chrono::milliseconds(wait_ms), [&] { return stop_; });
    wait_ms = std::min(2 * wait_ms, retry_max_ms_);
  }
}

RetryingUdpOutput::RetryingUdpOutput(std::string target, std::FILE* diag, int64_t retry_min_ms,
                                     int64_t retry_max_ms)
    : target_(std::move(target)),
      opener_(
          "output.udp", [this](std::string* err) { return out_.open(target_, err); },
          is_literal_udp_target(target_), diag, retry_min_ms, retry_max_ms) {}

bool RetryingUdpOutput::send(const char* line, std::size_t n) {
  if (!opener_.done()) {
    ++errors_;
    return false;
  }
  const bool ok = out_.send(line, n);
  ++(ok ? sent_ : errors_);
  return ok;
}

RetryingCotOutput::RetryingCotOutput(const exports::CotOutputSettings& s,
                                     const std::string& unit_id, double pose_rate_hz,
                                     std::FILE* diag, int64_t retry_min_ms, int64_t retry_max_ms)
    : settings_(s),
      unit_id_(unit_id),
      pose_rate_hz_(pose_rate_hz),
      opener_(
          "output.cot",
          [this](std::string* err) { return out_.open(settings_, unit_id_, pose_rate_hz_, err); },
          is_literal_udp_target(s.target), diag, retry_min_ms, retry_max_ms) {}

bool RetryingCotOutput::send_pose(const PoseReport& p, const char* line, std::size_t n) {
  if (!opener_.done()) {
    ++errors_;
    return false;
  }
  const bool ok = out_.send_pose(p, line, n);
  ++(ok ? sent_ : errors_);
  return ok;
}

}  // namespace hips::device
