#include "vcgan/mesh_conv_kernels.h"

#include <algorithm>
#include <atomic>
#include <cstddef>

#include "vcgan/multiversion.h"

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#define AUTODT_VCGAN_X86_INTRINSICS 1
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

#ifdef AUTODT_VCGAN_X86_INTRINSICS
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


// The same kernels with AVX2 + FMA intrinsics, for the CPUs without AVX-512 (most laptops, AMD
// before Zen 4). A register holds 8 floats, so a row of 9 channels is channels 0-7 in one register
// and channel 8 as a scalar beside it; a product with a 9 x 9 channel matrix is 8-lane FMAs with
// the matrix rows (kept in registers as far as 16 allow) for outputs 0-7, and a dot product for
// output 8. The weight-gradient outer products go over a block of rows per matrix with the 9 x 9
// sums in 10 registers. The compiler's x86-64-v3 clones of the portable loops vectorise the gather
// across neighbours instead (an insert per loaded channel); these run both passes about twice as
// fast (scripts/bench-mesh-conv.sh).
#define AUTODT_VCGAN_AVX2 __attribute__((target("avx2,fma"), always_inline)) inline

// Channels 0-7 and channel 8 of one row.
struct Row9 {
  __m256 lo;
  float c8;
};

AUTODT_VCGAN_AVX2 float sum_lanes(__m256 v) {
  __m128 s = _mm_add_ps(_mm256_castps256_ps128(v), _mm256_extractf128_ps(v, 1));
  s = _mm_add_ps(s, _mm_movehl_ps(s, s));
  return _mm_cvtss_f32(_mm_add_ss(s, _mm_movehdup_ps(s)));
}

AUTODT_VCGAN_AVX2 void store_row(const Row9& row, float* out) {
  _mm256_storeu_ps(out, row.lo);
  out[8] = row.c8;
}

// As gather_row. A row's 36 bytes span two cache lines about half the time, so both ends are
// prefetched (measured 5% faster than the first line alone).
AUTODT_VCGAN_AVX2 Row9 gather_row_avx2(const int64_t* ptr, const int32_t* idx, const float* val, const float* xb,
                                       int64_t i, int64_t V) {
  constexpr int64_t kAhead = 6;
  if (i + kAhead < V) {
    for (int64_t k = ptr[i + kAhead]; k < ptr[i + kAhead + 1]; ++k) {
      const float* xj = xb + static_cast<int64_t>(idx[k]) * kC;
      __builtin_prefetch(xj);
      __builtin_prefetch(xj + 8);
    }
  }
  __m256 acc = _mm256_setzero_ps();
  float acc8 = 0.0f;
  for (int64_t k = ptr[i]; k < ptr[i + 1]; ++k) {
    const float* xj = xb + static_cast<int64_t>(idx[k]) * kC;
    acc = _mm256_fmadd_ps(_mm256_set1_ps(val[k]), _mm256_loadu_ps(xj), acc);
    acc8 += val[k] * xj[8];
  }
  return {acc, acc8};
}

__attribute__((target("avx2,fma"))) void csr_rows_9_avx2(const int64_t* ptr, const int32_t* idx, const float* val,
                                                          const float* xs, float* ys, int64_t V, int64_t begin,
                                                          int64_t end) {
  RowCursor at(V, begin);
  for (int64_t r = begin; r < end; ++r, at.next(V))
    store_row(gather_row_avx2(ptr, idx, val, xs + at.base * kC, at.i, V), ys + r * kC);
}

// The row-major 9 x 9 matrices M1, M2 of a M1 + b M2 for row vectors a, b, split for 8 lanes: rows
// k (outputs 0-7), and column 8 (output 8) as its rows 0-7 and the corner.
struct MatrixPair {
  __m256 m1[kC], m2[kC];
  __m256 m1_col8, m2_col8;
  float m1_corner, m2_corner;
};

AUTODT_VCGAN_AVX2 MatrixPair load_matrix_pair(const float* M1, const float* M2) {
  MatrixPair m;
  for (int k = 0; k < kC; ++k) {
    m.m1[k] = _mm256_loadu_ps(M1 + k * kC);
    m.m2[k] = _mm256_loadu_ps(M2 + k * kC);
  }
  alignas(32) float col1[8], col2[8];
  for (int k = 0; k < 8; ++k) {
    col1[k] = M1[k * kC + 8];
    col2[k] = M2[k * kC + 8];
  }
  m.m1_col8 = _mm256_load_ps(col1);
  m.m2_col8 = _mm256_load_ps(col2);
  m.m1_corner = M1[8 * kC + 8];
  m.m2_corner = M2[8 * kC + 8];
  return m;
}

// a M1 + b M2 + c for rows a, b of 9 floats in memory (their channels are broadcast from there). The
// two products go into separate sums: half as long a chain of dependent FMAs.
AUTODT_VCGAN_AVX2 Row9 two_products(const MatrixPair& m, const float* a, const float* b, const Row9& c) {
  __m256 acc_a = c.lo, acc_b = _mm256_setzero_ps();
  for (int k = 0; k < kC; ++k) {
    acc_a = _mm256_fmadd_ps(_mm256_broadcast_ss(a + k), m.m1[k], acc_a);
    acc_b = _mm256_fmadd_ps(_mm256_broadcast_ss(b + k), m.m2[k], acc_b);
  }
  const __m256 dot8 = _mm256_fmadd_ps(_mm256_loadu_ps(b), m.m2_col8, _mm256_mul_ps(_mm256_loadu_ps(a), m.m1_col8));
  return {_mm256_add_ps(acc_a, acc_b), c.c8 + sum_lanes(dot8) + a[8] * m.m1_corner + b[8] * m.m2_corner};
}

__attribute__((target("avx2,fma"))) void conv_forward_rows_avx2(const int64_t* ptr, const int32_t* idx,
                                                                 const float* val, const float* xs, const float* Pt,
                                                                 const float* Nt, const float* bias, float* ys,
                                                                 int64_t V, int64_t begin, int64_t end) {
  const MatrixPair m = load_matrix_pair(Pt, Nt);
  const Row9 b{_mm256_loadu_ps(bias), bias[8]};
  float mean[kC];
  RowCursor at(V, begin);
  for (int64_t r = begin; r < end; ++r, at.next(V)) {
    store_row(gather_row_avx2(ptr, idx, val, xs + at.base * kC, at.i, V), mean);
    store_row(two_products(m, xs + r * kC, mean, b), ys + r * kC);
  }
}

// sum_r a_r x_r^T for rows of 9, split for 8 lanes: its rows o (channels 0-7), column 8 (rows 0-7)
// and the corner.
struct OuterSums {
  __m256 rows[kC];
  __m256 col8;
  float corner;
};

// Adds the outer products of n rows a_r, x_r (9 floats each, consecutive) to `sums`, in row order.
AUTODT_VCGAN_AVX2 void add_outer_products_avx2(const float* a, const float* x, int64_t n, OuterSums& sums) {
  OuterSums acc = sums;
  for (int64_t r = 0; r < n; ++r) {
    const float* ar = a + r * kC;
    const float* xr = x + r * kC;
    const __m256 x_lo = _mm256_loadu_ps(xr);
    for (int o = 0; o < kC; ++o) acc.rows[o] = _mm256_fmadd_ps(_mm256_broadcast_ss(ar + o), x_lo, acc.rows[o]);
    acc.col8 = _mm256_fmadd_ps(_mm256_loadu_ps(ar), _mm256_broadcast_ss(xr + 8), acc.col8);
    acc.corner += ar[8] * xr[8];
  }
  sums = acc;
}

// The sums as a row-major 9 x 9 matrix.
AUTODT_VCGAN_AVX2 void store_outer_sums(const OuterSums& sums, double* out) {
  alignas(32) float row[8];
  for (int o = 0; o < kC; ++o) {
    _mm256_store_ps(row, sums.rows[o]);
    for (int c = 0; c < 8; ++c) out[o * kC + c] = row[c];
  }
  _mm256_store_ps(row, sums.col8);
  for (int o = 0; o < 8; ++o) out[o * kC + 8] = row[o];
  out[8 * kC + 8] = sums.corner;
}

__attribute__((target("avx2,fma"))) void conv_backward_rows_avx2(const int64_t* tp, const int32_t* ti,
                                                                  const float* tv, const float* gs, const float* xs,
                                                                  const float* P, const float* N, float* gxs,
                                                                  double* partial, int64_t V, int64_t begin,
                                                                  int64_t end) {
  constexpr int64_t kBlock = 128;
  const MatrixPair m = load_matrix_pair(P, N);
  const Row9 zero{_mm256_setzero_ps(), 0.0f};
  OuterSums gP{}, gN{};
  __m256 gb = _mm256_setzero_ps();
  float gb8 = 0.0f;
  float s[kBlock * kC];  // A^T g of a block, kept for its outer products
  RowCursor at(V, begin);
  for (int64_t r0 = begin; r0 < end; r0 += kBlock) {
    const int64_t n = std::min(kBlock, end - r0);
    for (int64_t q = 0; q < n; ++q, at.next(V)) {
      const int64_t r = r0 + q;
      store_row(gather_row_avx2(tp, ti, tv, gs + at.base * kC, at.i, V), s + q * kC);
      if (gxs) store_row(two_products(m, gs + r * kC, s + q * kC, zero), gxs + r * kC);
    }
    if (partial) {
      const float* g0 = gs + r0 * kC;
      add_outer_products_avx2(g0, xs + r0 * kC, n, gP);
      add_outer_products_avx2(s, xs + r0 * kC, n, gN);
      for (int64_t q = 0; q < n; ++q) {
        gb = _mm256_add_ps(gb, _mm256_loadu_ps(g0 + q * kC));
        gb8 += g0[q * kC + 8];
      }
    }
  }
  if (partial) {
    store_outer_sums(gP, partial);
    store_outer_sums(gN, partial + kC * kC);
    alignas(32) float row[8];
    _mm256_store_ps(row, gb);
    for (int o = 0; o < 8; ++o) partial[2 * kC * kC + o] = row[o];
    partial[2 * kC * kC + 8] = gb8;
  }
}
#endif

KernelLevel cpu_kernels() {
#ifdef AUTODT_VCGAN_X86_INTRINSICS
  __builtin_cpu_init();
  if (__builtin_cpu_supports("avx512f")) return KernelLevel::avx512;
  if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")) return KernelLevel::avx2;
#endif
  return KernelLevel::portable;
}

const KernelLevel cpu_level = cpu_kernels();
std::atomic<KernelLevel> level_in_use{cpu_level};

}  // namespace

void conv_forward(const int64_t* ptr, const int32_t* idx, const float* val, const float* xs, const float* Pt,
                  const float* Nt, const float* bias, float* ys, int64_t V, int64_t begin, int64_t end) {
#ifdef AUTODT_VCGAN_X86_INTRINSICS
  switch (level_in_use.load(std::memory_order_relaxed)) {
    case KernelLevel::avx512: return conv_forward_rows_avx512(ptr, idx, val, xs, Pt, Nt, bias, ys, V, begin, end);
    case KernelLevel::avx2: return conv_forward_rows_avx2(ptr, idx, val, xs, Pt, Nt, bias, ys, V, begin, end);
    case KernelLevel::portable: break;
  }
#endif
  conv_forward_rows(ptr, idx, val, xs, Pt, Nt, bias, ys, V, begin, end);
}

void conv_backward(const int64_t* tp, const int32_t* ti, const float* tv, const float* gs, const float* xs,
                   const float* P, const float* N, float* gxs, double* partial, int64_t V, int64_t begin, int64_t end) {
#ifdef AUTODT_VCGAN_X86_INTRINSICS
  switch (level_in_use.load(std::memory_order_relaxed)) {
    case KernelLevel::avx512: return conv_backward_rows_avx512(tp, ti, tv, gs, xs, P, N, gxs, partial, V, begin, end);
    case KernelLevel::avx2: return conv_backward_rows_avx2(tp, ti, tv, gs, xs, P, N, gxs, partial, V, begin, end);
    case KernelLevel::portable: break;
  }
#endif
  conv_backward_rows(tp, ti, tv, gs, xs, P, N, gxs, partial, V, begin, end);
}

void csr_rows(const int64_t* ptr, const int32_t* idx, const float* val, const float* xs, float* ys, int64_t V,
              int64_t C, int64_t begin, int64_t end) {
  if (C == kC) {
#ifdef AUTODT_VCGAN_X86_INTRINSICS
    if (level_in_use.load(std::memory_order_relaxed) >= KernelLevel::avx2)
      return csr_rows_9_avx2(ptr, idx, val, xs, ys, V, begin, end);
#endif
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
