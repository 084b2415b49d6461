#include "pbls/core/mls.h"

#include "pbls/core/kernel.h"
#include "pbls/core/simd.h"
#include "simd_lanes.h"

#include <algorithm>
#include <cmath>

#if PBLS_AVX2_KERNELS
#include <immintrin.h>
#endif

namespace pbls {

const char* to_string(FitKind k) {
  switch (k) {
    case FitKind::Quadratic: return "quadratic";
    case FitKind::Widened: return "widened";
    case FitKind::Linear: return "linear";
    case FitKind::Degenerate: return "degenerate";
  }
  return "?";
}

template <int D>
Fitter<D>::Fitter(const PointCloud<D>& cloud, const NeighborGrid<D>& grid, const FitParams& params)
    : cloud_(cloud), grid_(grid), params_(params) {
  min_neighbors_ = params.min_neighbors > 0 ? params.min_neighbors : default_min_neighbors(D);
  for (auto& d : d_) d.resize(256);
  s_.resize(256);
  w_.resize(256);
}

namespace {

#if PBLS_AVX2_KERNELS
// Permutations that move the lanes selected by an 8-bit mask to the front,
// for compressing vectors with _mm256_permutevar8x32_ps.
struct CompressTable {
  alignas(32) int32_t perm[256][8];
  CompressTable() {
    for (int m = 0; m < 256; ++m) {
      int n = 0;
      for (int l = 0; l < 8; ++l)
        if (m & (1 << l)) perm[m][n++] = l;
      for (; n < 8; ++n) perm[m][n] = 0;
    }
  }
};
const CompressTable kCompress;

using simd_lanes::kTail;
using simd_lanes::load8;

// The points of [b, e) within sqrt(r2) of x, eight candidates per step:
// distance test, Wendland weight, and the selected lanes compressed to the
// front of the scratch arrays at n. Returns the new count. The arrays have
// room for e - b + 8 more entries.
template <int D>
PBLS_TARGET_AVX2_FMA int gather_range_avx2(const float* const* pos, const float* values, const float* x, float r2,
                                           float inv_r, uint32_t b, uint32_t e, float* const* d_out, float* w_out,
                                           float* s_out, int n) {
  __m256 X[D];
  for (int k = 0; k < D; ++k) X[k] = _mm256_set1_ps(x[k]);
  const __m256 R2 = _mm256_set1_ps(r2), IR = _mm256_set1_ps(inv_r);
  const __m256 one = _mm256_set1_ps(1.0f), four = _mm256_set1_ps(4.0f);
  for (uint32_t i = b; i < e; i += 8) {
    const uint32_t left = e - i;
    const bool full = left >= 8;
    const __m256i lanes =
        full ? _mm256_set1_epi32(-1) : _mm256_loadu_si256(reinterpret_cast<const __m256i*>(kTail + 8 - left));
    // d = x_i - x (neighbour minus centre), as the scaled basis expects.
    __m256 d[D];
    __m256 d2 = _mm256_setzero_ps();
#pragma GCC unroll 3
    for (int k = 0; k < D; ++k) {
      d[k] = _mm256_sub_ps(load8(pos[k], i, full, lanes), X[k]);
      d2 = _mm256_fmadd_ps(d[k], d[k], d2);
    }
    const __m256 in = _mm256_and_ps(_mm256_cmp_ps(d2, R2, _CMP_LT_OQ), _mm256_castsi256_ps(lanes));
    const int m = _mm256_movemask_ps(in);
    if (m == 0) continue;
    const __m256 q = _mm256_mul_ps(_mm256_sqrt_ps(d2), IR);
    const __m256 a = _mm256_sub_ps(one, q);
    const __m256 a2 = _mm256_mul_ps(a, a);
    const __m256 w = _mm256_mul_ps(_mm256_mul_ps(a2, a2), _mm256_fmadd_ps(four, q, one));
    const __m256i perm = _mm256_load_si256(reinterpret_cast<const __m256i*>(kCompress.perm[m]));
#pragma GCC unroll 3
    for (int k = 0; k < D; ++k) _mm256_storeu_ps(d_out[k] + n, _mm256_permutevar8x32_ps(d[k], perm));
    _mm256_storeu_ps(w_out + n, _mm256_permutevar8x32_ps(w, perm));
    _mm256_storeu_ps(s_out + n, _mm256_permutevar8x32_ps(load8(values, i, full, lanes), perm));
    n += __builtin_popcount(unsigned(m));
  }
  return n;
}
#endif

}  // namespace

template <int D>
int Fitter<D>::gather(const Vec<D>& x, float r, const float* values) {
  const float r2 = r * r;
  const float inv_r = 1.0f / r;
  int n = 0;
  auto reserve = [&](int extra) {
    if (size_t(n + extra) > s_.size()) {
      const size_t cap = 2 * s_.size() + size_t(extra);
      for (auto& d : d_) d.resize(cap);
      s_.resize(cap);
      w_.resize(cap);
    }
  };
  bool gathered = false;
#if PBLS_AVX2_KERNELS
  if constexpr (D >= 2) {
    if (use_avx2_fma()) {
      const float* pos[D];
      float xc[D];
      for (int k = 0; k < D; ++k) {
        pos[k] = cloud_.pos[size_t(k)].data();
        xc[k] = x[k];
      }
      grid_.for_each_range(x, r, [&](uint32_t b, uint32_t e) {
        reserve(int(e - b) + 8);
        float* dst[D];
        for (int k = 0; k < D; ++k) dst[k] = d_[k].data();
        n = gather_range_avx2<D>(pos, values, xc, r2, inv_r, b, e, dst, w_.data(), s_.data(), n);
      });
      gathered = true;
    }
  }
#endif
  if (!gathered) {
    grid_.for_each_range(x, r, [&](uint32_t b, uint32_t e) {
      reserve(int(e - b) + 8);
      for (uint32_t i = b; i < e; ++i) {
        const float d2 = dist2_to(cloud_, i, x);
        if (d2 >= r2) continue;
        for (int k = 0; k < D; ++k) d_[k][size_t(n)] = cloud_.pos[k][i] - x[k];
        w_[size_t(n)] = wendland_q(std::sqrt(d2) * inv_r);
        s_[size_t(n)] = values[i];
        ++n;
      }
    });
  }
  // Pad to a multiple of 8 with zero weights (and zero offsets, so that the
  // padded monomials are finite).
  reserve(8);
  for (int i = n; i < ((n + 7) & ~7); ++i) {
    for (int k = 0; k < D; ++k) d_[k][size_t(i)] = 0.0f;
    w_[size_t(i)] = 0.0f;
    s_[size_t(i)] = 0.0f;
  }
  return n;
}

namespace {

// Monomials of degree <= 4 in D variables, the entries of the moment
// matrix sum_i w_i p(u_i) p(u_i)^T: entry (a, b) is the moment of the
// monomial with exponents e_a + e_b. Assembling 35 moments (3D) instead of
// 55 matrix entries per neighbour saves a third of the work; the table is
// constexpr so the unrolled loops below index registers, not memory.
template <int D>
struct MomentTable {
  static constexpr int kBasis = quadratic_size(D);
  static constexpr int kMoments = D == 3 ? 35 : (D == 2 ? 15 : 5);
  // Moments grouped by (i, j): w u^i v^j is formed once and multiplied by
  // each w^k; pairs[p] = (i, j), first moment index and count of its k's.
  static constexpr int kPairs = D == 3 ? 15 : (D == 2 ? 15 : 5);
  int exps[kMoments][3] = {};
  int pair_ij[kPairs][2] = {};
  int pair_first[kPairs] = {};
  int pair_count[kPairs] = {};
  int entry[kBasis][kBasis] = {};  // moment index of M[a][b]
  int basis_exp[kBasis][3] = {};
  constexpr MomentTable() {
    int e[kBasis][3] = {};
    for (int k = 0; k < D; ++k) e[1 + k][k] = 1;
    for (int k = 0; k < D; ++k) e[1 + D + k][k] = 2;
    for (int m = 0; m < sym_size(D) - D; ++m) {
      e[1 + 2 * D + m][Quadratic<D>::off_a(m)] += 1;
      e[1 + 2 * D + m][Quadratic<D>::off_b(m)] += 1;
    }
    int n = 0, p = 0;
    for (int i = 0; i <= 4; ++i)
      for (int j = 0; j <= (D > 1 ? 4 - i : 0); ++j) {
        pair_ij[p][0] = i;
        pair_ij[p][1] = j;
        pair_first[p] = n;
        for (int k = 0; k <= (D > 2 ? 4 - i - j : 0); ++k) {
          exps[n][0] = i;
          exps[n][1] = j;
          exps[n][2] = k;
          ++n;
        }
        pair_count[p] = n - pair_first[p];
        ++p;
      }
    for (int a = 0; a < kBasis; ++a) {
      for (int t = 0; t < 3; ++t) basis_exp[a][t] = e[a][t];
      for (int b = 0; b < kBasis; ++b) {
        const int s0 = e[a][0] + e[b][0], s1 = e[a][1] + e[b][1], s2 = e[a][2] + e[b][2];
        for (int m = 0; m < kMoments; ++m)
          if (exps[m][0] == s0 && exps[m][1] == s1 && exps[m][2] == s2) entry[a][b] = m;
      }
    }
  }
};

template <int D>
constexpr MomentTable<D> kMomentTable{};

// Four doubles per operation: GCC/Clang vector extension, one AVX register
// in the AVX2+FMA version (with the products contracted into FMAs), two
// SSE2 halves in the baseline one.
typedef double v4d __attribute__((vector_size(32)));

template <int D>
using Moments = double[quadratic_size(D)][quadratic_size(D)];

// The normal equations M, b of the n gathered points (offsets d[k], weights
// w, values s, padded to a multiple of 4) in the scaled basis u = d / r.
// One body for both versions: always_inline puts a copy into the AVX2+FMA
// wrapper below, compiled for its target, and one into Fitter::assemble.
template <int D>
__attribute__((always_inline)) inline void assemble_body(const float* const* d, const float* w_in, const float* s_in,
                                                         int n, float r, Moments<D>& M, double* b) {
  constexpr int N = quadratic_size(D);
  constexpr const MomentTable<D>& tab = kMomentTable<D>;
  constexpr int K = MomentTable<D>::kMoments;
  v4d mom[K], rhs[N];
  for (auto& m : mom) m = v4d{0, 0, 0, 0};
  for (auto& v : rhs) v = v4d{0, 0, 0, 0};
  const double inv_r = 1.0 / double(r);
  for (int i = 0; i < n; i += 4) {
    // Powers u^0..u^4 of the scaled offsets u = d / r, per axis.
    v4d pw[3][5];
    for (int k = 0; k < 3; ++k) {
      pw[k][0] = v4d{1, 1, 1, 1};
      if (k >= D) continue;
      const float* dk = d[k] + i;
      const v4d u = v4d{dk[0], dk[1], dk[2], dk[3]} * inv_r;
      for (int p = 1; p <= 4; ++p) pw[k][p] = pw[k][p - 1] * u;
    }
    const float* wf = w_in + i;
    const float* sf = s_in + i;
    const v4d w = v4d{wf[0], wf[1], wf[2], wf[3]};
    const v4d ws = w * v4d{sf[0], sf[1], sf[2], sf[3]};
    // sum w u^i v^j w^k: one product per (i, j) pair, one FMA per moment.
#pragma GCC unroll 16
    for (int p = 0; p < MomentTable<D>::kPairs; ++p) {
      const v4d wij = w * pw[0][tab.pair_ij[p][0]] * pw[1][tab.pair_ij[p][1]];
#pragma GCC unroll 5
      for (int k = 0; k < tab.pair_count[p]; ++k) mom[tab.pair_first[p] + k] += wij * pw[2][k];
    }
#pragma GCC unroll 10
    for (int a = 0; a < N; ++a)
      rhs[a] += ws * pw[0][tab.basis_exp[a][0]] * pw[1][tab.basis_exp[a][1]] * pw[2][tab.basis_exp[a][2]];
  }
  double msum[K];
  for (int m = 0; m < K; ++m) msum[m] = mom[m][0] + mom[m][1] + mom[m][2] + mom[m][3];
  for (int a = 0; a < N; ++a) {
    b[a] = rhs[a][0] + rhs[a][1] + rhs[a][2] + rhs[a][3];
    for (int c = 0; c < N; ++c) M[a][c] = msum[tab.entry[a][c]];
  }
}

// Cholesky factorisation of the leading nterms x nterms block of M with a
// pivot test, then the solve. Terms are taken in order; a term whose pivot
// d_k = M_kk - sum_m L_km^2 is below tol * M_kk (or whose M_kk is
// numerically zero against M_00) is undetermined by the data. With
// all_or_nothing the solve fails on the first such term; otherwise the term
// is dropped (its coefficient set to 0) and the rest is solved.
template <int D>
__attribute__((always_inline)) inline bool solve_body(const Moments<D>& M, const double* b_in, double tol, int nterms,
                                                      bool all_or_nothing, double* beta, int* rank) {
  constexpr int N = quadratic_size(D);
  if (all_or_nothing && nterms == N) {
    // The common case, without the bookkeeping of dropped terms.
    double L[N][N];
    const double m00 = M[0][0];
    for (int k = 0; k < N; ++k) {
      double d = M[k][k];
      for (int m = 0; m < k; ++m) d -= L[k][m] * L[k][m];
      if (!(M[k][k] > 1e-8 * m00 && d > tol * M[k][k])) return false;
      const double lkk = std::sqrt(d), inv = 1.0 / lkk;
      L[k][k] = lkk;
      for (int i = k + 1; i < N; ++i) {
        double v = M[i][k];
        for (int m = 0; m < k; ++m) v -= L[i][m] * L[k][m];
        L[i][k] = v * inv;
      }
    }
    double y[N];
    for (int i = 0; i < N; ++i) {
      double v = b_in[i];
      for (int m = 0; m < i; ++m) v -= L[i][m] * y[m];
      y[i] = v / L[i][i];
    }
    for (int i = N - 1; i >= 0; --i) {
      double v = y[i];
      for (int m = i + 1; m < N; ++m) v -= L[m][i] * beta[m];
      beta[i] = v / L[i][i];
    }
    *rank = N;
    return true;
  }
  double L[N][N];
  bool keep[N];
  const double m00 = M[0][0];
  for (int k = 0; k < nterms; ++k) {
    keep[k] = false;
    double d = M[k][k];
    for (int m = 0; m < k; ++m)
      if (keep[m]) d -= L[k][m] * L[k][m];
    const bool ok = M[k][k] > 1e-8 * m00 && d > tol * M[k][k];
    if (!ok) {
      if (all_or_nothing) return false;
      for (int i = k; i < nterms; ++i) L[i][k] = 0.0;
      continue;
    }
    keep[k] = true;
    const double lkk = std::sqrt(d);
    L[k][k] = lkk;
    for (int i = k + 1; i < nterms; ++i) {
      double v = M[i][k];
      for (int m = 0; m < k; ++m)
        if (keep[m]) v -= L[i][m] * L[k][m];
      L[i][k] = v / lkk;
    }
  }
  // Forward substitution L y = b, then back substitution L^T beta = y.
  double y[N];
  for (int i = 0; i < nterms; ++i) {
    if (!keep[i]) {
      y[i] = 0.0;
      continue;
    }
    double v = b_in[i];
    for (int m = 0; m < i; ++m)
      if (keep[m]) v -= L[i][m] * y[m];
    y[i] = v / L[i][i];
  }
  int rk = 0;
  for (int i = nterms - 1; i >= 0; --i) {
    if (!keep[i]) {
      beta[i] = 0.0;
      continue;
    }
    ++rk;
    double v = y[i];
    for (int m = i + 1; m < nterms; ++m)
      if (keep[m]) v -= L[m][i] * beta[m];
    beta[i] = v / L[i][i];
  }
  for (int i = nterms; i < N; ++i) beta[i] = 0.0;
  *rank = rk;
  return true;
}

#if PBLS_AVX2_KERNELS
template <int D>
PBLS_TARGET_AVX2_FMA void assemble_avx2(const float* const* d, const float* w, const float* s, int n, float r,
                                        Moments<D>& M, double* b) {
  assemble_body<D>(d, w, s, n, r, M, b);
}
// The solve is a small part of a fit; compiled with FMA it rounds as the
// rest of the AVX2 version does, and the fits on an AVX2 CPU are the same
// bits as those of a whole build with PBLS_MARCH=x86-64-v3.
template <int D>
PBLS_TARGET_AVX2_FMA bool solve_avx2(const Moments<D>& M, const double* b, double tol, int nterms,
                                     bool all_or_nothing, double* beta, int* rank) {
  return solve_body<D>(M, b, tol, nterms, all_or_nothing, beta, rank);
}
#endif

}  // namespace

template <int D>
void Fitter<D>::assemble(int n, float r) {
  const float* d[D];
  for (int k = 0; k < D; ++k) d[k] = d_[k].data();
#if PBLS_AVX2_KERNELS
  if (use_avx2_fma()) return assemble_avx2<D>(d, w_.data(), s_.data(), n, r, M_, b_);
#endif
  assemble_body<D>(d, w_.data(), s_.data(), n, r, M_, b_);
}

template <int D>
bool Fitter<D>::solve(int nterms, bool all_or_nothing, double* beta, int* rank) const {
#if PBLS_AVX2_KERNELS
  if (use_avx2_fma()) return solve_avx2<D>(M_, b_, params_.pivot_tolerance, nterms, all_or_nothing, beta, rank);
#endif
  return solve_body<D>(M_, b_, params_.pivot_tolerance, nterms, all_or_nothing, beta, rank);
}

template <int D>
FitResult<D> Fitter<D>::fit_at(const Vec<D>& x, float r0, const float* values) {
  constexpr int N = quadratic_size(D);
  const float rmax = r0 * params_.max_radius_factor;
  float r = r0;
  int n = gather(x, r, values);
  // Too few points inside: grow the radius geometrically. The count grows
  // like r^D, so a point at the edge of a band (half a ball of neighbours)
  // needs one or two steps; an isolated point stops at the cap.
  while (n < min_neighbors_ && r < rmax) {
    r = std::min(r * params_.growth, rmax);
    n = gather(x, r, values);
  }

  FitResult<D> res;
  double beta[N];
  int rank = 0;
  bool quadratic = false;
  for (;;) {
    // Normal equations M beta = b with M = sum w p p^T, b = sum w s p.
    assemble(n, r);

    if (n >= N && solve(N, true, beta, &rank)) {
      quadratic = true;
      break;
    }
    if (r >= rmax) break;
    r = std::min(r * params_.growth, rmax);
    n = gather(x, r, values);
  }

  if (!quadratic) {
    // Linear fallback on the moments already assembled at the cap radius;
    // the leading (1 + D) block of M is the linear system.
    solve(linear_size(D), false, beta, &rank);
    res.kind = rank == linear_size(D) ? FitKind::Linear : FitKind::Degenerate;
  } else {
    res.kind = r > r0 ? FitKind::Widened : FitKind::Quadratic;
  }
  res.radius = r;
  res.neighbors = n;

  // Back to world units: S(d) = sum beta_k p_k(d / r).
  const double ir = 1.0 / double(r), ir2 = ir * ir;
  res.q.c[0] = float(beta[0]);
  for (int k = 0; k < D; ++k) res.q.c[1 + k] = float(beta[1 + k] * ir);
  for (int k = 0; k < D; ++k) res.q.c[1 + D + k] = float(2.0 * beta[1 + D + k] * ir2);
  for (int m = 0; m < sym_size(D) - D; ++m) res.q.c[1 + 2 * D + m] = float(beta[1 + 2 * D + m] * ir2);
  return res;
}

template class Fitter<1>;
template class Fitter<2>;
template class Fitter<3>;

}  // namespace pbls
