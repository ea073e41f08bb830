#include "firmware/device/realtime.hpp"

#include <sched.h>
#include <sys/mman.h>

#include <cerrno>
#include <cstring>

namespace hips::device {

RealtimeResult setup_realtime(int priority) {
  RealtimeResult r;
  if (::mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
    r.locked = true;
  } else {
    r.warnings += std::string("mlockall: ") + std::strerror(errno) +
                  " (pages may be swapped or faulted in mid-loop)\n";
  }
  sched_param sp{};
  const int lo = ::sched_get_priority_min(SCHED_FIFO), hi = ::sched_get_priority_max(SCHED_FIFO);
  sp.sched_priority = priority < lo ? lo : (priority > hi ? hi : priority);
  if (::sched_setscheduler(0, SCHED_FIFO, &sp) == 0) {
    r.fifo = true;
  } else {
    r.warnings += std::string("sched_setscheduler(SCHED_FIFO, ") +
                  std::to_string(sp.sched_priority) + "): " + std::strerror(errno) +
                  " (running with the normal scheduler)\n";
  }
  return r;
}

}  // namespace hips::device
