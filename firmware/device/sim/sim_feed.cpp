#include "firmware/device/sim/sim_feed.hpp"

#include <ctime>

namespace hips::device::sim {
namespace {
int64_t mono_ns() {
  timespec ts{};
  ::clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}
}  // namespace

bool SimFeed::before_tick() {
  if (hold_ > 0) {
    --hold_;
    return true;
  }
  while (true) {
    if (!have_peek_ && !src_.next(peek_)) return false;
    have_peek_ = false;
    const hal::InputEvent& e = peek_;
    switch (e.kind) {
      case hal::EventKind::kMag: rig_.feed(e.mag); break;
      case hal::EventKind::kTag:
        if (reader_gone_) break;
        if (q_n_ == kQ) {
          ++dropped_tags_;
          break;
        }
        q_[(q_head_ + q_n_++) % kQ] = e.tag;
        ++fed_tags_;
        break;
      case hal::EventKind::kAnnotation: break;
      case hal::EventKind::kImu: {
        if (drop_ > 0) {
          --drop_;
          break;
        }
        if (speed_ > 0.0) {
          if (!paced_) {
            paced_ = true;
            wall0_ns_ = mono_ns();
            t0_us_ = e.imu.t_us;
          }
          const int64_t due =
              wall0_ns_ +
              static_cast<int64_t>(static_cast<double>(e.imu.t_us - t0_us_) * 1000.0 / speed_);
          const int64_t wait = due - mono_ns();
          if (wait > 0) {
            timespec ts{static_cast<time_t>(wait / 1'000'000'000),
                        static_cast<long>(wait % 1'000'000'000)};
            ::nanosleep(&ts, nullptr);
          }
        }
        ImuSample s = e.imu;
        if (!s.has_gyr) s.gyr = Vec3::Zero();
        s.has_gyr = true;
        // The simulated chip cannot sample in the past (a timed-out wait moved its clock on).
        if (s.t_us * 1000 <= rig_.clock.now_ns()) s.t_us = rig_.clock.now_ns() / 1000 + 1;
        rig_.feed(s);
        ++fed_imu_;
        return true;
      }
    }
  }
}

bool SimFeed::poll(TagRead& out) {
  if (q_n_ == 0) return false;
  out = q_[q_head_];
  q_head_ = (q_head_ + 1) % kQ;
  --q_n_;
  return true;
}

drivers::rfid::ReaderHealth SimFeed::health() const {
  drivers::rfid::ReaderHealth h;
  h.disconnected = reader_gone_;
  h.reads = static_cast<uint64_t>(fed_tags_);
  h.dropped_reads = dropped_tags_;
  h.connects = 1;
  return h;
}

}  // namespace hips::device::sim
