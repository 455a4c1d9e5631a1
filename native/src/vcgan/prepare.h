// One training set as the networks see it (private to autodt_vcgan): the rest shape, ACAP features
// of every shape scaled for the networks, the VAE's training / validation split and the blends that
// small sets are augmented with (our addition; augment.min_shapes).
#pragma once

#include <torch/torch.h>

#include <memory>
#include <string>
#include <vector>

#include "autodt/acap/acap.h"
#include "autodt/mesh/shape_set.h"
#include "autodt/vcgan/config.h"
#include "vcgan/model_files.h"
#include "vcgan/networks.h"
#include "vcgan/stage_reporter.h"

namespace autodt::vcgan {

struct PreparedSet {
  std::string role;  // "source" / "target"
  MatrixX3d rest;
  MatrixX3i F;
  std::shared_ptr<const NeighbourMean> mean;
  SetRecord record;
  std::vector<AcapFeatures> features;  // the given shapes, then the blends
  torch::Tensor x;                     // all of them scaled, [N, #V, 9]
  torch::Tensor train_idx, val_idx;    // rows of x for VAE training / validation
};

// Prepares `set` with shape `rest_index` as the rest: ACAP features, their scaling, a held-out
// `validation` share of the given shapes (drawn with a generator seeded from `seed` and the role),
// then, when the set has fewer than augment.min_shapes shapes, blends of each remaining shape with
// its nearest neighbour in feature space. Throws autodt::Error for a set of fewer than 2 shapes,
// autodt::UsageError for a rest index outside the set; autodt::Cancelled through the reporter.
PreparedSet prepare_set(const std::string& role, const ShapeSet& set, int rest_index, const AugmentConfig& augment,
                        double validation, unsigned long seed, int threads, StageReporter& reporter);

}  // namespace autodt::vcgan
