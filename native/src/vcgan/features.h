// ACAP features of a set as network input: each of the 9 channels mapped linearly from its range
// over the training set to [-0.95, 0.95] (section 3.2, after Tan et al. 2018), and back.
// Private to autodt_vcgan.
#pragma once

#include <torch/torch.h>

#include <vector>

#include "autodt/acap/acap.h"
#include "autodt/mesh/shape_set.h"
#include "vcgan/model_files.h"

namespace autodt::vcgan {

// Fills rec.lo / rec.hi from the features (a channel with no spread gets a small range around its value).
void fit_scaling(const std::vector<AcapFeatures>& features, SetRecord& rec);
// [N, #V, 9] float32 in the scaled range.
torch::Tensor scale_features(const std::vector<AcapFeatures>& features, const SetRecord& rec);
std::vector<AcapFeatures> unscale_features(const torch::Tensor& x, const SetRecord& rec);
// One shape: x  #V x 9 scaled floats (row-major) into out (resized to #V by 9).
void unscale_shape(const float* x, int64_t vertices, const SetRecord& rec, AcapFeatures& out);

// A hash of the set's connectivity and of every coordinate rounded to float32.
std::uint64_t fingerprint(const ShapeSet& set);

// The rest shape as training and transfer both use it: coordinates rounded to float32, the
// precision the model folder stores (so a loaded model sees exactly the rest shape it was trained on).
MatrixX3d rounded_rest(const MatrixX3d& V);

// Centroid (vertex mean) and size (bounding-box diagonal) of a shape.
Eigen::RowVector3d centroid(const MatrixX3d& V);
double rest_size(const MatrixX3d& V);

}  // namespace autodt::vcgan
