#include "autodt/core/threads.h"

#include <algorithm>
#include <string>
#include <thread>

#include "autodt/core/error.h"

namespace autodt {

int resolve_thread_count(int requested) {
  if (requested < 0 || requested > kMaxThreads) {
    throw UsageError("threads must be between 0 (all cores) and " + std::to_string(kMaxThreads) + ", got " +
                     std::to_string(requested));
  }
  if (requested > 0) return requested;
  return static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
}

}  // namespace autodt
