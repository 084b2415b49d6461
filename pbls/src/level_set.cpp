#include "pbls/level_set.h"

#include "pbls/error.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <sstream>

#if defined(__AVX2__) && defined(__FMA__)
#include <immintrin.h>
#define PBLS_DOLBOW_AVX2 1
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
void LevelSet<D>::set_values(const std::vector<float>& values) {
  if (values.size() != cloud_.size()) throw Error("level set: set_values got the wrong number of values");
  for (size_t i = 0; i < values.size(); ++i)
    if (!std::isfinite(values[i]))
      throw Error("level set: point " + std::to_string(i) + ": non-finite value");
  cloud_.value = values;
  fit_all();
}

template <int D>
void LevelSet<D>::refit() {
  for (size_t i = 0; i < cloud_.size(); ++i)
    if (!std::isfinite(cloud_.value[i]))
      throw Error("level set: point " + std::to_string(i) + ": non-finite value");
  fit_all();
}

template <int D>
void LevelSet<D>::fit_all() {
  const size_t n = cloud_.size();
  for (auto& c : coef_) c.resize(n);
  kinds_.resize(n);
  std::vector<float> used_radius(n);
  std::vector<int> neighbors(n);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 512), [&](const tbb::blocked_range<size_t>& range) {
    Fitter<D> fitter(cloud_, grid_, params_.fit);
    for (size_t i = range.begin(); i != range.end(); ++i) {
      const FitResult<D> r = fitter.fit_point(uint32_t(i), point_radius(i));
      for (int k = 0; k < NC; ++k) coef_[size_t(k)][i] = r.q.c[k];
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
size_t LevelSet<D>::memory_bytes() const {
  size_t b = 0;
  for (int k = 0; k < D; ++k)
    b += cloud_.pos[k].capacity() * sizeof(float) + cloud_.velocity[k].capacity() * sizeof(float);
  b += cloud_.value.capacity() * sizeof(float) + cloud_.radius.capacity() * sizeof(float);
  for (const auto& c : coef_) b += c.capacity() * sizeof(float);
  b += kinds_.capacity() + perm_.capacity() * sizeof(uint32_t);
  b += (grid_.num_cells() + 1) * sizeof(uint32_t);
  return b;
}

// ------------------------------------------------------ Dolbow sums ----

// The plain loop: every dimension, any build flags.
template <int D>
template <unsigned Need>
void LevelSet<D>::sums_scalar(const Vec<D>& x, DolbowSums<D>& s) const {
  const bool per_point = cloud_.has_radius();
  const float R = params_.radius;
  const float R2 = R * R, invR = 1.0f / R;
  grid_.for_each_range(x, grid_.cell_size(), [&](uint32_t b, uint32_t e) {
    for (uint32_t i = b; i < e; ++i) {
      Vec<D> d;
      float r2 = 0.0f;
      for (int k = 0; k < D; ++k) {
        d[k] = x[k] - cloud_.pos[k][i];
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

#ifdef PBLS_DOLBOW_AVX2
namespace {

inline float hsum(__m256 v) {
  const __m128 lo = _mm256_castps256_ps128(v), hi = _mm256_extractf128_ps(v, 1);
  __m128 s = _mm_add_ps(lo, hi);
  s = _mm_add_ps(s, _mm_movehl_ps(s, s));
  s = _mm_add_ss(s, _mm_shuffle_ps(s, s, 1));
  return _mm_cvtss_f32(s);
}

// Lane masks for a block of n < 8 remaining points.
alignas(32) const int32_t kTail[16] = {-1, -1, -1, -1, -1, -1, -1, -1, 0, 0, 0, 0, 0, 0, 0, 0};
inline __m256i tail_mask(uint32_t n) {
  return _mm256_loadu_si256(reinterpret_cast<const __m256i*>(kTail + 8 - n));
}

// Dolbow sums in 3D, eight candidate points per step. Every candidate of a
// row range is evaluated; lanes outside the kernel support get weight 0.
// This branch-free form beats filtering first because the candidates of a
// row are contiguous and the fits are stored one array per coefficient.
// Quadratic layout (quadratic.h): a, g0..g2, H00, H11, H22, H01, H12, H02.
template <bool kGrad, bool kHess>
void sums3_avx2(const PointCloud<3>& cloud, const NeighborGrid<3>& grid,
                const std::array<std::vector<float>, 10>& coef, float R, const Vec3f& x, DolbowSums<3>& s) {
  const bool per_point = cloud.has_radius();
  const __m256 X = _mm256_set1_ps(x[0]), Y = _mm256_set1_ps(x[1]), Z = _mm256_set1_ps(x[2]);
  const __m256 R2 = _mm256_set1_ps(R * R), invR = _mm256_set1_ps(1.0f / R);
  const __m256 one = _mm256_set1_ps(1.0f), four = _mm256_set1_ps(4.0f), half = _mm256_set1_ps(0.5f);
  __m256 W = _mm256_setzero_ps(), P = W, Gx = W, Gy = W, Gz = W;
  __m256 Hxx = W, Hyy = W, Hzz = W, Hxy = W, Hyz = W, Hxz = W;
  int count = 0;
  const float *px = cloud.pos[0].data(), *py = cloud.pos[1].data(), *pz = cloud.pos[2].data();
  const float* rad = cloud.radius.data();
  const float* c[10];
  for (int k = 0; k < 10; ++k) c[k] = coef[size_t(k)].data();

  uint32_t rg[NeighborGrid<3>::kMaxRanges][2];
  const int nr = grid.ranges(x, grid.cell_size(), rg);
  for (int r = 0; r < nr; ++r) {
    const uint32_t e = rg[r][1];
    for (uint32_t i = rg[r][0]; i < e; i += 8) {
      const uint32_t n = e - i;
      const bool full = n >= 8;
      const __m256i lanes = full ? _mm256_set1_epi32(-1) : tail_mask(n);
      auto load = [&](const float* a) { return full ? _mm256_loadu_ps(a + i) : _mm256_maskload_ps(a + i, lanes); };
      const __m256 dx = _mm256_sub_ps(X, load(px));
      const __m256 dy = _mm256_sub_ps(Y, load(py));
      const __m256 dz = _mm256_sub_ps(Z, load(pz));
      const __m256 r2 = _mm256_fmadd_ps(dz, dz, _mm256_fmadd_ps(dy, dy, _mm256_mul_ps(dx, dx)));
      __m256 in, q;
      if (per_point) {
        // Masked-out lanes load radius 0 and fail r2 < 0.
        const __m256 ri = load(rad);
        in = _mm256_cmp_ps(r2, _mm256_mul_ps(ri, ri), _CMP_LT_OQ);
        in = _mm256_and_ps(in, _mm256_castsi256_ps(lanes));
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

      const __m256 c0 = load(c[0]), gx = load(c[1]), gy = load(c[2]), gz = load(c[3]);
      const __m256 hxx = load(c[4]), hyy = load(c[5]), hzz = load(c[6]);
      const __m256 hxy = load(c[7]), hyz = load(c[8]), hxz = load(c[9]);
      // S(d) = a + d.(g + 1/2 H d), with the off-diagonal terms split so
      // each appears once: dx (gx + hxx dx/2 + hxy dy + hxz dz)
      //                  + dy (gy + hyy dy/2 + hyz dz) + dz (gz + hzz dz/2).
      const __m256 hdx = _mm256_mul_ps(half, dx), hdy = _mm256_mul_ps(half, dy), hdz = _mm256_mul_ps(half, dz);
      const __m256 tx = _mm256_fmadd_ps(hxz, dz, _mm256_fmadd_ps(hxy, dy, _mm256_fmadd_ps(hxx, hdx, gx)));
      const __m256 ty = _mm256_fmadd_ps(hyz, dz, _mm256_fmadd_ps(hyy, hdy, gy));
      const __m256 tz = _mm256_fmadd_ps(hzz, hdz, gz);
      const __m256 S = _mm256_fmadd_ps(dz, tz, _mm256_fmadd_ps(dy, ty, _mm256_fmadd_ps(dx, tx, c0)));
      // Masked-out lanes may hold garbage S (even inf from far points): the
      // weight is an exact 0 there, but 0 * inf = NaN, so select, not multiply.
      P = _mm256_add_ps(P, _mm256_and_ps(in, _mm256_mul_ps(w, S)));
      W = _mm256_add_ps(W, w);
      if constexpr (kGrad || kHess) {
        // grad S(d) = g + H d.
        const __m256 sx = _mm256_fmadd_ps(hxz, dz, _mm256_fmadd_ps(hxy, dy, _mm256_fmadd_ps(hxx, dx, gx)));
        const __m256 sy = _mm256_fmadd_ps(hyz, dz, _mm256_fmadd_ps(hyy, dy, _mm256_fmadd_ps(hxy, dx, gy)));
        const __m256 sz = _mm256_fmadd_ps(hzz, dz, _mm256_fmadd_ps(hyz, dy, _mm256_fmadd_ps(hxz, dx, gz)));
        Gx = _mm256_add_ps(Gx, _mm256_and_ps(in, _mm256_mul_ps(w, sx)));
        Gy = _mm256_add_ps(Gy, _mm256_and_ps(in, _mm256_mul_ps(w, sy)));
        Gz = _mm256_add_ps(Gz, _mm256_and_ps(in, _mm256_mul_ps(w, sz)));
      }
      if constexpr (kHess) {
        Hxx = _mm256_fmadd_ps(w, hxx, Hxx);
        Hyy = _mm256_fmadd_ps(w, hyy, Hyy);
        Hzz = _mm256_fmadd_ps(w, hzz, Hzz);
        Hxy = _mm256_fmadd_ps(w, hxy, Hxy);
        Hyz = _mm256_fmadd_ps(w, hyz, Hyz);
        Hxz = _mm256_fmadd_ps(w, hxz, Hxz);
      }
    }
  }
  s.W = hsum(W);
  s.P = hsum(P);
  s.count = count;
  if constexpr (kGrad || kHess) s.G = Vec3f(hsum(Gx), hsum(Gy), hsum(Gz));
  if constexpr (kHess) {
    s.H(0, 0) = hsum(Hxx);
    s.H(1, 1) = hsum(Hyy);
    s.H(2, 2) = hsum(Hzz);
    s.H(0, 1) = s.H(1, 0) = hsum(Hxy);
    s.H(1, 2) = s.H(2, 1) = hsum(Hyz);
    s.H(0, 2) = s.H(2, 0) = hsum(Hxz);
  }
}

}  // namespace
#endif

template <int D>
void LevelSet<D>::sums_value(const Vec<D>& x, DolbowSums<D>& s) const {
#ifdef PBLS_DOLBOW_AVX2
  if constexpr (D == 3) return sums3_avx2<false, false>(cloud_, grid_, coef_, params_.radius, x, s);
#endif
  sums_scalar<kValue>(x, s);
}

template <int D>
void LevelSet<D>::sums_gradient(const Vec<D>& x, DolbowSums<D>& s) const {
#ifdef PBLS_DOLBOW_AVX2
  if constexpr (D == 3) return sums3_avx2<true, false>(cloud_, grid_, coef_, params_.radius, x, s);
#endif
  sums_scalar<kValue | kGradient>(x, s);
}

template <int D>
void LevelSet<D>::sums_all(const Vec<D>& x, DolbowSums<D>& s) const {
#ifdef PBLS_DOLBOW_AVX2
  if constexpr (D == 3) return sums3_avx2<true, true>(cloud_, grid_, coef_, params_.radius, x, s);
#endif
  sums_scalar<kValue | kGradient | kHessian>(x, s);
}

template class LevelSet<1>;
template class LevelSet<2>;
template class LevelSet<3>;

}  // namespace pbls
