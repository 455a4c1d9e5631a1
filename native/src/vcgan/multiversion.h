// Function multiversioning for the hand-written kernels of autodt_vcgan. Private.
#pragma once

// A kernel marked AUTODT_VCGAN_MULTIVERSION is compiled for AVX-512, AVX2 + FMA and the baseline,
// and the best one the CPU supports is picked at load time (GCC target_clones): loops over 9
// channels or over weight arrays vectorise far better than with the SSE2 baseline of a generic
// x86-64 build. Elsewhere it is an ordinary function. Helpers it calls should be
// AUTODT_VCGAN_INLINE so they are compiled into each clone.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define AUTODT_VCGAN_MULTIVERSION __attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")))
#else
#define AUTODT_VCGAN_MULTIVERSION
#endif
#define AUTODT_VCGAN_INLINE inline __attribute__((always_inline))
