#include "autodt/eval/baselines.h"

#include <Eigen/Eigenvalues>
#include <cmath>

#include "autodt/core/error.h"

namespace autodt::eval {

Eigen::VectorXd flatten(const AcapFeatures& features) {
  return Eigen::Map<const Eigen::VectorXd>(features.data(), features.size());
}

AcapFeatures unflatten(const Eigen::VectorXd& flat) {
  if (flat.size() % 9 != 0) throw Error("feature vector of length " + std::to_string(flat.size()) + " is not 9 #V");
  return Eigen::Map<const AcapFeatures>(flat.data(), flat.size() / 9, 9);
}

Eigen::VectorXd FeaturePca::weights(const Eigen::VectorXd& features) const {
  return (components.transpose() * (features - mean)).cwiseQuotient(deviation);
}

Eigen::VectorXd FeaturePca::features(const Eigen::VectorXd& w) const {
  const Eigen::Index k = std::min<Eigen::Index>(w.size(), components.cols());
  return mean + components.leftCols(k) * w.head(k).cwiseProduct(deviation.head(k));
}

FeaturePca feature_pca(const std::vector<AcapFeatures>& features, int components) {
  const Eigen::Index n = static_cast<Eigen::Index>(features.size());
  if (n < 2) throw Error("PCA needs at least 2 shapes, got " + std::to_string(n));
  const Eigen::Index dim = features.front().size();
  Eigen::MatrixXd X(n, dim);
  for (Eigen::Index i = 0; i < n; ++i) X.row(i) = flatten(features[i]).transpose();
  FeaturePca pca;
  pca.mean = X.colwise().mean().transpose();
  X.rowwise() -= pca.mean.transpose();
  // Through the small N x N Gram matrix: its eigenvectors u give the directions X^T u / s.
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(X * X.transpose());
  const Eigen::VectorXd lambda = eig.eigenvalues().reverse().cwiseMax(0.0);
  const Eigen::MatrixXd U = eig.eigenvectors().rowwise().reverse();
  const double floor = std::max(1e-24, 1e-18 * lambda[0]);
  Eigen::Index k = 0;
  while (k < n - 1 && lambda[k] > floor) ++k;
  if (components > 0) k = std::min<Eigen::Index>(k, components);
  pca.components.resize(dim, k);
  pca.deviation.resize(k);
  for (Eigen::Index c = 0; c < k; ++c) {
    const double singular = std::sqrt(lambda[c]);
    pca.components.col(c) = X.transpose() * U.col(c) / singular;
    pca.deviation[c] = singular / std::sqrt(static_cast<double>(n - 1));
  }
  for (Eigen::Index c = 0; c < k; ++c) {
    Eigen::Index at;
    pca.components.col(c).cwiseAbs().maxCoeff(&at);
    if (pca.components(at, c) < 0) pca.components.col(c) *= -1;
  }
  return pca;
}

struct PcaTransfer::Impl {
  AcapExtractor source_extractor;
  AcapReconstructor target_reconstructor;
  FeaturePca source, target;
  int components = 0;
};

PcaTransfer::PcaTransfer(const ShapeSet& source, const ShapeSet& target, int components, int threads) {
  if (source.size() < 2 || target.size() < 2)
    throw Error("the PCA baseline needs at least 2 shapes per set (source " + std::to_string(source.size()) +
                ", target " + std::to_string(target.size()) + ")");
  AcapExtractor source_extractor(source.shapes.front(), source.F);
  AcapExtractor target_extractor(target.shapes.front(), target.F);
  FeaturePca source_pca = feature_pca(source_extractor.features(source.shapes, threads), components);
  FeaturePca target_pca = feature_pca(target_extractor.features(target.shapes, threads), components);
  const int k = std::min(source_pca.size(), target_pca.size());
  impl_ = std::make_unique<Impl>(Impl{std::move(source_extractor), AcapReconstructor(target.shapes.front(), target.F),
                                      std::move(source_pca), std::move(target_pca), k});
}

PcaTransfer::~PcaTransfer() = default;
PcaTransfer::PcaTransfer(PcaTransfer&&) noexcept = default;
PcaTransfer& PcaTransfer::operator=(PcaTransfer&&) noexcept = default;

MatrixX3d PcaTransfer::transfer(const MatrixX3d& source_shape) const {
  if (source_shape.rows() != impl_->source_extractor.vertex_count())
    throw Error("PCA baseline: input has " + std::to_string(source_shape.rows()) + " vertices, the source set has " +
                std::to_string(impl_->source_extractor.vertex_count()));
  const Eigen::VectorXd w = impl_->source.weights(flatten(impl_->source_extractor.features(source_shape)));
  return impl_->target_reconstructor.reconstruct(unflatten(impl_->target.features(w.head(impl_->components))));
}

const FeaturePca& PcaTransfer::source_pca() const { return impl_->source; }
const FeaturePca& PcaTransfer::target_pca() const { return impl_->target; }
int PcaTransfer::components() const { return impl_->components; }

}  // namespace autodt::eval
