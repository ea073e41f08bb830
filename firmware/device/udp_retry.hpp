// The UDP pose output as the unit needs it: the address (IPv4, IPv6 or a name) is resolved on a
// thread of its own, retried with back-off while it cannot be (no DNS yet, a typo, no route),
// and reported on the journal; the loop's send() only reads an atomic pointer and never blocks.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "firmware/device/pose_stream.hpp"

namespace hips::device {

class RetryingUdpOutput final : public PoseOutput {
 public:
  /// target "host:port" ("[v6-address]:port" too). diag: the journal (may be nullptr).
  RetryingUdpOutput(std::string target, std::FILE* diag, int64_t retry_min_ms = 1000,
                    int64_t retry_max_ms = 60'000);
  ~RetryingUdpOutput() override;
  RetryingUdpOutput(const RetryingUdpOutput&) = delete;
  RetryingUdpOutput& operator=(const RetryingUdpOutput&) = delete;

  /// Dropped (counted) until the address is resolved.
  bool send(const char* line, std::size_t n) override;
  const char* name() const override { return "udp"; }
  bool ready() const { return ready_.load(std::memory_order_acquire) != nullptr; }
  uint64_t attempts() const { return attempts_.load(); }

 private:
  void run();

  std::string target_;
  std::FILE* diag_;
  int64_t retry_min_ms_, retry_max_ms_;
  std::unique_ptr<UdpPoseOutput> out_;
  std::atomic<UdpPoseOutput*> ready_{nullptr};
  std::atomic<uint64_t> attempts_{0};
  std::mutex mu_;  ///< the resolver's sleep only (never taken by the loop)
  std::condition_variable cv_;
  bool stop_ = false;
  std::thread thread_;
};

}  // namespace hips::device
