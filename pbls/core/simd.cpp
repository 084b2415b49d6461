#include "pbls/core/simd.h"

#include "pbls/base/error.h"

namespace pbls {

const char* to_string(Simd s) {
  switch (s) {
    case Simd::Baseline: return "baseline";
    case Simd::Avx2Fma: return "avx2+fma";
  }
  return "?";
}

Simd cpu_simd() {
  // libgcc reports AVX2 and FMA only when the OS saves the YMM registers
  // (XGETBV), so a CPU with AVX2 under an OS without it reads as baseline.
  // __builtin_cpu_init is needed when this runs before libgcc's own
  // constructor, from another translation unit's static initialiser.
  static const Simd detected = [] {
#if PBLS_AVX2_KERNELS
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") ? Simd::Avx2Fma : Simd::Baseline;
#else
    return Simd::Baseline;
#endif
  }();
  return detected;
}

namespace detail {
Simd choose_simd() {
  const Simd s = cpu_simd();
  // Two threads may both get here first; they store the same value.
  simd_state.store(uint8_t(1 + uint8_t(s)), std::memory_order_relaxed);
  return s;
}
}  // namespace detail

void set_simd(Simd s) {
  if (s == Simd::Avx2Fma && cpu_simd() != Simd::Avx2Fma)
    throw Error("simd: this CPU (or its OS) does not support AVX2 and FMA");
  detail::simd_state.store(uint8_t(1 + uint8_t(s)), std::memory_order_relaxed);
}

}  // namespace pbls
