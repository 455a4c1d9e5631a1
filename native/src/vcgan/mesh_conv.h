// Mesh convolution with uniform one-ring weights (Gao et al. 2018, eq. 2) as a dedicated sparse
// operator. Private to autodt_vcgan (libtorch types).
#pragma once

#include <torch/torch.h>

#include "autodt/mesh/mesh.h"
#include "autodt/mesh/part_ties.h"

namespace autodt::vcgan {

// The one-ring mean A (#V by #V, row i holds 1/D_i at each neighbour j of i) in CSR form, with its
// transpose, as tensors so an autograd graph can keep them alive: ptr int64 [#V+1], idx int32 [nnz],
// val float32 [nnz]. Neighbours are the vertices sharing an edge with i; an isolated vertex has an
// empty row (its mean is 0).
struct NeighbourMean {
  torch::Tensor ptr, idx, val;        // A
  torch::Tensor t_ptr, t_idx, t_val;  // A^T
  int64_t vertices = 0;

  // F  #F by 3 faces over `vertex_count` vertices; ties (#T by 2, autodt/mesh/part_ties.h) join the
  // neighbourhoods of a mesh of several parts like edges, so a convolution sees across where parts
  // meet. Throws autodt::Error on an index out of range.
  static NeighbourMean from_faces(const MatrixX3i& F, int64_t vertex_count, const TieEdges& ties = {});

  // y[b, i, :] = sum_j A(i, j) x[b, j, :] for x float32 [B, #V, C] (or [#V, C]); differentiable
  // (the backward pass applies A^T). Rows are split over torch's intra-op threads; every output
  // element is summed by one thread in a fixed order, so results do not depend on the thread count.
  torch::Tensor apply(const torch::Tensor& x) const;
};

// y_i = W_point x_i + W_neighbour mean_{j in N(i)} x_j + b on [B, #V, in] -> [B, #V, out].
// transposed() is the mirror layer of a tied decoder: [B, #V, out] -> [B, #V, in] with the
// transposed channel matrices (y W_point + mean(y) W_neighbour) and its own bias. A 9 -> 9 layer
// (the networks' layers) runs as one fused pass each way, with the kernels of
// vcgan/mesh_conv_kernels.h (the fastest this CPU has unless kernels::use_kernels picks others).
class MeshConvImpl : public torch::nn::Module {
public:
  MeshConvImpl(std::shared_ptr<const NeighbourMean> mean, int64_t in, int64_t out, bool with_transposed_bias = false);
  torch::Tensor forward(const torch::Tensor& x);
  torch::Tensor transposed(const torch::Tensor& y);

  torch::Tensor w_point, w_neighbour, bias, bias_transposed;

private:
  std::shared_ptr<const NeighbourMean> mean_;
};
TORCH_MODULE(MeshConv);

}  // namespace autodt::vcgan
