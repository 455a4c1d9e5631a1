#include "autodt/direct/direct_match.h"

#include "autodt/core/error.h"

namespace autodt {
DirectCorrespondence add_direct_term(const std::vector<AcapFeatures>& source, const std::vector<AcapFeatures>& target,
                                     const Eigen::MatrixXd& relative_views, const Eigen::MatrixXd& direct_errors,
                                     Correspondence views_alone, const DirectFit& fit, bool fit_holds,
                                     const CorrespondenceOptions& options) {
  CorrespondenceOptions summed_options = options;
  summed_options.hubness = 0;  // each term was corrected on its own
  Correspondence summed =
      correspond(source, target, summed_cross_terms(relative_views, options.hubness, direct_errors, 0), summed_options);
  DirectCorrespondence out;
  out.fit = fit;
  out.views_distortion = views_alone.score;
  out.summed_distortion = summed.score;
  out.direct_term = fit_holds || out.summed_distortion <= out.views_distortion;
  out.correspondence = out.direct_term ? std::move(summed) : std::move(views_alone);
  return out;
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
  Correspondence views = correspond(p.source, p.target, p.relative_views, solve);
  const Eigen::MatrixXd errors = direct_transfer_errors(transfer, source_shapes, target_shapes, threads, cancel, progress);
  const DirectFit fit = direct_fit(errors, views.partner);
  if (max_rank <= 0) {
    DirectCorrespondence out;
    out.fit = fit;
    out.views_distortion = views.score;
    out.correspondence = std::move(views);
    return out;
  }
  return add_direct_term(p.source, p.target, p.relative_views, errors, std::move(views), fit, fit.rank_share() < max_rank,
                         solve);
}

}  // namespace autodt
