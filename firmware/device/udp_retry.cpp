#include "firmware/device/udp_retry.hpp"

#include <algorithm>
#include <chrono>

namespace hips::device {

RetryingUdpOutput::RetryingUdpOutput(std::string target, std::FILE* diag, int64_t retry_min_ms,
                                     int64_t retry_max_ms)
    : target_(std::move(target)), diag_(diag), retry_min_ms_(retry_min_ms), retry_max_ms_(retry_max_ms) {
  thread_ = std::thread([this] { run(); });
}

RetryingUdpOutput::~RetryingUdpOutput() {
  {
    std::lock_guard<std::mutex> lk(mu_);
    stop_ = true;
  }
  cv_.notify_all();
  thread_.join();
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
