#include "pbls/core/level_set.h"

#include "pbls/base/error.h"
#include "pbls/core/simd.h"
#include "simd_lanes.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <sstream>

#if PBLS_AVX2_KERNELS
#include <immintrin.h>
#endif

namespace pbls {

template <int D>
LevelSet<D>::LevelSet(PointCloud<D> cloud, const LevelSetParams& params) : params_(params) {
  if (!(params.radius > 0.0f) || !std::isfinite(params.radius)) {
    std::ostringstream os;
    os << "level set: kernel radius must be positive and finite, got " << params.radius;
    throw Error(os.str());
  }
  cloud.validate();
  cloud_ = std::move(cloud);
  float cell = params.radius;
  if (cloud_.has_radius())
    for (float r : cloud_.radius) cell = std::max(cell, r);
  perm_ = grid_.sort(cloud_, cell);
  bounds_ = cloud_.bounds();
  fit_all();
}

template <int D>
void LevelSet<D>::require_refittable(const char* what) const {
  if (!refittable_)
    throw Error(std::string("level set: ") + what +
                ": the values were released for rendering (release_refit_data), so the points cannot be refitted");
}

template <int D>
std::vector<float>& LevelSet<D>::mutable_values() {
  require_refittable("mutable_values");
  return cloud_.value;
}

template <int D>
void LevelSet<D>::release_refit_data(bool positions_16bit) {
  // Swapping with empty vectors frees the memory (clear() keeps capacity).
  std::vector<float>().swap(cloud_.value);
  std::vector<FitKind>().swap(kinds_);
  std::vector<uint32_t>().swap(perm_);
  refittable_ = false;
  // A radius column that only repeats the default carries nothing (the
  // grid's cell is the largest radius either way). The weights then divide
  // by the same radius through its reciprocal, a rounding apart.
  if (cloud_.has_radius() &&
      std::all_of(cloud_.radius.begin(), cloud_.radius.end(), [&](float r) { return r == params_.radius; })) {
    std::vector<float>().swap(cloud_.radius);
    cloud_.radius_enabled = false;
  }
  if (!positions_16bit || compact_positions() || cloud_.pos[0].empty()) return;
  // Positions as offsets o in [0, 65535] within the point's cell, rounded
  // to nearest: decode(k, c, o) = base + o * step, step = cell / 2^16
  // (exact: a power-of-two scaling). The sort put each point in the cell
  // holding it up to the rounding of floor((x - origin) / cell); the clamp
  // covers a point that rounding put just outside its cell's lattice
  // (qerr_ records the largest move, for tests).
  const size_t n = size();
  qstep_ = std::ldexp(grid_.cell_size(), -16);
  const float inv = 1.0f / qstep_;
  for (auto& q : qpos_) q.assign(n + FitStorage<D>::kPad, 0);
  qerr_ = 0.0f;
  for (size_t l = 0; l < grid_.num_cells(); ++l) {
    const uint32_t b = grid_.cell_begin(l), e = grid_.cell_end(l);
    if (b == e) continue;
    const auto c = grid_.unlinear(l);
    for (int k = 0; k < D; ++k) {
      const float base = cell_base(k, c[k]);
      for (uint32_t i = b; i < e; ++i) {
        const float x = cloud_.pos[size_t(k)][i];
        const float o = std::clamp(std::nearbyint((x - base) * inv), 0.0f, 65535.0f);
        qpos_[size_t(k)][i] = uint16_t(o);
        qerr_ = std::max(qerr_, std::abs(decode(k, c[k], uint16_t(o)) - x));
      }
    }
  }
  for (auto& p : cloud_.pos) std::vector<float>().swap(p);
}

template <int D>
Vec<D> LevelSet<D>::position(size_t i) const {
  if (!compact_positions()) return cloud_.position(i);
  const auto c = grid_.unlinear(grid_.cell_holding(uint32_t(i)));
  Vec<D> p;
  for (int k = 0; k < D; ++k) p[k] = decode(k, c[k], qpos_[size_t(k)][i]);
  return p;
}

template <int D>
void LevelSet<D>::set_values(const std::vector<float>& values) {
  require_refittable("set_values");
  if (values.size() != cloud_.size()) throw Error("level set: set_values got the wrong number of values");
  for (size_t i = 0; i < values.size(); ++i)
    if (!std::isfinite(values[i]))
      throw Error("level set: point " + std::to_string(i) + ": non-finite value");
  cloud_.value = values;
  fit_all();
}

template <int D>
void LevelSet<D>::refit() {
  require_refittable("refit");
  for (size_t i = 0; i < cloud_.size(); ++i)
    if (!std::isfinite(cloud_.value[i]))
      throw Error("level set: point " + std::to_string(i) + ": non-finite value");
  fit_all();
}

template <int D>
void LevelSet<D>::fit_all() {
  const size_t n = cloud_.size();
  fits_.resize(n);
  kinds_.resize(n);
  std::vector<float> used_radius(n);
  std::vector<int> neighbors(n);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 512), [&](const tbb::blocked_range<size_t>& range) {
    Fitter<D> fitter(cloud_, grid_, params_.fit);
    for (size_t i = range.begin(); i != range.end(); ++i) {
      const FitResult<D> r = fitter.fit_point(uint32_t(i), point_radius(i));
      fits_.store(i, r.q);
      kinds_[i] = r.kind;
      used_radius[i] = r.radius;
      neighbors[i] = r.neighbors;
    }
  });
  report_ = FitReport{};
  report_.points = n;
  report_.min_neighbors = n ? std::numeric_limits<int>::max() : 0;
  for (size_t i = 0; i < n; ++i) {
    ++report_.by_kind[size_t(kinds_[i])];
    report_.max_radius = std::max(report_.max_radius, used_radius[i]);
    report_.min_neighbors = std::min(report_.min_neighbors, neighbors[i]);
  }
}

template <int D>
typename LevelSet<D>::Memory LevelSet<D>::memory() const {
  Memory m;
  for (int k = 0; k < D; ++k) {
    m.positions += cloud_.pos[k].capacity() * sizeof(float) + qpos_[size_t(k)].capacity() * sizeof(uint16_t);
    m.velocities += cloud_.velocity[k].capacity() * sizeof(float);
  }
  m.values = cloud_.value.capacity() * sizeof(float);
  m.radii = cloud_.radius.capacity() * sizeof(float);
  m.fits = fits_.bytes();
  m.kinds = kinds_.capacity() * sizeof(FitKind);
  m.permutation = perm_.capacity() * sizeof(uint32_t);
  m.grid = (grid_.num_cells() + 1) * sizeof(uint32_t);
  return m;
}

// ------------------------------------------------------ Dolbow sums ----

// The plain loop: every dimension, any build flags.
template <int D>
template <unsigned Need>
void LevelSet<D>::sums_scalar(const Vec<D>& x, DolbowSums<D>& s) const {
  const bool per_point = cloud_.has_radius();
  const float R = params_.radius;
  const float R2 = R * R, invR = 1.0f / R;
  PositionCursor at(*this);
  grid_.for_each_range(x, grid_.cell_size(), [&](uint32_t b, uint32_t e) {
    for (uint32_t i = b; i < e; ++i) {
      const Vec<D> p = at(i);
      Vec<D> d;
      float r2 = 0.0f;
      for (int k = 0; k < D; ++k) {
        d[k] = x[k] - p[k];
        r2 += d[k] * d[k];
      }
      float w;
      if (per_point) {
        const float ri = cloud_.radius[i];
        if (r2 >= ri * ri) continue;
        w = wendland_q(std::sqrt(r2) / ri);
      } else {
        if (r2 >= R2) continue;
        w = wendland_q(std::sqrt(r2) * invR);
      }
      const Quadratic<D> f = fit(i);
      s.P += w * f.value(d);
      if constexpr ((Need & (kGradient | kHessian)) != 0) s.G += w * f.gradient(d);
      if constexpr ((Need & kHessian) != 0) s.H += w * f.hessian();
      s.W += w;
      ++s.count;
    }
  });
}

#if PBLS_AVX2_KERNELS
namespace {

PBLS_TARGET_AVX2_FMA __attribute__((always_inline)) inline float hsum(__m256 v) {
  const __m128 lo = _mm256_castps256_ps128(v), hi = _mm256_extractf128_ps(v, 1);
  __m128 s = _mm_add_ps(lo, hi);
  s = _mm_add_ps(s, _mm_movehl_ps(s, s));
  s = _mm_add_ss(s, _mm_shuffle_ps(s, s, 1));
  return _mm_cvtss_f32(s);
}

using simd_lanes::load8;
using simd_lanes::tail_mask;

// Dolbow sums in 2D and 3D, eight candidate points per step. Every
// candidate of a row range is evaluated; lanes outside the kernel support
// get weight 0. This branch-free form beats filtering first because the
// candidates of a row are contiguous and the fits are stored one array per
// coefficient. Quadratic layout (quadratic.h): a, g_k, H_kk, then the
// off-diagonal H_ab in the order off_a/off_b give.
// kCompact: positions are LevelSet::compact_positions()' 16-bit offsets,
// decoded per lane as fma(o, step, fma(c, cell, origin)), the same two
// roundings as LevelSet::decode, so the same floats as every scalar reader.
// A range is one row of cells: c[1], c[2] are the row's, and a lane's c[0]
// is the first cell's plus the number of the range's cell bounds at or
// below its index.
template <int D, bool kGrad, bool kHess, bool kCompact>
PBLS_TARGET_AVX2_FMA void sums_avx2(const PointCloud<D>& cloud, const NeighborGrid<D>& grid,
                                    const FitStorage<D>& fits, float R,
                                    const std::array<std::vector<uint16_t>, size_t(D)>& qpos, float qstep,
                                    const Vec<D>& x, DolbowSums<D>& s) {
  constexpr int NC = quadratic_size(D);
  constexpr int NOFF = sym_size(D) - D;
  using Q = Quadratic<D>;
  const bool per_point = cloud.has_radius();
  __m256 X[D];
  for (int k = 0; k < D; ++k) X[k] = _mm256_set1_ps(x[k]);
  const __m256 R2 = _mm256_set1_ps(R * R), invR = _mm256_set1_ps(1.0f / R);
  const __m256 one = _mm256_set1_ps(1.0f), four = _mm256_set1_ps(4.0f), half = _mm256_set1_ps(0.5f);
  const __m256 zero = _mm256_setzero_ps();
  __m256 W = zero, P = zero, G[D], H[NC];
  for (auto& g : G) g = zero;
  for (auto& h : H) h = zero;
  int count = 0;
  const float* px[D];
  for (int k = 0; k < D; ++k) px[k] = cloud.pos[size_t(k)].data();
  const float* rad = cloud.radius.data();
  const float* c0 = fits.a.data();
  const int16_t* cm[NC - 1];
  for (int k = 0; k < NC - 1; ++k) cm[k] = fits.m[size_t(k)].data();
  const int8_t* eg = fits.eg.data();
  const int8_t* eh = fits.eh.data();

  uint32_t rg[NeighborGrid<D>::kMaxRanges][2];
  typename NeighborGrid<D>::RangeCells rc[NeighborGrid<D>::kMaxRanges];
  const int nr = kCompact ? grid.ranges_cells(x, grid.cell_size(), rg, rc) : grid.ranges(x, grid.cell_size(), rg);
  const uint16_t* qp[D];
  for (int k = 0; k < D; ++k) qp[k] = qpos[size_t(k)].data();
  const __m256 step = _mm256_set1_ps(qstep), cellv = _mm256_set1_ps(grid.cell_size());
  const __m256 org0 = _mm256_set1_ps(grid.origin()[0]);
  const __m256i iota = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  for (int r = 0; r < nr; ++r) {
    const uint32_t e = rg[r][1];
    // Per range: the lower corners of the row's cells along axes 1..D-1,
    // and the range's cell bounds. x_j is decoded as every scalar reader
    // decodes it (LevelSet::decode: fma(o, step, fma(c, cell, origin))),
    // and x - x_j formed from it, so these sums give the bits of the
    // renderer's block sums, which subtract the decoded floats (the
    // marcher relies on that: docs/tracing.md sec. 2).
    __m256 base[D];
    __m256i bnd[3];
    int nb = 0;
    if constexpr (kCompact) {
      for (int k = 1; k < D; ++k)
        base[k] = _mm256_set1_ps(std::fma(float(rc[r].c[k]), grid.cell_size(), grid.origin()[k]));
      nb = rc[r].nx - 1;
      for (int b = 0; b < nb; ++b) bnd[b] = _mm256_set1_epi32(int(rc[r].bound[b]) - 1);
    }
    for (uint32_t i = rg[r][0]; i < e; i += 8) {
      const uint32_t n = e - i;
      const bool full = n >= 8;
      const __m256i lanes = full ? _mm256_set1_epi32(-1) : tail_mask(n);
      __m256 d[D];
      __m256 r2 = zero;
      if constexpr (kCompact) {
        // Point indices are below 2^31 (uint32 counts well under it), so
        // the signed compare idx > bound - 1 is idx >= bound.
        const __m256i idx = _mm256_add_epi32(_mm256_set1_epi32(int(i)), iota);
        __m256i cx = _mm256_set1_epi32(rc[r].c[0]);
        for (int b = 0; b < nb; ++b) cx = _mm256_sub_epi32(cx, _mm256_cmpgt_epi32(idx, bnd[b]));
        base[0] = _mm256_fmadd_ps(_mm256_cvtepi32_ps(cx), cellv, org0);
#pragma GCC unroll 3
        for (int k = 0; k < D; ++k) {
          const __m256i o = _mm256_cvtepu16_epi32(_mm_loadu_si128(reinterpret_cast<const __m128i*>(qp[k] + i)));
          d[k] = _mm256_sub_ps(X[k], _mm256_fmadd_ps(_mm256_cvtepi32_ps(o), step, base[k]));
          r2 = _mm256_fmadd_ps(d[k], d[k], r2);
        }
      } else {
#pragma GCC unroll 3
        for (int k = 0; k < D; ++k) {
          d[k] = _mm256_sub_ps(X[k], load8(px[k], i, full, lanes));
          r2 = _mm256_fmadd_ps(d[k], d[k], r2);
        }
      }
      __m256 in, q;
      if (per_point) {
        // Masked-out lanes load radius 0 and fail r2 < 0.
        const __m256 ri = load8(rad, i, full, lanes);
        in = _mm256_and_ps(_mm256_cmp_ps(r2, _mm256_mul_ps(ri, ri), _CMP_LT_OQ), _mm256_castsi256_ps(lanes));
        const int m = _mm256_movemask_ps(in);
        if (m == 0) continue;
        count += __builtin_popcount(unsigned(m));
        q = _mm256_div_ps(_mm256_sqrt_ps(r2), _mm256_blendv_ps(one, ri, in));
      } else {
        in = _mm256_and_ps(_mm256_cmp_ps(r2, R2, _CMP_LT_OQ), _mm256_castsi256_ps(lanes));
        const int m = _mm256_movemask_ps(in);
        if (m == 0) continue;
        count += __builtin_popcount(unsigned(m));
        q = _mm256_mul_ps(_mm256_sqrt_ps(r2), invR);
      }
      // Wendland C2, eq. 2.2: (1 - q)^4 (4 q + 1), zero outside the support.
      const __m256 a = _mm256_sub_ps(one, q);
      const __m256 a2 = _mm256_mul_ps(a, a);
      const __m256 w = _mm256_and_ps(in, _mm256_mul_ps(_mm256_mul_ps(a2, a2), _mm256_fmadd_ps(four, q, one)));

      // The decoded coefficients (fit_storage.h), the same floats as fit(i).
      // Mantissa and exponent columns are padded, so whole loads are safe
      // at a tail; the lanes past it are masked out below.
      __m256 cf[NC];
      cf[0] = load8(c0, i, full, lanes);
      const __m256 sg = fit_lanes::scale8(eg, i), sh = fit_lanes::scale8(eh, i);
#pragma GCC unroll 9
      for (int k = 1; k < NC; ++k) cf[k] = fit_lanes::decode8(cm[k - 1], i, k <= D ? sg : sh);
      // S(d) = a + sum_k d_k (g_k + H_kk d_k / 2) + sum_{a<b} H_ab d_a d_b.
      __m256 S = cf[0];
#pragma GCC unroll 3
      for (int k = 0; k < D; ++k)
        S = _mm256_fmadd_ps(d[k], _mm256_fmadd_ps(cf[1 + D + k], _mm256_mul_ps(half, d[k]), cf[1 + k]), S);
#pragma GCC unroll 3
      for (int m = 0; m < NOFF; ++m)
        S = _mm256_fmadd_ps(cf[1 + 2 * D + m], _mm256_mul_ps(d[Q::off_a(m)], d[Q::off_b(m)]), S);
      // Masked-out lanes may hold garbage S (from far points): the weight is
      // an exact 0 there, but select rather than trust 0 * S.
      P = _mm256_add_ps(P, _mm256_and_ps(in, _mm256_mul_ps(w, S)));
      W = _mm256_add_ps(W, w);
      if constexpr (kGrad || kHess) {
        // grad S(d) = g + H d.
        __m256 gs[D];
#pragma GCC unroll 3
        for (int k = 0; k < D; ++k) gs[k] = _mm256_fmadd_ps(cf[1 + D + k], d[k], cf[1 + k]);
#pragma GCC unroll 3
        for (int m = 0; m < NOFF; ++m) {
          const __m256 h = cf[1 + 2 * D + m];
          gs[Q::off_a(m)] = _mm256_fmadd_ps(h, d[Q::off_b(m)], gs[Q::off_a(m)]);
          gs[Q::off_b(m)] = _mm256_fmadd_ps(h, d[Q::off_a(m)], gs[Q::off_b(m)]);
        }
#pragma GCC unroll 3
        for (int k = 0; k < D; ++k) G[k] = _mm256_add_ps(G[k], _mm256_and_ps(in, _mm256_mul_ps(w, gs[k])));
      }
      if constexpr (kHess) {
#pragma GCC unroll 6
        for (int k = 1 + D; k < NC; ++k) H[k] = _mm256_fmadd_ps(w, cf[k], H[k]);
      }
    }
  }
  s.W = hsum(W);
  s.P = hsum(P);
  s.count = count;
  if constexpr (kGrad || kHess)
    for (int k = 0; k < D; ++k) s.G[k] = hsum(G[k]);
  if constexpr (kHess) {
    for (int k = 0; k < D; ++k) s.H(k, k) = hsum(H[1 + D + k]);
    for (int m = 0; m < NOFF; ++m) {
      const float h = hsum(H[1 + 2 * D + m]);
      s.H(Q::off_a(m), Q::off_b(m)) = h;
      s.H(Q::off_b(m), Q::off_a(m)) = h;
    }
  }
}

}  // namespace
#endif

template <int D>
void LevelSet<D>::sums_value(const Vec<D>& x, DolbowSums<D>& s) const {
#if PBLS_AVX2_KERNELS
  if constexpr (D >= 2)
    if (use_avx2_fma())
      return compact_positions()
                 ? sums_avx2<D, false, false, true>(cloud_, grid_, fits_, params_.radius, qpos_, qstep_, x, s)
                 : sums_avx2<D, false, false, false>(cloud_, grid_, fits_, params_.radius, qpos_, qstep_, x, s);
#endif
  sums_scalar<kValue>(x, s);
}

template <int D>
void LevelSet<D>::sums_gradient(const Vec<D>& x, DolbowSums<D>& s) const {
#if PBLS_AVX2_KERNELS
  if constexpr (D >= 2)
    if (use_avx2_fma())
      return compact_positions()
                 ? sums_avx2<D, true, false, true>(cloud_, grid_, fits_, params_.radius, qpos_, qstep_, x, s)
                 : sums_avx2<D, true, false, false>(cloud_, grid_, fits_, params_.radius, qpos_, qstep_, x, s);
#endif
  sums_scalar<kValue | kGradient>(x, s);
}

template <int D>
void LevelSet<D>::sums_all(const Vec<D>& x, DolbowSums<D>& s) const {
#if PBLS_AVX2_KERNELS
  if constexpr (D >= 2)
    if (use_avx2_fma())
      return compact_positions()
                 ? sums_avx2<D, true, true, true>(cloud_, grid_, fits_, params_.radius, qpos_, qstep_, x, s)
                 : sums_avx2<D, true, true, false>(cloud_, grid_, fits_, params_.radius, qpos_, qstep_, x, s);
#endif
  sums_scalar<kValue | kGradient | kHessian>(x, s);
}

template class LevelSet<1>;
template class LevelSet<2>;
template class LevelSet<3>;

}  // namespace pbls
