// HIPS_AVX_CLONES before a hot function's definition: on x86-64 (GCC) it is compiled twice, for
// AVX and for the baseline, and the loader picks the AVX one where the CPU has it. AVX alone
// brings no fused multiply-add: the clone runs the same IEEE operations (GCC reorders no sums
// without -ffast-math), with three-operand instructions and wider registers, so its results
// are the same to the bit. Elsewhere (the unit's ARM, clang) it is nothing.
#pragma once

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define HIPS_AVX_CLONES __attribute__((target_clones("avx", "default")))
#else
#define HIPS_AVX_CLONES
#endif
