#include "autodt/direct/direct_match.h"

#include "autodt/core/error.h"

namespace autodt {

Correspondence correspond_with_direct_term(const std::vector<AcapFeatures>& source,
                                           const std::vector<AcapFeatures>& target,
                                           const Eigen::MatrixXd& relative_views, const Eigen::MatrixXd& direct_errors,
                                           const CorrespondenceOptions& options) {
  CorrespondenceOptions summed = options;
  summed.hubness = 0;  // each term was corrected on its own
  return correspond(source, target, summed_cross_terms(relative_views, options.hubness, direct_errors, 0), summed);
}

DirectCorrespondence correspond_with_direct(const DirectTransfer& transfer, const std::vector<MatrixX3d>& source_shapes,
                                            const std::vector<MatrixX3d>& target_shapes, double max_rank, int threads,
                                            const ProgressCallback& progress, const CancelToken* cancel,
                                            const CorrespondenceOptions& options) {
  if (!(max_rank >= 0 && max_rank <= 1)) throw UsageError("pose correspondence: max_rank lies outside [0, 1]");
  const Mesh& s = transfer.source_rest();
  const Mesh& t = transfer.target_rest();
  const PoseSignals p = pose_signals(source_shapes, s.V, s.F, target_shapes, t.V, t.F, threads, progress, cancel);

  CorrespondenceOptions solve = options;
  if (!solve.progress) solve.progress = progress;
  if (!solve.cancel) solve.cancel = cancel;
  DirectCorrespondence out;
  out.correspondence = correspond(p.source, p.target, p.relative_views, solve);
  const Eigen::MatrixXd errors = direct_transfer_errors(transfer, source_shapes, target_shapes, threads, cancel, progress);
  out.fit = direct_fit(errors, out.correspondence.partner);
  out.direct_term = out.fit.rank_share() < max_rank;
  if (out.direct_term)
    out.correspondence = correspond_with_direct_term(p.source, p.target, p.relative_views, errors, solve);
  return out;
}

}  // namespace autodt
