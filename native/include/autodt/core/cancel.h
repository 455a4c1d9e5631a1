// Cooperative cancellation and progress reporting shared by every slow operation.
#pragma once

#include <atomic>
#include <functional>
#include <map>
#include <string>

namespace autodt {

// A flag set from any thread (a signal handler, a UI) and polled by long operations, which then
// throw autodt::Cancelled at the next safe point.
class CancelToken {
public:
  void cancel() noexcept { cancelled_.store(true, std::memory_order_relaxed); }
  bool cancelled() const noexcept { return cancelled_.load(std::memory_order_relaxed); }
  // Throws autodt::Cancelled when cancelled.
  void throw_if_cancelled() const;

private:
  std::atomic<bool> cancelled_{false};
};

// One progress event of a long operation. `total` is 0 when unknown; `eta_s` is negative when
// unknown.
struct ProgressEvent {
  std::string stage;                       // e.g. "vae_source", "simnet", "cyclegan", "lfd"
  long iteration = 0;                      // 1-based count of finished steps in this stage
  long total = 0;
  std::map<std::string, double> losses;    // named scalar values (losses, metrics)
  double elapsed_s = 0.0;                  // since the stage started
  double eta_s = -1.0;                     // estimated seconds left in this stage
  std::string message;                     // optional free text (e.g. "augmented source to 50 shapes")
};

using ProgressCallback = std::function<void(const ProgressEvent&)>;

}  // namespace autodt
