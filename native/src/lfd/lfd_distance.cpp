// The light field distance, vectorised: all 100 x 100 view-pair costs of two descriptors first (one
// sum of absolute byte differences each), then the 10 x 10 x 60 rotation sums over them.
#include <algorithm>
#include <chrono>
#include <climits>
#include <cstdlib>
#include <cstring>
#include <mutex>

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#define AUTODT_LFD_X86 1
#endif

#include "autodt/lfd/lfd.h"
#include "lfd_parallel.h"

namespace autodt {
namespace {

constexpr int kViewsPerModel = kLfdLightFields * kLfdViews;  // 100
constexpr int kPackedView = 64;
constexpr int kLanes = 16;  // light fields of b, padded to a 256-bit vector of uint16

// A descriptor laid out so that a plain sum of absolute differences over 64 bytes is the weighted
// view cost: [0, 35) ART, 35 eccentricity, [36, 46) Fourier, 46 circularity, then Fourier and
// circularity again (their weight is 2), zeros to 64.
struct alignas(64) Packed {
  std::uint8_t bytes[kViewsPerModel * kPackedView];
};

Packed pack(const LfdDescriptor& d) {
  Packed p;
  std::memset(p.bytes, 0, sizeof p.bytes);
  for (int v = 0; v < kViewsPerModel; ++v) {
    const std::uint8_t* s = &d.bytes[static_cast<std::size_t>(v) * kLfdBytesPerView];
    std::uint8_t* o = &p.bytes[v * kPackedView];
    std::memcpy(o, s, kLfdArtBytes);
    o[35] = s[kLfdArtBytes + kLfdFourierBytes + 1];
    std::memcpy(o + 36, s + kLfdArtBytes, kLfdFourierBytes);
    o[46] = s[kLfdArtBytes + kLfdFourierBytes];
    std::memcpy(o + 47, o + 36, 11);
  }
  return p;
}

// cost[((la * 10 + m) * 10 + n) * 16 + lb] = cost of view m of light field la of a against view n
// of light field lb of b; lanes lb >= 10 hold 0xffff so that they never win a minimum.
using CostTable = std::uint16_t[kViewsPerModel * kLfdViews * kLanes];

void costs_scalar(const Packed& a, const Packed& b, CostTable& cost) {
  for (int ia = 0; ia < kViewsPerModel; ++ia)
    for (int ib = 0; ib < kViewsPerModel; ++ib) {
      const std::uint8_t* x = &a.bytes[ia * kPackedView];
      const std::uint8_t* y = &b.bytes[ib * kPackedView];
      int s = 0;
      for (int k = 0; k < kPackedView; ++k) s += std::abs(static_cast<int>(x[k]) - static_cast<int>(y[k]));
      cost[(ia * kLfdViews + ib % kLfdViews) * kLanes + ib / kLfdViews] = static_cast<std::uint16_t>(s);
    }
}

// The minimum over (la, lb, r), summed in 32 bits: exact whatever the magnitudes.
int minimum_exact(const CostTable& cost) {
  const auto& rot = lfd_rotations();
  int best = INT_MAX;
  for (int la = 0; la < kLfdLightFields; ++la)
    for (int r = 0; r < kLfdRotations; ++r)
      for (int lb = 0; lb < kLfdLightFields; ++lb) {
        int s = 0;
        for (int m = 0; m < kLfdViews; ++m) s += cost[((la * kLfdViews + m) * kLfdViews + rot[r][m]) * kLanes + lb];
        best = std::min(best, s);
      }
  return best;
}

#ifdef AUTODT_LFD_X86
__attribute__((target("avx2"))) void costs_avx2(const Packed& a, const Packed& b, CostTable& cost) {
  for (int ia = 0; ia < kViewsPerModel; ++ia) {
    const __m256i a_lo = _mm256_load_si256(reinterpret_cast<const __m256i*>(&a.bytes[ia * kPackedView]));
    const __m256i a_hi = _mm256_load_si256(reinterpret_cast<const __m256i*>(&a.bytes[ia * kPackedView + 32]));
    std::uint16_t* row = &cost[ia * kLfdViews * kLanes];
    for (int ib = 0; ib < kViewsPerModel; ib += 4) {
      __m256i s[4];
      for (int k = 0; k < 4; ++k) {
        const std::uint8_t* y = &b.bytes[(ib + k) * kPackedView];
        s[k] = _mm256_add_epi64(_mm256_sad_epu8(a_lo, _mm256_load_si256(reinterpret_cast<const __m256i*>(y))),
                                _mm256_sad_epu8(a_hi, _mm256_load_si256(reinterpret_cast<const __m256i*>(y + 32))));
      }
      // Each 64-bit lane holds a partial sum below 2^13: pack the four views into 16-bit fields of
      // one lane set, then add the four lanes (fields stay below 2^16, no carries between them).
      __m256i t = _mm256_or_si256(_mm256_or_si256(s[0], _mm256_slli_epi64(s[1], 16)),
                                  _mm256_or_si256(_mm256_slli_epi64(s[2], 32), _mm256_slli_epi64(s[3], 48)));
      __m128i h = _mm_add_epi64(_mm256_castsi256_si128(t), _mm256_extracti128_si256(t, 1));
      h = _mm_add_epi64(h, _mm_unpackhi_epi64(h, h));
      const unsigned long long v = static_cast<unsigned long long>(_mm_cvtsi128_si64(h));
      for (int k = 0; k < 4; ++k) {
        const int j = ib + k;
        row[(j % kLfdViews) * kLanes + j / kLfdViews] = static_cast<std::uint16_t>(v >> (16 * k));
      }
    }
  }
}

// Rotation sums with saturating 16-bit adds over the 16 lanes (the light fields of b): a saturated
// minimum (65535) means the true one may be larger and is recomputed exactly.
__attribute__((target("avx2"))) int minimum_avx2(const CostTable& cost) {
  const auto& rot = lfd_rotations();
  __m256i best = _mm256_set1_epi16(-1);
  for (int la = 0; la < kLfdLightFields; ++la) {
    const std::uint16_t* base = &cost[la * kLfdViews * kLfdViews * kLanes];
    for (int r = 0; r < kLfdRotations; ++r) {
      __m256i acc = _mm256_setzero_si256();
      for (int m = 0; m < kLfdViews; ++m)
        acc = _mm256_adds_epu16(acc, _mm256_load_si256(reinterpret_cast<const __m256i*>(
                                          base + (m * kLfdViews + rot[r][m]) * kLanes)));
      best = _mm256_min_epu16(best, acc);
    }
  }
  __m128i m = _mm_min_epu16(_mm256_castsi256_si128(best), _mm256_extracti128_si256(best, 1));
  m = _mm_minpos_epu16(m);
  const int result = _mm_extract_epi16(m, 0);
  return result == 0xffff ? minimum_exact(cost) : result;
}

bool have_avx2() {
  static const bool yes = __builtin_cpu_supports("avx2");
  return yes;
}
#endif

// Per thread, so that the padding lanes are filled once; the cost stages only write lanes 0..9.
CostTable& cost_table() {
  alignas(32) thread_local CostTable cost;
  thread_local const bool padded = [] {
    std::fill(std::begin(cost), std::end(cost), static_cast<std::uint16_t>(0xffff));
    return true;
  }();
  (void)padded;
  return cost;
}

int distance_packed(const Packed& a, const Packed& b) {
  CostTable& cost = cost_table();
#ifdef AUTODT_LFD_X86
  if (have_avx2()) {
    costs_avx2(a, b, cost);
    return minimum_avx2(cost);
  }
#endif
  costs_scalar(a, b, cost);
  return minimum_exact(cost);
}

}  // namespace

int lfd_view_cost(const std::uint8_t* a, const std::uint8_t* b) {
  int art = 0, fourier = 0;
  for (int k = 0; k < kLfdArtBytes; ++k) art += std::abs(a[k] - b[k]);
  for (int k = kLfdArtBytes; k < kLfdArtBytes + kLfdFourierBytes; ++k) fourier += std::abs(a[k] - b[k]);
  const int c = kLfdArtBytes + kLfdFourierBytes;
  return art + 2 * fourier + 2 * std::abs(a[c] - b[c]) + std::abs(a[c + 1] - b[c + 1]);
}

int lfd_distance(const LfdDescriptor& a, const LfdDescriptor& b) {
  const Packed pa = pack(a), pb = pack(b);
  return distance_packed(pa, pb);
}

std::vector<std::vector<int>> lfd_distance_matrix(const std::vector<LfdDescriptor>& a,
                                                  const std::vector<LfdDescriptor>& b, int threads,
                                                  const CancelToken* cancel, const ProgressCallback& progress) {
  std::vector<Packed> pa(a.size()), pb(b.size());
  for (std::size_t i = 0; i < a.size(); ++i) pa[i] = pack(a[i]);
  for (std::size_t j = 0; j < b.size(); ++j) pb[j] = pack(b[j]);
  std::vector<std::vector<int>> d(a.size(), std::vector<int>(b.size()));
  std::mutex progress_mutex;
  long done = 0;
  const auto start = std::chrono::steady_clock::now();
  double reported = -1;
  lfd_detail::parallel_for(a.size(), threads, cancel, [&](auto next) {
    for (std::size_t i; next(i);) {
      for (std::size_t j = 0; j < b.size(); ++j) d[i][j] = distance_packed(pa[i], pb[j]);
      if (!progress) continue;
      const std::lock_guard<std::mutex> lock(progress_mutex);
      const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      if (++done < static_cast<long>(a.size()) && elapsed - reported < 0.2) continue;
      reported = elapsed;
      ProgressEvent e;
      e.stage = "lfd_distances";
      e.iteration = done;
      e.total = static_cast<long>(a.size());
      e.elapsed_s = elapsed;
      e.eta_s = elapsed / static_cast<double>(done) * static_cast<double>(e.total - done);
      progress(e);
    }
  });
  return d;
}

}  // namespace autodt
