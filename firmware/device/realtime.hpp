// Real-time set-up of the loop thread where the system permits it.
#pragma once

#include <string>

namespace hips::device {

struct RealtimeResult {
  bool locked = false;   ///< mlockall(MCL_CURRENT | MCL_FUTURE) succeeded
  bool fifo = false;     ///< SCHED_FIFO at the asked priority
  std::string warnings;  ///< what was not permitted (one line each), empty when all worked
};

/// mlockall + sched_setscheduler(0, SCHED_FIFO, priority). Never fails hard: without the
/// rights (no CAP_SYS_NICE / RLIMIT_RTPRIO, RLIMIT_MEMLOCK) the loop runs as a normal process
/// and the result says so (the caller logs it as a warning).
RealtimeResult setup_realtime(int priority);

}  // namespace hips::device
