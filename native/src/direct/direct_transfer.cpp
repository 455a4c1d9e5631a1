#include "autodt/direct/direct_transfer.h"

#include <algorithm>
#include <string>
#include <utility>

#include "acap/topology.h"
#include "autodt/core/error.h"
#include "autodt/eval/evaluate.h"
#include "autodt/match/correspondence.h"

namespace autodt {

struct DirectTransfer::Impl {
  Mesh source_rest, target_rest;
  Eigen::VectorXi map;
  std::unique_ptr<AcapExtractor> extractor;
  std::unique_ptr<AcapReconstructor> reconstructor;
};

DirectTransfer::DirectTransfer(const MatrixX3d& source_rest, const MatrixX3i& source_F, const MatrixX3d& target_rest,
                               const MatrixX3i& target_F, const SurfaceMapOptions& options)
    : DirectTransfer(source_rest, source_F, target_rest, target_F,
                     map_rest_surfaces(target_rest, target_F, source_rest, source_F, options)) {}

DirectTransfer::DirectTransfer(const MatrixX3d& source_rest, const MatrixX3i& source_F, const MatrixX3d& target_rest,
                               const MatrixX3i& target_F, Eigen::VectorXi map, const DirectTransferTies& ties)
    : impl_(std::make_unique<Impl>()) {
  if (map.size() != target_rest.rows() || (map.size() > 0 && (map.minCoeff() < 0 || map.maxCoeff() >= source_rest.rows())))
    throw Error("direct transfer: the surface map has " + std::to_string(map.size()) + " entries for " +
                std::to_string(target_rest.rows()) + " target vertices or names a vertex outside the source's " +
                std::to_string(source_rest.rows()));
  impl_->source_rest = Mesh{source_rest, source_F};
  impl_->target_rest = Mesh{target_rest, target_F};
  impl_->map = std::move(map);
  AcapOptions extraction;
  extraction.ties = ties.source;
  AcapReconstructorOptions reconstruction;
  reconstruction.ties = ties.target;
  impl_->extractor = std::make_unique<AcapExtractor>(source_rest, source_F, extraction);
  impl_->reconstructor = std::make_unique<AcapReconstructor>(target_rest, target_F, reconstruction);
}

DirectTransfer::~DirectTransfer() = default;
DirectTransfer::DirectTransfer(DirectTransfer&&) noexcept = default;
DirectTransfer& DirectTransfer::operator=(DirectTransfer&&) noexcept = default;

const Eigen::VectorXi& DirectTransfer::map() const { return impl_->map; }
const Mesh& DirectTransfer::source_rest() const { return impl_->source_rest; }
const Mesh& DirectTransfer::target_rest() const { return impl_->target_rest; }

AcapFeatures DirectTransfer::target_features(const AcapFeatures& source_features) const {
  if (source_features.rows() != impl_->extractor->vertex_count())
    throw Error("direct transfer: features of " + std::to_string(source_features.rows()) + " vertices, the source has " +
                std::to_string(impl_->extractor->vertex_count()));
  return pull_features(impl_->map, source_features);
}

std::vector<MatrixX3d> DirectTransfer::transfer(const std::vector<MatrixX3d>& frames, int threads,
                                                const CancelToken* cancel) const {
  // One extraction over the whole animation, so that rotation representatives follow the frames.
  const std::vector<AcapFeatures> source = impl_->extractor->features(frames, threads, {}, cancel);
  std::vector<AcapFeatures> target(source.size());
  for (size_t k = 0; k < source.size(); ++k) target[k] = pull_features(impl_->map, source[k]);
  return impl_->reconstructor->reconstruct(target, threads, {}, cancel);
}

namespace {

// At most kMost rows of V, evenly spread: rigid errors on them estimate those of the whole shape at a
// fraction of the cost (a fit compares every source shape with every target shape).
MatrixX3d spread_rows(const MatrixX3d& V) {
  constexpr Eigen::Index kMost = 2000;
  if (V.rows() <= kMost) return V;
  MatrixX3d out(kMost, 3);
  for (Eigen::Index k = 0; k < kMost; ++k) out.row(k) = V.row(k * V.rows() / kMost);
  return out;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace

Eigen::MatrixXd direct_transfer_errors(const DirectTransfer& transfer, const std::vector<MatrixX3d>& source_shapes,
                                       const std::vector<MatrixX3d>& target_shapes, int threads,
                                       const CancelToken* cancel, const ProgressCallback& progress) {
  if (source_shapes.empty()) throw Error("direct transfer errors: no source shapes");
  if (target_shapes.empty()) throw Error("direct transfer errors: no target shapes");
  const auto vt = transfer.map().size();
  for (size_t k = 0; k < target_shapes.size(); ++k)
    if (target_shapes[k].rows() != vt)
      throw Error("direct transfer errors: target shape " + std::to_string(k) + " has " +
                  std::to_string(target_shapes[k].rows()) + " vertices, the target rest " + std::to_string(vt));
  std::vector<MatrixX3d> targets;
  for (const MatrixX3d& t : target_shapes) targets.push_back(spread_rows(t));
  Eigen::MatrixXd errors(source_shapes.size(), target_shapes.size());
  // parallel_for reports every row; a row takes milliseconds, so at most every 0.2 s and the last.
  double reported = -1;
  const ProgressCallback every_so_often = [&](const ProgressEvent& e) {
    if (e.iteration < e.total && e.elapsed_s - reported < 0.2) return;
    reported = e.elapsed_s;
    progress(e);
  };
  acap_detail::parallel_for(
      static_cast<int>(source_shapes.size()), threads,
      [&](int a) {
        // The example shapes are not an animation: each is taken against the rest alone.
        const MatrixX3d shape = spread_rows(transfer.transfer({source_shapes[a]}, 1).front());
        for (size_t b = 0; b < targets.size(); ++b) errors(a, b) = eval::shape_error(shape, targets[b]).error_rigid;
      },
      "direct_errors", progress ? every_so_often : ProgressCallback{}, cancel);
  return errors;
}

DirectFit direct_fit(const Eigen::MatrixXd& errors, const std::vector<int>& partners) {
  if (errors.rows() == 0) throw Error("direct fit: no source shapes");
  if (errors.cols() < 2) throw Error("direct fit: it needs at least 2 target shapes");
  if (partners.size() != static_cast<size_t>(errors.rows()))
    throw Error("direct fit: " + std::to_string(partners.size()) + " partners for " + std::to_string(errors.rows()) +
                " source shapes");
  for (int p : partners)
    if (p < 0 || p >= errors.cols())
      throw Error("direct fit: partner " + std::to_string(p) + " is not one of the target shapes");
  std::vector<double> ranks(partners.size());
  for (Eigen::Index a = 0; a < errors.rows(); ++a)
    ranks[a] = static_cast<double>((errors.row(a).array() < errors(a, partners[a])).count());
  DirectFit fit;
  fit.median_rank = median(ranks);
  fit.top1 = static_cast<double>(std::count(ranks.begin(), ranks.end(), 0.0)) / static_cast<double>(ranks.size());
  fit.target_shapes = static_cast<int>(errors.cols());
  return fit;
}

DirectFit direct_fit(const DirectTransfer& transfer, const std::vector<MatrixX3d>& source_shapes,
                     const std::vector<MatrixX3d>& target_shapes, const std::vector<int>& partners, int threads,
                     const CancelToken* cancel) {
  if (partners.size() != source_shapes.size())
    throw Error("direct fit: " + std::to_string(partners.size()) + " partners for " + std::to_string(source_shapes.size()) +
                " source shapes");
  if (target_shapes.size() < 2) throw Error("direct fit: it needs at least 2 target shapes");
  return direct_fit(direct_transfer_errors(transfer, source_shapes, target_shapes, threads, cancel), partners);
}

DirectFit direct_fit(const DirectTransfer& transfer, const std::vector<MatrixX3d>& source_shapes,
                     const std::vector<MatrixX3d>& target_shapes, int threads, const CancelToken* cancel) {
  const Mesh& s = transfer.source_rest();
  const Mesh& t = transfer.target_rest();
  const Correspondence c = correspond_shapes(source_shapes, s.V, s.F, target_shapes, t.V, t.F, threads, {}, cancel);
  return direct_fit(transfer, source_shapes, target_shapes, c.partner, threads, cancel);
}

}  // namespace autodt
