#include "vcgan/stage_reporter.h"

#include "autodt/core/memory.h"

namespace autodt::vcgan {

StageReporter::StageReporter(std::string stage, const ProgressCallback& progress, const CancelToken* cancel)
    : stage_(std::move(stage)), progress_(progress), cancel_(cancel), start_(std::chrono::steady_clock::now()) {
  note_activity("training stage " + stage_);
}

double StageReporter::elapsed() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

void StageReporter::check_cancelled() const {
  if (cancel_) cancel_->throw_if_cancelled();
}

void StageReporter::step(long iteration, long total, const std::map<std::string, double>& losses, bool force) {
  check_cancelled();
  if (!progress_) return;
  const double t = elapsed();
  if (!force && iteration != total && last_emit_ >= 0 && t - last_emit_ < 0.1) return;
  last_emit_ = t;
  ProgressEvent e;
  e.stage = stage_;
  e.iteration = iteration;
  e.total = total;
  e.losses = losses;
  e.elapsed_s = t;
  e.eta_s = (iteration > 0 && total > 0) ? t / iteration * (total - iteration) : -1.0;
  progress_(e);
}

void StageReporter::message(const std::string& text) {
  if (!progress_) return;
  ProgressEvent e;
  e.stage = stage_;
  e.elapsed_s = elapsed();
  e.message = text;
  progress_(e);
}

}  // namespace autodt::vcgan
