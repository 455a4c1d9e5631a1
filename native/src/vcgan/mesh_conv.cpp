#include "vcgan/mesh_conv.h"

#include <ATen/Parallel.h>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <vector>

#include "autodt/core/error.h"
#include "vcgan/multiversion.h"

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#define AUTODT_VCGAN_HAVE_AVX512 1
#endif

namespace autodt::vcgan {
namespace {

// Rows r = b * #V + i of a [B, #V, C] tensor. Sparse rows gather within their own batch item b; the
// batch item and vertex of the first row are found once, then stepped (no division per row).
struct RowCursor {
  int64_t base, i;  // first row of the batch item, vertex
  RowCursor(int64_t V, int64_t r) : base(r / V * V), i(r - base) {}
  AUTODT_VCGAN_INLINE void next(int64_t V) {
    if (++i == V) {
      i = 0;
      base += V;
    }
  }
};

// y_r = sum_k val[k] x_{base + idx[k]} over row i's entries, C channels known at compile time (the
// networks use 9) so the channel loop is unrolled and vectorised.
// The rows a few vertices ahead are prefetched: the gathers are latency-bound otherwise (a mesh's
// neighbours sit anywhere in the vertex order).
template <int C>
AUTODT_VCGAN_INLINE void gather_row(const int64_t* ptr, const int32_t* idx, const float* val, const float* xb,
                                    int64_t i, int64_t V, float* out) {
  constexpr int64_t kAhead = 6;
  if (i + kAhead < V) {
    for (int64_t k = ptr[i + kAhead]; k < ptr[i + kAhead + 1]; ++k)
      __builtin_prefetch(xb + static_cast<int64_t>(idx[k]) * C);
  }
  float acc[C] = {};
  for (int64_t k = ptr[i]; k < ptr[i + 1]; ++k) {
    const float w = val[k];
    const float* xj = xb + static_cast<int64_t>(idx[k]) * C;
    for (int c = 0; c < C; ++c) acc[c] += w * xj[c];
  }
  for (int c = 0; c < C; ++c) out[c] = acc[c];
}

AUTODT_VCGAN_MULTIVERSION void csr_rows_9(const int64_t* ptr, const int32_t* idx, const float* val, const float* xs,
                                          float* ys, int64_t V, int64_t begin, int64_t end) {
  constexpr int C = 9;
  RowCursor at(V, begin);
  for (int64_t r = begin; r < end; ++r, at.next(V)) gather_row<C>(ptr, idx, val, xs + at.base * C, at.i, V, ys + r * C);
}

void csr_rows_any(const int64_t* ptr, const int32_t* idx, const float* val, const float* xs, float* ys, int64_t V,
                  int64_t C, int64_t begin, int64_t end) {
  RowCursor at(V, begin);
  for (int64_t r = begin; r < end; ++r, at.next(V)) {
    float* acc = ys + r * C;
    std::fill(acc, acc + C, 0.0f);
    const float* xb = xs + at.base * C;
    for (int64_t k = ptr[at.i]; k < ptr[at.i + 1]; ++k) {
      const float w = val[k];
      const float* xj = xb + static_cast<int64_t>(idx[k]) * C;
      for (int64_t c = 0; c < C; ++c) acc[c] += w * xj[c];
    }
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
      csr_rows_9(ptr, idx, val, xs, ys, V, begin, end);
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

// The whole 9 -> 9 layer y_r = P x_r + N m_r + b, m = A x (P, N are W_point, W_neighbour, or their
// transposes for the mirror layer), one pass over the rows each way. The backward pass uses
// N^T A^T = A^T N^T (the channel and vertex products commute): with s = A^T g,
//   grad x_r = P^T g_r + N^T s_r,   grad P = sum_r g_r x_r^T,   grad N = sum_r s_r x_r^T
// (sum_r g_r m_r^T = g^T A x = s^T x), so neither m nor an intermediate N^T g is stored. Weight
// gradients are summed per fixed chunk of rows and the chunks added in order, so they do not depend
// on the thread count.
constexpr int kC = 9;
constexpr int64_t kChunks = 64;
constexpr int kPartial = 2 * kC * kC + kC;  // grad P, grad N, grad b

// Pt, Nt: the channel matrices transposed ([in][out]), so each input channel adds a contiguous row.
AUTODT_VCGAN_MULTIVERSION void conv_forward_rows(const int64_t* ptr, const int32_t* idx, const float* val,
                                                 const float* xs, const float* Pt, const float* Nt, const float* bias,
                                                 float* ys, int64_t V, int64_t begin, int64_t end) {
  RowCursor at(V, begin);
  for (int64_t r = begin; r < end; ++r, at.next(V)) {
    float m[kC];
    gather_row<kC>(ptr, idx, val, xs + at.base * kC, at.i, V, m);
    const float* xr = xs + r * kC;
    float acc[kC];
    for (int o = 0; o < kC; ++o) acc[o] = bias[o];
    for (int c = 0; c < kC; ++c) {
      const float xc = xr[c], mc = m[c];
      for (int o = 0; o < kC; ++o) acc[o] += xc * Pt[c * kC + o] + mc * Nt[c * kC + o];
    }
    float* yr = ys + r * kC;
    for (int o = 0; o < kC; ++o) yr[o] = acc[o];
  }
}

// out[o][c] += sum_r a[r][o] x[r][c] over n rows of 9: one output row at a time, so its 9 sums stay
// in registers.
AUTODT_VCGAN_INLINE void add_outer_products(const float* a, const float* x, int64_t n, float* out) {
  for (int o = 0; o < kC; ++o) {
    float acc[kC];
    for (int c = 0; c < kC; ++c) acc[c] = out[o * kC + c];
    for (int64_t r = 0; r < n; ++r) {
      const float ar = a[r * kC + o];
      for (int c = 0; c < kC; ++c) acc[c] += ar * x[r * kC + c];
    }
    for (int c = 0; c < kC; ++c) out[o * kC + c] = acc[c];
  }
}

// Rows [begin, end) of the backward pass: grad x into gxs (when not null) and this chunk's weight
// gradients into partial (when not null). t_*: the CSR of A^T. Rows go in blocks small enough for
// the first-level cache, s = A^T g of a block kept for its outer products.
AUTODT_VCGAN_MULTIVERSION void conv_backward_rows(const int64_t* tp, const int32_t* ti, const float* tv,
                                                  const float* gs, const float* xs, const float* P, const float* N,
                                                  float* gxs, double* partial, int64_t V, int64_t begin, int64_t end) {
  constexpr int64_t kBlock = 128;
  float gP[kC * kC] = {}, gN[kC * kC] = {}, gb[kC] = {};
  float s[kBlock * kC];
  RowCursor at(V, begin);
  for (int64_t r0 = begin; r0 < end; r0 += kBlock) {
    const int64_t n = std::min(kBlock, end - r0);
    for (int64_t q = 0; q < n; ++q, at.next(V)) {
      const int64_t r = r0 + q;
      float* sr = s + q * kC;
      gather_row<kC>(tp, ti, tv, gs + at.base * kC, at.i, V, sr);
      if (gxs) {
        const float* gr = gs + r * kC;
        float acc[kC] = {};
        for (int o = 0; o < kC; ++o) {
          const float go = gr[o], so = sr[o];
          for (int c = 0; c < kC; ++c) acc[c] += go * P[o * kC + c] + so * N[o * kC + c];
        }
        float* out = gxs + r * kC;
        for (int c = 0; c < kC; ++c) out[c] = acc[c];
      }
    }
    if (partial) {
      const float* g0 = gs + r0 * kC;
      add_outer_products(g0, xs + r0 * kC, n, gP);
      add_outer_products(s, xs + r0 * kC, n, gN);
      for (int64_t q = 0; q < n; ++q)
        for (int o = 0; o < kC; ++o) gb[o] += g0[q * kC + o];
    }
  }
  if (partial) {
    for (int q = 0; q < kC * kC; ++q) {
      partial[q] = gP[q];
      partial[kC * kC + q] = gN[q];
    }
    for (int o = 0; o < kC; ++o) partial[2 * kC * kC + o] = gb[o];
  }
}

#ifdef AUTODT_VCGAN_HAVE_AVX512
// The same two row kernels with AVX-512 intrinsics: a row of 9 channels is one register (9 of 16
// lanes), the channel matrices and the weight-gradient sums stay in registers. About 3x faster
// than what the compiler makes of the loops above.
constexpr __mmask16 kRow = 0x1FF;

__attribute__((target("avx512f"))) inline __m512 gather_row_avx512(const int64_t* ptr, const int32_t* idx,
                                                                   const float* val, const float* xb, int64_t i,
                                                                   int64_t V) {
  constexpr int64_t kAhead = 6;
  if (i + kAhead < V) {
    for (int64_t k = ptr[i + kAhead]; k < ptr[i + kAhead + 1]; ++k)
      __builtin_prefetch(xb + static_cast<int64_t>(idx[k]) * kC);
  }
  __m512 acc = _mm512_setzero_ps();
  for (int64_t k = ptr[i]; k < ptr[i + 1]; ++k)
    acc = _mm512_fmadd_ps(_mm512_set1_ps(val[k]), _mm512_maskz_loadu_ps(kRow, xb + static_cast<int64_t>(idx[k]) * kC),
                          acc);
  return acc;
}

__attribute__((target("avx512f"))) void conv_forward_rows_avx512(const int64_t* ptr, const int32_t* idx,
                                                                 const float* val, const float* xs, const float* Pt,
                                                                 const float* Nt, const float* bias, float* ys,
                                                                 int64_t V, int64_t begin, int64_t end) {
  __m512 pt[kC], nt[kC];
  for (int c = 0; c < kC; ++c) {
    pt[c] = _mm512_maskz_loadu_ps(kRow, Pt + c * kC);
    nt[c] = _mm512_maskz_loadu_ps(kRow, Nt + c * kC);
  }
  const __m512 b = _mm512_maskz_loadu_ps(kRow, bias);
  alignas(64) float m[16];
  RowCursor at(V, begin);
  for (int64_t r = begin; r < end; ++r, at.next(V)) {
    _mm512_store_ps(m, gather_row_avx512(ptr, idx, val, xs + at.base * kC, at.i, V));
    const float* xr = xs + r * kC;
    __m512 acc = b;
    for (int c = 0; c < kC; ++c) {
      acc = _mm512_fmadd_ps(_mm512_set1_ps(xr[c]), pt[c], acc);
      acc = _mm512_fmadd_ps(_mm512_set1_ps(m[c]), nt[c], acc);
    }
    _mm512_mask_storeu_ps(ys + r * kC, kRow, acc);
  }
}

__attribute__((target("avx512f"))) void conv_backward_rows_avx512(const int64_t* tp, const int32_t* ti,
                                                                  const float* tv, const float* gs, const float* xs,
                                                                  const float* P, const float* N, float* gxs,
                                                                  double* partial, int64_t V, int64_t begin,
                                                                  int64_t end) {
  __m512 gP[kC], gN[kC];
  for (int o = 0; o < kC; ++o) gP[o] = gN[o] = _mm512_setzero_ps();
  __m512 gb = _mm512_setzero_ps();
  alignas(64) float s[16];
  RowCursor at(V, begin);
  for (int64_t r = begin; r < end; ++r, at.next(V)) {
    _mm512_store_ps(s, gather_row_avx512(tp, ti, tv, gs + at.base * kC, at.i, V));
    const float* gr = gs + r * kC;
    if (gxs) {
      __m512 acc = _mm512_setzero_ps();
      for (int o = 0; o < kC; ++o) {
        acc = _mm512_fmadd_ps(_mm512_set1_ps(gr[o]), _mm512_maskz_loadu_ps(kRow, P + o * kC), acc);
        acc = _mm512_fmadd_ps(_mm512_set1_ps(s[o]), _mm512_maskz_loadu_ps(kRow, N + o * kC), acc);
      }
      _mm512_mask_storeu_ps(gxs + r * kC, kRow, acc);
    }
    if (partial) {
      const __m512 xr = _mm512_maskz_loadu_ps(kRow, xs + r * kC);
      gb = _mm512_add_ps(gb, _mm512_maskz_loadu_ps(kRow, gr));
      for (int o = 0; o < kC; ++o) {
        gP[o] = _mm512_fmadd_ps(_mm512_set1_ps(gr[o]), xr, gP[o]);
        gN[o] = _mm512_fmadd_ps(_mm512_set1_ps(s[o]), xr, gN[o]);
      }
    }
  }
  if (partial) {
    alignas(64) float row[16];
    for (int o = 0; o < kC; ++o) {
      _mm512_store_ps(row, gP[o]);
      for (int c = 0; c < kC; ++c) partial[o * kC + c] = row[c];
      _mm512_store_ps(row, gN[o]);
      for (int c = 0; c < kC; ++c) partial[kC * kC + o * kC + c] = row[c];
    }
    _mm512_store_ps(row, gb);
    for (int o = 0; o < kC; ++o) partial[2 * kC * kC + o] = row[o];
  }
}

bool cpu_has_avx512() {
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx512f");
}
std::atomic<bool> avx512_kernels{cpu_has_avx512()};
#else
std::atomic<bool> avx512_kernels{false};
#endif

void conv_forward(const int64_t* ptr, const int32_t* idx, const float* val, const float* xs, const float* Pt,
                  const float* Nt, const float* bias, float* ys, int64_t V, int64_t begin, int64_t end) {
#ifdef AUTODT_VCGAN_HAVE_AVX512
  if (avx512_kernels.load(std::memory_order_relaxed))
    return conv_forward_rows_avx512(ptr, idx, val, xs, Pt, Nt, bias, ys, V, begin, end);
#endif
  conv_forward_rows(ptr, idx, val, xs, Pt, Nt, bias, ys, V, begin, end);
}

void conv_backward(const int64_t* tp, const int32_t* ti, const float* tv, const float* gs, const float* xs,
                   const float* P, const float* N, float* gxs, double* partial, int64_t V, int64_t begin, int64_t end) {
#ifdef AUTODT_VCGAN_HAVE_AVX512
  if (avx512_kernels.load(std::memory_order_relaxed))
    return conv_backward_rows_avx512(tp, ti, tv, gs, xs, P, N, gxs, partial, V, begin, end);
#endif
  conv_backward_rows(tp, ti, tv, gs, xs, P, N, gxs, partial, V, begin, end);
}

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
      conv_forward(ptr, idx, val, xs, Ptp, Ntp, bp, ys, V, begin, end);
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
        conv_backward(tp, ti, tv, gs, xs, Pp, Np, gxs, want_w ? partial.data() + k * kPartial : nullptr, V,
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

bool use_avx512_mesh_conv(bool enabled) {
#ifdef AUTODT_VCGAN_HAVE_AVX512
  return avx512_kernels.exchange(enabled && cpu_has_avx512());
#else
  (void)enabled;
  return false;
#endif
}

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

torch::Tensor MeshConvImpl::forward(const torch::Tensor& x) { return conv_apply(*mean_, x, w_point, w_neighbour, bias); }

torch::Tensor MeshConvImpl::transposed(const torch::Tensor& y) {
  TORCH_CHECK(bias_transposed.defined(), "MeshConv: built without a transposed bias");
  return conv_apply(*mean_, y, w_point.t(), w_neighbour.t(), bias_transposed);
}


}  // namespace autodt::vcgan
