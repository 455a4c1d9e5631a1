// The hand-written kernels of the mesh convolution (private to autodt_vcgan): the one-ring mean's
// CSR gather and the fused 9 -> 9 layer, forward and backward, on raw row-major float arrays. No
// libtorch here: mesh_conv.cpp wraps them in autograd functions and threads them.
//
// Three families, picked at run time (KernelLevel): portable loops (compiled for several x86-64
// levels, multiversion.h), AVX-512 intrinsics (a row of 9 channels in one 16-lane register), and
// AVX2 + FMA intrinsics for the CPUs without AVX-512 (channels 0-7 of a row in one 8-lane register,
// channel 8 beside it as a scalar). The compiler vectorises 9 channels poorly: on a Zen 3 without
// AVX-512 the AVX2 kernels run a layer's forward and backward passes in about half the time of the
// portable ones (scripts/bench-mesh-conv.sh). All three compute the same sums, in the same row
// order, up to float rounding (FMA or not, the order of a row's terms), and each call's result
// depends only on its arguments, not on the thread that runs it.
//
// The fused layer computes y_r = P x_r + N m_r + b, m = A x (P, N are W_point, W_neighbour, or their
// transposes for the mirror layer), one pass over the rows each way. The backward pass uses
// N^T A^T = A^T N^T (the channel and vertex products commute): with s = A^T g,
//   grad x_r = P^T g_r + N^T s_r,   grad P = sum_r g_r x_r^T,   grad N = sum_r s_r x_r^T
// (sum_r g_r m_r^T = g^T A x = s^T x), so neither m nor an intermediate N^T g is stored.
#pragma once

#include <cstdint>

namespace autodt::vcgan::kernels {

constexpr int kC = 9;                        // channels of the fused layer
constexpr int kPartial = 2 * kC * kC + kC;  // one row chunk's weight gradients: grad P, grad N, grad b

// Rows [begin, end) of y = A x for x, y [B, #V, C] (rows r = b * #V + i): y_r = sum_k val[k] x_{b, idx[k]}
// over the CSR row i (ptr int64 [#V+1], idx int32, val float). C = 9 takes the unrolled kernel (the
// AVX2 one at level avx2 and above).
void csr_rows(const int64_t* ptr, const int32_t* idx, const float* val, const float* xs, float* ys, int64_t V,
              int64_t C, int64_t begin, int64_t end);

// Rows [begin, end) of the fused layer's output ys [B, #V, 9]. Pt, Nt: the channel matrices
// transposed ([in][out]); bias [9].
void conv_forward(const int64_t* ptr, const int32_t* idx, const float* val, const float* xs, const float* Pt,
                  const float* Nt, const float* bias, float* ys, int64_t V, int64_t begin, int64_t end);

// Rows [begin, end) of the backward pass for the incoming gradient gs: grad x into gxs (when not
// null) and these rows' weight gradients, kPartial sums, into partial (when not null). t_*: the CSR
// of A^T; P, N row-major [out][in]; xs the layer's input (needed only for partial).
void conv_backward(const int64_t* tp, const int32_t* ti, const float* tv, const float* gs, const float* xs,
                   const float* P, const float* N, float* gxs, double* partial, int64_t V, int64_t begin, int64_t end);

// The kernel families of conv_forward and conv_backward (and of csr_rows for 9 channels), in order
// of preference.
enum class KernelLevel { portable, avx2, avx512 };

// The best level this CPU runs: avx512 needs AVX-512F, avx2 AVX2 and FMA (portable elsewhere).
KernelLevel best_kernels();

// Uses the `wanted` kernels, or the best this CPU runs where it lacks them, from the next call on
// (the default is best_kernels()); returns the level in use before. Lets the tests check one family
// against another and the benchmarks time each.
KernelLevel use_kernels(KernelLevel wanted);

// "portable", "avx2", "avx512".
const char* kernel_level_name(KernelLevel level);

}  // namespace autodt::vcgan::kernels
