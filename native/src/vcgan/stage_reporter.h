// Progress and cancellation of one training stage (private to autodt_vcgan).
#pragma once

#include <chrono>
#include <map>
#include <string>

#include "autodt/core/cancel.h"

namespace autodt::vcgan {

// Sends a stage's progress events at most every 0.1 s (and always the last one) and polls the
// cancel token at each step.
class StageReporter {
public:
  StageReporter(std::string stage, const ProgressCallback& progress, const CancelToken* cancel);
  // Throws autodt::Cancelled when cancelled.
  void step(long iteration, long total, const std::map<std::string, double>& losses, bool force = false);
  void message(const std::string& text);
  // Throws autodt::Cancelled when cancelled.
  void check_cancelled() const;
  double elapsed() const;
  const std::string& stage() const { return stage_; }
  const ProgressCallback& progress() const { return progress_; }
  const CancelToken* cancel() const { return cancel_; }

private:
  std::string stage_;
  const ProgressCallback& progress_;
  const CancelToken* cancel_;
  std::chrono::steady_clock::time_point start_;
  double last_emit_ = -1.0;
};

}  // namespace autodt::vcgan
