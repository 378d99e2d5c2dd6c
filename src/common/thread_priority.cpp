#include "common/thread_priority.h"

#if defined(__linux__)
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <cerrno>
#endif

namespace geoflow {

bool lower_this_thread_priority(int steps) {
#if defined(__linux__)
  if (steps <= 0) return false;
  // On Linux the nice value belongs to the thread (its kernel task id), not to the process.
  const auto tid = static_cast<id_t>(syscall(SYS_gettid));
  errno = 0;
  const int current = getpriority(PRIO_PROCESS, tid);
  if (current == -1 && errno != 0) return false;
  return setpriority(PRIO_PROCESS, tid, current + steps) == 0;
#else
  (void)steps;
  return false;
#endif
}

}  // namespace geoflow
