// Outputs whose address may not open yet (no DNS at boot, a typo, no route): the address is
// opened on a thread of its own, retried with back-off and reported on the journal; the loop only
// reads an atomic flag and never blocks. A literal address is opened at once, so nothing of a
// first burst of poses is dropped while the thread starts.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "firmware/device/pose_stream.hpp"

namespace hips::device {

/// "1.2.3.4:port" or "[v6]:port" (optionally after "udp://"): opens without a name lookup.
bool is_literal_udp_target(const std::string& target);

/// Calls open() until it succeeds: once at construction when `now` is set, then on a thread of
/// its own, waiting retry_min_ms, doubling up to retry_max_ms, between tries; every new reason is
/// written to diag as "hips run: <what>: <reason> (retrying, navigation goes on)".
class RetryingOpen {
 public:
  using OpenFn = std::function<bool(std::string* err)>;
  RetryingOpen(std::string what, OpenFn open, bool now, std::FILE* diag, int64_t retry_min_ms,
               int64_t retry_max_ms);
  ~RetryingOpen();
  RetryingOpen(const RetryingOpen&) = delete;
  RetryingOpen& operator=(const RetryingOpen&) = delete;

  /// True once open() succeeded (everything it wrote is then visible to the caller).
  bool done() const { return done_.load(std::memory_order_acquire); }
  uint64_t attempts() const { return attempts_.load(); }

 private:
  bool attempt(std::string* err);
  void run();

  std::string what_;
  OpenFn open_;
  std::FILE* diag_;
  int64_t retry_min_ms_, retry_max_ms_;
  std::atomic<bool> done_{false};
  std::atomic<uint64_t> attempts_{0};
  std::mutex mu_;  ///< the retry thread's sleep only (never taken by the loop)
  std::condition_variable cv_;
  bool stop_ = false;
  std::thread thread_;
};

/// The UDP pose output ($PHIPS) over RetryingOpen.
class RetryingUdpOutput final : public PoseOutput {
 public:
  /// target "host:port" ("[v6-address]:port" too). diag: the journal (may be nullptr).
  RetryingUdpOutput(std::string target, std::FILE* diag, int64_t retry_min_ms = 1000,
                    int64_t retry_max_ms = 60'000);

  /// Dropped (counted) until the address is open.
  bool send(const char* line, std::size_t n) override;
  const char* name() const override { return "udp"; }
  bool ready() const { return opener_.done(); }
  uint64_t attempts() const { return opener_.attempts(); }

 private:
  std::string target_;
  UdpPoseOutput out_;
  RetryingOpen opener_;  ///< last: its thread may use target_ and out_ at once
};

/// The unit's CoT output over RetryingOpen: a TAK server or a name that is not reachable yet is
/// retried, never fatal. The settings are checked beforehand (load_unit_config).
class RetryingCotOutput final : public PoseOutput {
 public:
  RetryingCotOutput(const exports::CotOutputSettings& s, const std::string& unit_id,
                    double pose_rate_hz, std::FILE* diag, int64_t retry_min_ms = 1000,
                    int64_t retry_max_ms = 60'000);

  bool send(const char*, std::size_t) override { return true; }
  /// Dropped (counted) until the output is open.
  bool send_pose(const PoseReport& p, const char* line, std::size_t n) override;
  void set_now_us(int64_t t) override { out_.set_now_us(t); }
  const char* name() const override { return "cot"; }
  bool ready() const { return opener_.done(); }
  uint64_t attempts() const { return opener_.attempts(); }

 private:
  exports::CotOutputSettings settings_;
  std::string unit_id_;
  double pose_rate_hz_;
  CotPoseOutput out_;
  RetryingOpen opener_;  ///< last: its thread may use the members above at once
};

}  // namespace hips::device
