// A small work-sharing loop for the LFD's batches (internal to autodt_lfd).
#pragma once

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

#include "autodt/core/cancel.h"
#include "autodt/core/error.h"
#include "autodt/core/threads.h"

namespace autodt::lfd_detail {

inline int resolve_threads(int threads, std::size_t items) {
  const int t = resolve_thread_count(threads);
  return static_cast<int>(std::max<std::size_t>(1, std::min<std::size_t>(static_cast<std::size_t>(t), items)));
}

// Runs worker(next) on up to `threads` threads (0 = all cores; the caller's thread is one of them).
// Each worker owns its per-thread state (a renderer) and calls next(i) to get the index of the next
// item; next returns false when the items are exhausted, the token is cancelled or a worker failed.
// Afterwards rethrows the first worker's exception, or throws autodt::Cancelled when cancelled.
template <class Worker>
void parallel_for(std::size_t n, int threads, const CancelToken* cancel, const Worker& worker) {
  if (n == 0) {
    if (cancel) cancel->throw_if_cancelled();
    return;
  }
  std::atomic<std::size_t> counter{0};
  std::atomic<bool> failed{false};
  std::exception_ptr error;
  std::mutex error_mutex;
  auto next = [&](std::size_t& i) {
    if (failed.load() || (cancel && cancel->cancelled())) return false;
    i = counter.fetch_add(1);
    return i < n;
  };
  auto run = [&] {
    try {
      worker(next);
    } catch (...) {
      std::lock_guard<std::mutex> lock(error_mutex);
      if (!error) error = std::current_exception();
      failed = true;
    }
  };
  const int t = resolve_threads(threads, n);
  std::vector<std::thread> pool;
  for (int k = 1; k < t; ++k) pool.emplace_back(run);
  run();
  for (auto& th : pool) th.join();
  if (error) std::rethrow_exception(error);
  if (cancel) cancel->throw_if_cancelled();
}

}  // namespace autodt::lfd_detail
