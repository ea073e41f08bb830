#include "firmware/device/udp_retry.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>

#include <algorithm>
#include <chrono>

namespace hips::device {

namespace {

/// "1.2.3.4:port" or "[v6]:port": an address that opens without a name lookup (never blocks).
bool is_numeric_target(const std::string& target) {
  const std::size_t colon = target.rfind(':');
  if (colon == std::string::npos) return false;
  std::string host = target.substr(0, colon);
  if (host.size() >= 2 && host.front() == '[' && host.back() == ']') host = host.substr(1, host.size() - 2);
  unsigned char addr[sizeof(in6_addr)];
  return ::inet_pton(AF_INET, host.c_str(), addr) == 1 || ::inet_pton(AF_INET6, host.c_str(), addr) == 1;
}

}  // namespace

RetryingUdpOutput::RetryingUdpOutput(std::string target, std::FILE* diag, int64_t retry_min_ms,
                                     int64_t retry_max_ms)
    : target_(std::move(target)), diag_(diag), retry_min_ms_(retry_min_ms), retry_max_ms_(retry_max_ms) {
  // A literal address opens at once, so the first poses are not dropped while a thread starts.
  if (is_numeric_target(target_)) {
    auto o = std::make_unique<UdpPoseOutput>();
    attempts_.fetch_add(1);
    if (o->open(target_, nullptr)) {
      out_ = std::move(o);
      ready_.store(out_.get(), std::memory_order_release);
      return;
    }
  }
  thread_ = std::thread([this] { run(); });
}

RetryingUdpOutput::~RetryingUdpOutput() {
  {
    std::lock_guard<std::mutex> lk(mu_);
    stop_ = true;
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
}

bool RetryingUdpOutput::send(const char* line, std::size_t n) {
  UdpPoseOutput* o = ready_.load(std::memory_order_acquire);
  if (!o) {
    ++errors_;
    return false;
  }
  const bool ok = o->send(line, n);
  ++(ok ? sent_ : errors_);
  return ok;
}

void RetryingUdpOutput::run() {
  int64_t wait_ms = retry_min_ms_;
  std::string last_err;
  std::unique_lock<std::mutex> lk(mu_);
  while (!stop_) {
    lk.unlock();
    auto o = std::make_unique<UdpPoseOutput>();
    std::string err;
    attempts_.fetch_add(1);
    const bool ok = o->open(target_, &err);
    lk.lock();
    if (ok) {
      out_ = std::move(o);
      ready_.store(out_.get(), std::memory_order_release);
      if (diag_ && !last_err.empty()) std::fprintf(diag_, "hips run: output.udp %s: resolved, sending\n", target_.c_str());
      return;
    }
    if (diag_ && err != last_err)
      std::fprintf(diag_, "hips run: output.udp: %s (retrying, navigation goes on)\n", err.c_str());
    last_err = err;
    cv_.wait_for(lk, std::chrono::milliseconds(wait_ms), [&] { return stop_; });
    wait_ms = std::min(2 * wait_ms, retry_max_ms_);
  }
}

}  // namespace hips::device
