/// @file fit_storage.h
/// @brief The compact form in which a LevelSet keeps its points' MLS fits:
/// the constant term as a float, the gradient and the Hessian each as
/// 16-bit integer mantissas sharing one power-of-two exponent per point
/// (block floating point), 24 bytes per point in 3D instead of 40.
///
/// Why this format (docs/tracing.md sec. 8 has the measurements). The
/// Dolbow value is a weighted mean of S_j(d_j), d_j = x - x_j, |d_j| < r_j
/// (about 2h), S_j(d) = a + g . d + d^T H d / 2 (quadratic.h), so an
/// absolute error e in a coefficient moves phi by at most e |d|^p, p = 0,
/// 1, 2 for a, g, H. The surface error of the float fits at h = 0.04 is
/// 3.9e-5, about 1e-3 h, and the stored form must stay well below it:
///  - IEEE half (relative error 2^-11 = 4.9e-4) on the gradient of a
///    distance field (|g| ~ 1) gives up to 4.9e-4 * 2h * sqrt(3) ~ 1.7e-3 h
///    per point: the size of the surface error itself. Half's exponent
///    range (6e-5 to 65504) also ties the precision of H (units 1/length)
///    to the scene's units.
///  - A fixed-point scale per column is ruined by one degenerate fit with
///    a huge coefficient (tests/core/test_degenerate.cpp builds some).
///  - One exponent per point and group (gradient; Hessian) chosen from the
///    group's largest entry M, with mantissas in [-32767, 32767], keeps
///    every entry within half a unit of the last place, 2^-15 M = 3.1e-5 M:
///    on a distance field 3.1e-5 * 2h * sqrt(3) ~ 1.1e-4 h for the gradient
///    term, ten times below the surface error, whatever the units and
///    whatever the other points' fits. The Hessian term, times |d|^2 / 2,
///    is smaller still. The constant term a is the value itself near the
///    surface and stays a float.
/// Decoding m * 2^e is exact in float (a 16-bit integer times a power of
/// two, e >= -126 keeps it normal), so every reader (the scalar and the
/// AVX2 sums, the renderer's kernels and brick caches) sees the same float
/// coefficients: the surface is the Dolbow interpolant of the decoded fits.
#pragma once

#include "pbls/core/quadratic.h"
#include "pbls/core/simd.h"

#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <vector>

#if PBLS_AVX2_KERNELS
#include <immintrin.h>
#endif

namespace pbls {

/// The power of two 2^e as a float, e in [-126, 127] (built from its bits).
inline float exp2_int(int e) { return std::bit_cast<float>(uint32_t(e + 127) << 23); }

template <int D>
struct FitStorage {
  static constexpr int NC = quadratic_size(D);
  static constexpr int NM = NC - 1;  ///< mantissas: g_0..g_{D-1}, then H as in quadratic.h
  /// Readers may load 8 entries of a column from any index below size():
  /// every column carries kPad zero entries past the last point.
  static constexpr size_t kPad = 8;

  std::vector<float> a;                             ///< constant term, float
  std::array<std::vector<int16_t>, size_t(NM)> m;   ///< mantissas of c[1 + k]
  std::vector<int8_t> eg, eh;                       ///< exponents of the gradient, the Hessian

  size_t size() const { return a.size() < kPad ? 0 : a.size() - kPad; }

  void resize(size_t n) {
    a.assign(n + kPad, 0.0f);
    for (auto& v : m) v.assign(n + kPad, 0);
    eg.assign(n + kPad, 0);
    eh.assign(n + kPad, 0);
  }

  size_t bytes() const {
    size_t b = a.capacity() * sizeof(float) + eg.capacity() + eh.capacity();
    for (const auto& v : m) b += v.capacity() * sizeof(int16_t);
    return b;
  }

  /// Rounds q to the stored form at slot i (q finite). Returns the largest
  /// absolute error made in any coefficient, for tests.
  float store(size_t i, const Quadratic<D>& q) {
    a[i] = q.c[0];
    float err = 0.0f;
    err = std::max(err, store_group(i, q, 1, 1 + D, eg));
    err = std::max(err, store_group(i, q, 1 + D, NC, eh));
    return err;
  }

  float scale_g(size_t i) const { return exp2_int(eg[i]); }
  float scale_h(size_t i) const { return exp2_int(eh[i]); }
  /// Coefficient k (quadratic.h's layout) of point i, decoded.
  float coefficient(int k, size_t i) const {
    if (k == 0) return a[i];
    return float(m[size_t(k - 1)][i]) * (k <= D ? scale_g(i) : scale_h(i));
  }
  Quadratic<D> get(size_t i) const {
    Quadratic<D> q;
    q.c[0] = a[i];
    const float sg = scale_g(i), sh = scale_h(i);
    for (int k = 1; k < NC; ++k) q.c[k] = float(m[size_t(k - 1)][i]) * (k <= D ? sg : sh);
    return q;
  }

 private:
  // Coefficients [k0, k1) of q share one exponent e: M = f 2^E with f in
  // [0.5, 1) (frexp), e = E - 15, so that |c| 2^-e <= f 2^15 < 32768 and
  // the rounded mantissa fits int16 after clamping the one case that
  // rounds up to 32768 (an error of at most one unit, 2^-15 M).
  float store_group(size_t i, const Quadratic<D>& q, int k0, int k1, std::vector<int8_t>& ex) {
    float M = 0.0f;
    for (int k = k0; k < k1; ++k) M = std::max(M, std::abs(q.c[k]));
    int E = 0;
    std::frexp(M, &E);
    int e = M > 0.0f ? E - 15 : 0;
    if (e < -126) e = -126;  // entries below 2^-111: absolute error 2^-127
    ex[i] = int8_t(e);       // E <= 128 for finite M, so e <= 113
    const float s = exp2_int(e), inv = exp2_int(-e);
    float err = 0.0f;
    for (int k = k0; k < k1; ++k) {
      float r = std::nearbyint(q.c[k] * inv);
      r = std::min(32767.0f, std::max(-32767.0f, r));
      m[size_t(k - 1)][i] = int16_t(r);
      err = std::max(err, std::abs(r * s - q.c[k]));
    }
    return err;
  }
};

#if PBLS_AVX2_KERNELS
namespace fit_lanes {

/// 2^e for the eight int8 exponents at e + i (reads 8 bytes: the columns'
/// padding makes that safe at the tail).
PBLS_TARGET_AVX2_FMA __attribute__((always_inline)) inline __m256 scale8(const int8_t* e, size_t i) {
  const __m256i v = _mm256_cvtepi8_epi32(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(e + i)));
  return _mm256_castsi256_ps(_mm256_slli_epi32(_mm256_add_epi32(v, _mm256_set1_epi32(127)), 23));
}

/// The eight mantissas at m + i times `scale` (reads 16 bytes).
PBLS_TARGET_AVX2_FMA __attribute__((always_inline)) inline __m256 decode8(const int16_t* m, size_t i,
                                                                           __m256 scale) {
  const __m256i v = _mm256_cvtepi16_epi32(_mm_loadu_si128(reinterpret_cast<const __m128i*>(m + i)));
  return _mm256_mul_ps(_mm256_cvtepi32_ps(v), scale);
}

}  // namespace fit_lanes
#endif

}  // namespace pbls
