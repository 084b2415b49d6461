// Lane helpers shared by the AVX2 kernels of level_set.cpp and mls.cpp
// (private to pbls/core). One definition for both files, so that a unity
// build (CMAKE_UNITY_BUILD, the debug-asan preset) can put them in one
// translation unit.
#pragma once

#include "pbls/core/simd.h"

#include <cstdint>

#if PBLS_AVX2_KERNELS
#include <immintrin.h>

namespace pbls::simd_lanes {

// Lane masks for a block of n < 8 remaining points: kTail + 8 - n holds n
// all-ones lanes followed by zeros.
alignas(32) inline constexpr int32_t kTail[16] = {-1, -1, -1, -1, -1, -1, -1, -1, 0, 0, 0, 0, 0, 0, 0, 0};

PBLS_TARGET_AVX2_FMA __attribute__((always_inline)) inline __m256i tail_mask(uint32_t n) {
  return _mm256_loadu_si256(reinterpret_cast<const __m256i*>(kTail + 8 - n));
}

// Eight floats from a + i, or only the lanes set in `lanes` when the block
// is not full (masked lanes read nothing, so the tail never reads past the
// array).
PBLS_TARGET_AVX2_FMA __attribute__((always_inline)) inline __m256 load8(const float* a, uint32_t i, bool full,
                                                                         __m256i lanes) {
  return full ? _mm256_loadu_ps(a + i) : _mm256_maskload_ps(a + i, lanes);
}

}  // namespace pbls::simd_lanes
#endif
