/// @file simd.h
/// @brief The instruction set the hot kernels run with, chosen at run time.
///
/// The default build targets the compiler's x86-64 baseline (SSE2), so the
/// program runs on any x86-64 CPU. The hot loops (the MLS gather, normal
/// equations and solve in mls.cpp, the Dolbow sums in level_set.cpp, the
/// renderer's segment sums) have a second version compiled for AVX2+FMA
/// alone, through GCC target attributes (PBLS_TARGET_AVX2_FMA), taken when
/// this CPU and its OS support both. A whole-program -march (CMake's
/// PBLS_MARCH) leaves the choice to run time all the same.
///
/// Why target attributes and not AVX2 translation units: a TU compiled with
/// -mavx2 emits its own out-of-line copies of the inline functions and
/// templates it uses (Eigen, std, this library's headers), and the linker
/// keeps one copy of each, possibly the AVX2 one, for every caller. A
/// target attribute changes the code of the function it marks only; inline
/// code from headers that it calls is inlined into it or called as the
/// baseline copy, and GCC never inlines an AVX2 function into a baseline
/// caller. The marked functions have internal linkage and are reached only
/// through a test of use_avx2_fma().
#pragma once

#include <atomic>
#include <cstdint>

// The AVX2+FMA kernels exist on x86-64 only; elsewhere cpu_simd() is
// Baseline and only the portable loops are compiled.
#if defined(__x86_64__)
#define PBLS_AVX2_KERNELS 1
#else
#define PBLS_AVX2_KERNELS 0
#endif

/// Compiles one function for AVX2+FMA (see the file comment). Helpers it
/// calls that use AVX2 intrinsics need the attribute too. Name the
/// functions that keep an out-of-line body *_avx2: the ctest scan
/// tests/check_avx2_confined.sh allows AVX instructions in those only.
#define PBLS_TARGET_AVX2_FMA __attribute__((target("avx2,fma")))

namespace pbls {

enum class Simd : uint8_t {
  Baseline = 0,  ///< SSE2, the x86-64 baseline
  Avx2Fma = 1,   ///< AVX2 and FMA3 (x86-64-v3's vector units)
};
const char* to_string(Simd s);

/// The best kernels this CPU and OS can run (CPUID and XGETBV, read once).
Simd cpu_simd();

/// Chooses the kernels; the start value is cpu_simd(). Tests compare the
/// two versions with it. Throws pbls::Error for Avx2Fma on a CPU without
/// it. Call it while no evaluation runs on another thread.
void set_simd(Simd s);

namespace detail {
// 0: not chosen yet; otherwise 1 + the Simd value. Constant-initialised, so
// that it is valid in static initialisers of other translation units.
inline std::atomic<uint8_t> simd_state{0};
Simd choose_simd();
}  // namespace detail

/// The kernels in use. A relaxed load: the value changes only in set_simd().
inline Simd active_simd() {
  const uint8_t s = detail::simd_state.load(std::memory_order_relaxed);
  return s != 0 ? Simd(s - 1) : detail::choose_simd();
}
inline bool use_avx2_fma() { return active_simd() == Simd::Avx2Fma; }

}  // namespace pbls
