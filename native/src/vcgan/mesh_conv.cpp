#include "vcgan/mesh_conv.h"

#include <ATen/Parallel.h>
#include <algorithm>
#include <cmath>
#include <vector>

#include "autodt/core/error.h"
#include "vcgan/mesh_conv_kernels.h"

namespace autodt::vcgan {
namespace {

using kernels::kC;
using kernels::kPartial;

// One output row per task; every output element is summed by one thread in a fixed order.
void csr_apply(const torch::Tensor& ptr_t, const torch::Tensor& idx_t, const torch::Tensor& val_t,
               const torch::Tensor& x, torch::Tensor& y) {
  const int64_t B = x.size(0), V = x.size(1), C = x.size(2);
  const int64_t* ptr = ptr_t.data_ptr<int64_t>();
  const int32_t* idx = idx_t.data_ptr<int32_t>();
  const float* val = val_t.data_ptr<float>();
  const float* xs = x.data_ptr<float>();
  float* ys = y.data_ptr<float>();
  const int64_t grain = std::max<int64_t>(1, 16384 / std::max<int64_t>(C, 1));
  at::parallel_for(0, B * V, grain, [&](int64_t begin, int64_t end) {
    kernels::csr_rows(ptr, idx, val, xs, ys, V, C, begin, end);
  });
}

class NeighbourMeanFunction : public torch::autograd::Function<NeighbourMeanFunction> {
public:
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx, const torch::Tensor& x,
                               const NeighbourMean& op) {
    ctx->saved_data["ptr"] = op.t_ptr;
    ctx->saved_data["idx"] = op.t_idx;
    ctx->saved_data["val"] = op.t_val;
    const torch::Tensor xc = x.contiguous();
    torch::Tensor y = torch::empty_like(xc);
    csr_apply(op.ptr, op.idx, op.val, xc, y);
    return y;
  }

  static torch::autograd::variable_list backward(torch::autograd::AutogradContext* ctx,
                                                 torch::autograd::variable_list grad) {
    const torch::Tensor g = grad[0].contiguous();
    torch::Tensor gx = torch::empty_like(g);
    csr_apply(ctx->saved_data["ptr"].toTensor(), ctx->saved_data["idx"].toTensor(),
              ctx->saved_data["val"].toTensor(), g, gx);
    return {gx, torch::Tensor()};
  }
};

// Weight gradients are summed per fixed chunk of rows and the chunks added in order, so they do not
// depend on the thread count.
constexpr int64_t kChunks = 64;

class FusedConvFunction : public torch::autograd::Function<FusedConvFunction> {
public:
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx, const torch::Tensor& x_in,
                               const torch::Tensor& P_in, const torch::Tensor& N_in, const torch::Tensor& b_in,
                               const NeighbourMean& op) {
    const torch::Tensor x = x_in.contiguous(), P = P_in.contiguous(), N = N_in.contiguous(), b = b_in.contiguous();
    const torch::Tensor Pt = P.t().contiguous(), Nt = N.t().contiguous();
    const int64_t B = x.size(0), V = x.size(1);
    torch::Tensor y = torch::empty_like(x);
    const int64_t* ptr = op.ptr.data_ptr<int64_t>();
    const int32_t* idx = op.idx.data_ptr<int32_t>();
    const float* val = op.val.data_ptr<float>();
    const float *xs = x.data_ptr<float>(), *Ptp = Pt.data_ptr<float>(), *Ntp = Nt.data_ptr<float>(),
                *bp = b.data_ptr<float>();
    float* ys = y.data_ptr<float>();
    at::parallel_for(0, B * V, 2048, [&](int64_t begin, int64_t end) {
      kernels::conv_forward(ptr, idx, val, xs, Ptp, Ntp, bp, ys, V, begin, end);
    });
    // x only serves the weight gradients.
    const bool weights_grad = P_in.requires_grad() || N_in.requires_grad() || b_in.requires_grad();
    ctx->save_for_backward({weights_grad ? x : torch::Tensor(), P, N});
    ctx->saved_data["t_ptr"] = op.t_ptr;
    ctx->saved_data["t_idx"] = op.t_idx;
    ctx->saved_data["t_val"] = op.t_val;
    return y;
  }

  static torch::autograd::variable_list backward(torch::autograd::AutogradContext* ctx,
                                                 torch::autograd::variable_list grad) {
    const auto saved = ctx->get_saved_variables();
    const torch::Tensor &x = saved[0], &P = saved[1], &N = saved[2];
    const torch::Tensor g = grad[0].contiguous();
    const int64_t B = g.size(0), V = g.size(1), rows = B * V;
    const bool want_x = ctx->needs_input_grad(0);
    const bool want_w = x.defined() && (ctx->needs_input_grad(1) || ctx->needs_input_grad(2) || ctx->needs_input_grad(3));
    const torch::Tensor t_ptr = ctx->saved_data["t_ptr"].toTensor(), t_idx = ctx->saved_data["t_idx"].toTensor(),
                        t_val = ctx->saved_data["t_val"].toTensor();
    const int64_t* tp = t_ptr.data_ptr<int64_t>();
    const int32_t* ti = t_idx.data_ptr<int32_t>();
    const float* tv = t_val.data_ptr<float>();
    const float *gs = g.data_ptr<float>(), *Pp = P.data_ptr<float>(), *Np = N.data_ptr<float>();
    const float* xs = want_w ? x.data_ptr<float>() : nullptr;
    torch::Tensor gx = want_x ? torch::empty_like(g) : torch::Tensor();
    float* gxs = want_x ? gx.data_ptr<float>() : nullptr;
    const int64_t chunk = (rows + kChunks - 1) / kChunks;
    std::vector<double> partial(want_w ? static_cast<size_t>(kChunks) * kPartial : 0, 0.0);
    at::parallel_for(0, kChunks, 1, [&](int64_t cb, int64_t ce) {
      for (int64_t k = cb; k < ce; ++k) {
        const int64_t begin = std::min(rows, k * chunk), end = std::min(rows, (k + 1) * chunk);
        kernels::conv_backward(tp, ti, tv, gs, xs, Pp, Np, gxs, want_w ? partial.data() + k * kPartial : nullptr, V,
                               begin, end);
      }
    });
    if (!want_w) return {gx, torch::Tensor(), torch::Tensor(), torch::Tensor(), torch::Tensor()};
    std::vector<double> total(kPartial, 0.0);
    for (int64_t k = 0; k < kChunks; ++k)
      for (int q = 0; q < kPartial; ++q) total[q] += partial[k * kPartial + q];
    torch::Tensor gP = torch::empty({kC, kC}), gN = torch::empty({kC, kC}), gB = torch::empty({kC});
    for (int q = 0; q < kC * kC; ++q) {
      gP.data_ptr<float>()[q] = static_cast<float>(total[q]);
      gN.data_ptr<float>()[q] = static_cast<float>(total[kC * kC + q]);
    }
    for (int o = 0; o < kC; ++o) gB.data_ptr<float>()[o] = static_cast<float>(total[2 * kC * kC + o]);
    return {gx, gP, gN, gB, torch::Tensor()};
  }
};

// P x + N (A x) + b for [B, #V, in] -> [B, #V, out]: the fused kernel for 9 -> 9, matrix products
// around the sparse mean otherwise.
torch::Tensor conv_apply(const NeighbourMean& op, const torch::Tensor& x, const torch::Tensor& P, const torch::Tensor& N,
                         const torch::Tensor& b) {
  if (x.dim() == 3 && x.size(2) == kC && P.size(0) == kC && x.scalar_type() == torch::kFloat32) {
    return FusedConvFunction::apply(x, P, N, b, op);
  }
  return torch::matmul(x, P.t()) + op.apply(torch::matmul(x, N.t())) + b;
}

}  // namespace

NeighbourMean NeighbourMean::from_faces(const MatrixX3i& F, int64_t vertex_count, const TieEdges& ties) {
  std::vector<std::vector<int32_t>> nbr(static_cast<size_t>(vertex_count));
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const int a = F(f, k), b = F(f, (k + 1) % 3);
      if (a < 0 || b < 0 || a >= vertex_count || b >= vertex_count) {
        throw Error("mesh convolution: face " + std::to_string(f) + " refers to a vertex outside 0.." +
                    std::to_string(vertex_count - 1));
      }
      if (a == b) continue;
      nbr[a].push_back(b);
      nbr[b].push_back(a);
    }
  }
  check_ties(ties, static_cast<int>(vertex_count), "mesh convolution");
  for (Eigen::Index t = 0; t < ties.rows(); ++t) {
    nbr[ties(t, 0)].push_back(ties(t, 1));
    nbr[ties(t, 1)].push_back(ties(t, 0));
  }
  NeighbourMean m;
  m.vertices = vertex_count;
  std::vector<int64_t> ptr{0};
  std::vector<int32_t> idx;
  std::vector<float> val;
  std::vector<std::vector<std::pair<int32_t, float>>> cols(static_cast<size_t>(vertex_count));
  for (int64_t i = 0; i < vertex_count; ++i) {
    auto& n = nbr[i];
    std::sort(n.begin(), n.end());
    n.erase(std::unique(n.begin(), n.end()), n.end());
    const float w = n.empty() ? 0.0f : 1.0f / static_cast<float>(n.size());
    for (int32_t j : n) {
      idx.push_back(j);
      val.push_back(w);
      cols[j].push_back({static_cast<int32_t>(i), w});
    }
    ptr.push_back(static_cast<int64_t>(idx.size()));
  }
  std::vector<int64_t> tptr{0};
  std::vector<int32_t> tidx;
  std::vector<float> tval;
  for (int64_t j = 0; j < vertex_count; ++j) {
    for (auto [i, w] : cols[j]) {  // rows i come in increasing order
      tidx.push_back(i);
      tval.push_back(w);
    }
    tptr.push_back(static_cast<int64_t>(tidx.size()));
  }
  auto to_tensor = [](auto& v, torch::Dtype dtype) {
    return torch::from_blob(v.data(), {static_cast<int64_t>(v.size())}, dtype).clone();
  };
  m.ptr = to_tensor(ptr, torch::kInt64);
  m.idx = to_tensor(idx, torch::kInt32);
  m.val = to_tensor(val, torch::kFloat32);
  m.t_ptr = to_tensor(tptr, torch::kInt64);
  m.t_idx = to_tensor(tidx, torch::kInt32);
  m.t_val = to_tensor(tval, torch::kFloat32);
  return m;
}

torch::Tensor NeighbourMean::apply(const torch::Tensor& x) const {
  TORCH_CHECK(x.scalar_type() == torch::kFloat32, "NeighbourMean: float32 input expected");
  if (x.dim() == 2) return apply(x.unsqueeze(0)).squeeze(0);
  TORCH_CHECK(x.dim() == 3 && x.size(1) == vertices, "NeighbourMean: input must be [B, ", vertices, ", C]");
  return NeighbourMeanFunction::apply(x, *this);
}

MeshConvImpl::MeshConvImpl(std::shared_ptr<const NeighbourMean> mean, int64_t in, int64_t out,
                           bool with_transposed_bias)
    : mean_(std::move(mean)) {
  // Glorot-style scale over the two inputs (the point and its neighbour mean).
  const double bound = std::sqrt(6.0 / static_cast<double>(2 * in + out));
  w_point = register_parameter("w_point", torch::empty({out, in}).uniform_(-bound, bound));
  w_neighbour = register_parameter("w_neighbour", torch::empty({out, in}).uniform_(-bound, bound));
  bias = register_parameter("bias", torch::zeros({out}));
  if (with_transposed_bias) bias_transposed = register_parameter("bias_transposed", torch::zeros({in}));
}

torch::Tensor MeshConvImpl::forward(const torch::Tensor& x) { return conv_apply(*mean_, x, w_point, w_neighbour, bias); }

torch::Tensor MeshConvImpl::transposed(const torch::Tensor& y) {
  TORCH_CHECK(bias_transposed.defined(), "MeshConv: built without a transposed bias");
  return conv_apply(*mean_, y, w_point.t(), w_neighbour.t(), bias_transposed);
}


}  // namespace autodt::vcgan
