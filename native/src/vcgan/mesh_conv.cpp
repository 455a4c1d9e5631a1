#include "vcgan/mesh_conv.h"

#include <ATen/Parallel.h>
#include <algorithm>
#include <cmath>
#include <vector>

#include "autodt/core/error.h"

namespace autodt::vcgan {
namespace {

// y[b, i, :] = sum_k val[k] x[b, idx[k], :] over row i's entries, for C channels known at compile
// time (the networks use 9), so the channel loop is unrolled and vectorised.
template <int C>
void csr_rows(const int64_t* ptr, const int32_t* idx, const float* val, const float* xs, float* ys, int64_t V,
              int64_t begin, int64_t end) {
  for (int64_t r = begin; r < end; ++r) {
    const int64_t b = r / V, i = r % V;
    float acc[C] = {};
    const float* xb = xs + b * V * C;
    for (int64_t k = ptr[i]; k < ptr[i + 1]; ++k) {
      const float w = val[k];
      const float* xj = xb + static_cast<int64_t>(idx[k]) * C;
      for (int c = 0; c < C; ++c) acc[c] += w * xj[c];
    }
    for (int c = 0; c < C; ++c) ys[r * C + c] = acc[c];
  }
}

void csr_rows_any(const int64_t* ptr, const int32_t* idx, const float* val, const float* xs, float* ys, int64_t V,
                  int64_t C, int64_t begin, int64_t end) {
  std::vector<float> acc(static_cast<size_t>(C));
  for (int64_t r = begin; r < end; ++r) {
    const int64_t b = r / V, i = r % V;
    std::fill(acc.begin(), acc.end(), 0.0f);
    const float* xb = xs + b * V * C;
    for (int64_t k = ptr[i]; k < ptr[i + 1]; ++k) {
      const float w = val[k];
      const float* xj = xb + static_cast<int64_t>(idx[k]) * C;
      for (int64_t c = 0; c < C; ++c) acc[c] += w * xj[c];
    }
    std::copy(acc.begin(), acc.end(), ys + r * C);
  }
}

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
    if (C == 9) {
      csr_rows<9>(ptr, idx, val, xs, ys, V, begin, end);
    } else {
      csr_rows_any(ptr, idx, val, xs, ys, V, C, begin, end);
    }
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

}  // namespace

NeighbourMean NeighbourMean::from_faces(const MatrixX3i& F, int64_t vertex_count) {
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

torch::Tensor MeshConvImpl::forward(const torch::Tensor& x) {
  // Mixing channels first keeps the sparse pass at the output width.
  return torch::matmul(x, w_point.t()) + mean_->apply(torch::matmul(x, w_neighbour.t())) + bias;
}

torch::Tensor MeshConvImpl::transposed(const torch::Tensor& y) {
  TORCH_CHECK(bias_transposed.defined(), "MeshConv: built without a transposed bias");
  return torch::matmul(y, w_point) + mean_->apply(torch::matmul(y, w_neighbour)) + bias_transposed;
}

torch::Tensor MeshConvImpl::weight_l2() const { return w_point.pow(2).sum() + w_neighbour.pow(2).sum(); }

}  // namespace autodt::vcgan
