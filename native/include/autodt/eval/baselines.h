// The baselines a learned deformation transfer must beat (the comparisons of Fig. 20 in Gao et al.
// 2018): retrieval of the target shape with the nearest light field descriptor, and a linear map
// between the PCA spaces of the two sets' ACAP features. Both need no correspondence.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <vector>

#include "autodt/acap/acap.h"
#include "autodt/core/cancel.h"
#include "autodt/lfd/lfd.h"
#include "autodt/mesh/shape_set.h"

namespace autodt::eval {

// For each descriptor of `inputs`, the index into `targets` with the smallest light field distance
// (the lowest index on ties). distances, when given, receives that smallest distance per input.
// Throws autodt::Error when targets is empty.
std::vector<int> nearest_lfd(const std::vector<LfdDescriptor>& inputs, const std::vector<LfdDescriptor>& targets,
                             std::vector<int>* distances = nullptr, int threads = 0,
                             const CancelToken* cancel = nullptr);

// PCA of a set's ACAP features (relative to its shape `rest`, flattened to 9 #V values per shape):
// the mean, the leading principal directions and the standard deviation of the set along each.
struct FeaturePca {
  Eigen::VectorXd mean;         // 9 #V
  Eigen::MatrixXd components;   // 9 #V by K, orthonormal columns, each signed so that its entry of
                                // largest magnitude is positive (PCA signs are otherwise arbitrary)
  Eigen::VectorXd deviation;    // K standard deviations (> 0)

  int size() const { return static_cast<int>(components.cols()); }
  // Standardised weights (coordinates divided by the deviations) of flattened features.
  Eigen::VectorXd weights(const Eigen::VectorXd& features) const;
  // Flattened features from standardised weights (the first weights.size() components).
  Eigen::VectorXd features(const Eigen::VectorXd& weights) const;
};

// The PCA of `features` (N arrays of #V by 9) keeping at most `components` directions (0: all with a
// non-negligible deviation, at most N - 1). Throws autodt::Error for fewer than 2 shapes.
FeaturePca feature_pca(const std::vector<AcapFeatures>& features, int components = 0);

// The PCA baseline: a source shape's standardised weights on the source set's principal directions,
// copied onto the target set's principal directions (as many as both have), reconstructed on the
// target's rest mesh. Without correspondences the k-th direction of one set has no reason to mean
// the k-th of the other; that is what makes it a baseline.
class PcaTransfer {
public:
  // source, target: the two training sets (their first shapes are the rest shapes).
  // components: at most this many directions per set (0: all). Throws autodt::Error for sets of
  // fewer than 2 shapes.
  PcaTransfer(const ShapeSet& source, const ShapeSet& target, int components = 0, int threads = 0);
  ~PcaTransfer();
  PcaTransfer(PcaTransfer&&) noexcept;
  PcaTransfer& operator=(PcaTransfer&&) noexcept;

  // A source-connectivity shape (#V_source by 3) to a target-connectivity shape (#V_target by 3),
  // centred on the target rest's centroid. Throws autodt::Error for a wrong vertex count.
  MatrixX3d transfer(const MatrixX3d& source_shape) const;

  const FeaturePca& source_pca() const;
  const FeaturePca& target_pca() const;
  int components() const;  // the number of weights copied

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Flattens #V by 9 features to a 9 #V vector (row-major), and back.
Eigen::VectorXd flatten(const AcapFeatures& features);
AcapFeatures unflatten(const Eigen::VectorXd& flat);

}  // namespace autodt::eval
