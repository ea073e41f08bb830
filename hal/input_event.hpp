// What the estimation loop consumes, whatever produced it (drivers on the device, a recording in
// playback). One tagged struct rather than std::variant keeps it trivially copyable and heap-free.
#pragma once

#include "base/types.hpp"

namespace hips::hal {

enum class EventKind : uint8_t { kImu, kMag, kTag, kAnnotation };

struct InputEvent {
  EventKind kind = EventKind::kImu;
  ImuSample imu;    ///< valid when kind == kImu
  MagSample mag;    ///< valid when kind == kMag
  TagRead tag;      ///< valid when kind == kTag
  Annotation note;  ///< valid when kind == kAnnotation
  int64_t t_us() const {
    switch (kind) {
      case EventKind::kImu: return imu.t_us;
      case EventKind::kMag: return mag.t_us;
      case EventKind::kTag: return tag.t_us;
      case EventKind::kAnnotation: return note.t_us;
    }
    return 0;
  }
};

/// A source of input events in time order. next() returns false at the end of the input.
class EventSource {
 public:
  virtual ~EventSource() = default;
  virtual bool next(InputEvent& out) = 0;
};

/// A monotonic clock in nanoseconds (CLOCK_MONOTONIC on the device).
class MonotonicClock {
 public:
  virtual ~MonotonicClock() = default;
  virtual int64_t now_ns() = 0;
};

}  // namespace hips::hal
