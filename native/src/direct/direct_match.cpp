#include "autodt/direct/direct_match.h"

#include "autodt/core/error.h"
#include "autodt/lfd/lfd.h"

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
  const auto ds = lfd_descriptors(source_shapes, s.F, threads, progress, cancel);
  const auto dt = lfd_descriptors(target_shapes, t.F, threads, progress, cancel);
  const auto rest_ds = lfd_descriptors({s.V}, s.F, 1, {}, cancel).front();
  const auto rest_dt = lfd_descriptors({t.V}, t.F, 1, {}, cancel).front();
  const auto fs = AcapExtractor(s.V, s.F).features(source_shapes, threads, {}, cancel);
  const auto ft = AcapExtractor(t.V, t.F).features(target_shapes, threads, {}, cancel);
  const Eigen::MatrixXd relative = relative_view_distances(ds, rest_ds, dt, rest_dt);

  DirectCorrespondence out;
  out.correspondence = correspond(fs, ft, relative, options);
  const Eigen::MatrixXd errors = direct_transfer_errors(transfer, source_shapes, target_shapes, threads, cancel);
  out.fit = direct_fit(errors, out.correspondence.partner);
  out.direct_term = out.fit.rank_share() < max_rank;
  if (out.direct_term) out.correspondence = correspond_with_direct_term(fs, ft, relative, errors, options);
  return out;
}

}  // namespace autodt
