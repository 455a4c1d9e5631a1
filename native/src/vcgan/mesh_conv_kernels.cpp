#include "vcgan/mesh_conv_kernels.h"

#include <algorithm>
#include <atomic>
#include <cstddef>

#include "vcgan/multiversion.h"

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#define AUTODT_VCGAN_HAVE_AVX512 1
#endif

namespace autodt::vcgan::kernels {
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

#endif

KernelLevel cpu_kernels() {
#ifdef AUTODT_VCGAN_HAVE_AVX512
  __builtin_cpu_init();
  if (__builtin_cpu_supports("avx512f")) return KernelLevel::avx512;
#endif
  return KernelLevel::portable;
}

const KernelLevel cpu_level = cpu_kernels();
std::atomic<KernelLevel> level_in_use{cpu_level};

}  // namespace

void conv_forward(const int64_t* ptr, const int32_t* idx, const float* val, const float* xs, const float* Pt,
                  const float* Nt, const float* bias, float* ys, int64_t V, int64_t begin, int64_t end) {
#ifdef AUTODT_VCGAN_HAVE_AVX512
  if (level_in_use.load(std::memory_order_relaxed) == KernelLevel::avx512)
    return conv_forward_rows_avx512(ptr, idx, val, xs, Pt, Nt, bias, ys, V, begin, end);
#endif
  conv_forward_rows(ptr, idx, val, xs, Pt, Nt, bias, ys, V, begin, end);
}

void conv_backward(const int64_t* tp, const int32_t* ti, const float* tv, const float* gs, const float* xs,
                   const float* P, const float* N, float* gxs, double* partial, int64_t V, int64_t begin, int64_t end) {
#ifdef AUTODT_VCGAN_HAVE_AVX512
  if (level_in_use.load(std::memory_order_relaxed) == KernelLevel::avx512)
    return conv_backward_rows_avx512(tp, ti, tv, gs, xs, P, N, gxs, partial, V, begin, end);
#endif
  conv_backward_rows(tp, ti, tv, gs, xs, P, N, gxs, partial, V, begin, end);
}

void csr_rows(const int64_t* ptr, const int32_t* idx, const float* val, const float* xs, float* ys, int64_t V,
              int64_t C, int64_t begin, int64_t end) {
  if (C == kC) {
    csr_rows_9(ptr, idx, val, xs, ys, V, begin, end);
  } else {
    csr_rows_any(ptr, idx, val, xs, ys, V, C, begin, end);
  }
}

KernelLevel best_kernels() { return cpu_level; }

KernelLevel use_kernels(KernelLevel wanted) { return level_in_use.exchange(std::min(wanted, cpu_level)); }

const char* kernel_level_name(KernelLevel level) {
  switch (level) {
    case KernelLevel::portable: return "portable";
    case KernelLevel::avx2: return "avx2";
    case KernelLevel::avx512: return "avx512";
  }
  return "?";
}

}  // namespace autodt::vcgan::kernels
