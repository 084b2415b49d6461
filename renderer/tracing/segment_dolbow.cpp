#include "segment_dolbow.h"

#include "pbls/core/simd.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#if PBLS_AVX2_KERNELS
#include <immintrin.h>
#endif

namespace pbls::render {

namespace {

constexpr float kUndefined = std::numeric_limits<float>::infinity();

#if PBLS_AVX2_KERNELS
PBLS_TARGET_AVX2_FMA __attribute__((always_inline)) inline float hsum(__m256 v) {
  __m128 s = _mm_add_ps(_mm256_castps256_ps128(v), _mm256_extractf128_ps(v, 1));
  s = _mm_add_ps(s, _mm_movehl_ps(s, s));
  return _mm_cvtss_f32(_mm_add_ss(s, _mm_shuffle_ps(s, s, 1)));
}
// Lane masks for a block of n < 8 remaining points.
alignas(32) const int32_t kTail[16] = {-1, -1, -1, -1, -1, -1, -1, -1, 0, 0, 0, 0, 0, 0, 0, 0};

// Appends to index the points i in [begin, end) whose squared distance to
// the segment a + t ab, t in [0, 1], is below their r2 (the shared R2, or
// their own radius squared times r2_scale when rad is not null).
PBLS_TARGET_AVX2_FMA void gather_row_avx2(const float* px, const float* py, const float* pz, const float* rad,
                                          const Vec3f& a, const Vec3f& ab, float inv_l2, float R2, float r2_scale,
                                          uint32_t begin, uint32_t end, std::vector<uint32_t>& index) {
  const __m256 ax = _mm256_set1_ps(a.x()), ay = _mm256_set1_ps(a.y()), az = _mm256_set1_ps(a.z());
  const __m256 bx = _mm256_set1_ps(ab.x()), by = _mm256_set1_ps(ab.y()), bz = _mm256_set1_ps(ab.z());
  const __m256 il2 = _mm256_set1_ps(inv_l2), zero = _mm256_setzero_ps(), one = _mm256_set1_ps(1.0f);
  const __m256 vR2 = _mm256_set1_ps(R2);
  for (uint32_t i = begin; i < end; i += 8) {
    const uint32_t left = end - i;
    const __m256i lanes = left >= 8 ? _mm256_set1_epi32(-1)
                                    : _mm256_loadu_si256(reinterpret_cast<const __m256i*>(kTail + 8 - left));
    const __m256 dx = _mm256_sub_ps(_mm256_maskload_ps(px + i, lanes), ax);
    const __m256 dy = _mm256_sub_ps(_mm256_maskload_ps(py + i, lanes), ay);
    const __m256 dz = _mm256_sub_ps(_mm256_maskload_ps(pz + i, lanes), az);
    __m256 t = _mm256_mul_ps(_mm256_fmadd_ps(dz, bz, _mm256_fmadd_ps(dy, by, _mm256_mul_ps(dx, bx))), il2);
    t = _mm256_min_ps(_mm256_max_ps(t, zero), one);
    const __m256 ex = _mm256_fnmadd_ps(t, bx, dx), ey = _mm256_fnmadd_ps(t, by, dy), ez = _mm256_fnmadd_ps(t, bz, dz);
    const __m256 d2 = _mm256_fmadd_ps(ez, ez, _mm256_fmadd_ps(ey, ey, _mm256_mul_ps(ex, ex)));
    __m256 r2 = vR2;
    if (rad) {
      const __m256 r = _mm256_maskload_ps(rad + i, lanes);
      r2 = _mm256_mul_ps(_mm256_mul_ps(r, r), _mm256_set1_ps(r2_scale));
    }
    unsigned m = unsigned(
        _mm256_movemask_ps(_mm256_and_ps(_mm256_cmp_ps(d2, r2, _CMP_LT_OQ), _mm256_castsi256_ps(lanes))));
    while (m) {
      index.push_back(i + unsigned(__builtin_ctz(m)));
      m &= m - 1;
    }
  }
}

// For compress_avx2 and face_value_avx2: kCompress.idx[m] lists the set bits of m in
// increasing order (then zeros), and kRotate[c][L] = (L - c) mod 8.
struct CompressTable {
  alignas(32) int32_t idx[256][8];
  constexpr CompressTable() : idx{} {
    for (int m = 0; m < 256; ++m) {
      int k = 0;
      for (int b = 0; b < 8; ++b)
        if (m & (1 << b)) idx[m][k++] = b;
    }
  }
};
constexpr CompressTable kCompress;
alignas(32) constexpr int32_t kRotate[8][8] = {
    {0, 1, 2, 3, 4, 5, 6, 7}, {7, 0, 1, 2, 3, 4, 5, 6}, {6, 7, 0, 1, 2, 3, 4, 5}, {5, 6, 7, 0, 1, 2, 3, 4},
    {4, 5, 6, 7, 0, 1, 2, 3}, {3, 4, 5, 6, 7, 0, 1, 2}, {2, 3, 4, 5, 6, 7, 0, 1}, {1, 2, 3, 4, 5, 6, 7, 0}};

// Copies the points j of block `b` with |x_j - [a, a + ab]|^2 < r_j^2
// (1 + 2e-6), the row filter's test, into the columns of `out` from entry
// 0 on, in the block's order, and returns their number. out's columns must
// hold b's padded size plus 8 entries: each group's points are compressed
// to the low lanes (kCompress) and stored whole, the next store
// overwriting the lanes past them.
PBLS_TARGET_AVX2_FMA uint32_t compress_avx2(const SegmentDolbow::Block& b, const Vec3f& a, const Vec3f& ab,
                                            float inv_l2, SegmentDolbow::Block& out) {
  const __m256 ax = _mm256_set1_ps(a.x()), ay = _mm256_set1_ps(a.y()), az = _mm256_set1_ps(a.z());
  const __m256 bx = _mm256_set1_ps(ab.x()), by = _mm256_set1_ps(ab.y()), bz = _mm256_set1_ps(ab.z());
  const __m256 il2 = _mm256_set1_ps(inv_l2), zero = _mm256_setzero_ps(), one = _mm256_set1_ps(1.0f);
  const __m256 scale = _mm256_set1_ps(1.0f + 2e-6f);
  const float* src[15] = {b.x.data(), b.y.data(), b.z.data(), b.r2.data(), b.inv_r.data()};
  float* dst[15] = {out.x.data(), out.y.data(), out.z.data(), out.r2.data(), out.inv_r.data()};
  for (int k = 0; k < 10; ++k) {
    src[5 + k] = b.c[k].data();
    dst[5 + k] = out.c[k].data();
  }
  uint32_t n = 0;
  const uint32_t end = uint32_t(b.n);
  // Blocks are padded to a multiple of 8 with r^2 = 0, which never passes.
  for (uint32_t i = 0; i < end; i += 8) {
    const __m256 px = _mm256_loadu_ps(src[0] + i), py = _mm256_loadu_ps(src[1] + i), pz = _mm256_loadu_ps(src[2] + i);
    const __m256 dx = _mm256_sub_ps(px, ax), dy = _mm256_sub_ps(py, ay), dz = _mm256_sub_ps(pz, az);
    __m256 t = _mm256_mul_ps(_mm256_fmadd_ps(dz, bz, _mm256_fmadd_ps(dy, by, _mm256_mul_ps(dx, bx))), il2);
    t = _mm256_min_ps(_mm256_max_ps(t, zero), one);
    const __m256 ex = _mm256_fnmadd_ps(t, bx, dx), ey = _mm256_fnmadd_ps(t, by, dy), ez = _mm256_fnmadd_ps(t, bz, dz);
    const __m256 d2 = _mm256_fmadd_ps(ez, ez, _mm256_fmadd_ps(ey, ey, _mm256_mul_ps(ex, ex)));
    const __m256 r2 = _mm256_loadu_ps(src[3] + i);
    const unsigned m = unsigned(_mm256_movemask_ps(_mm256_cmp_ps(d2, _mm256_mul_ps(r2, scale), _CMP_LT_OQ)));
    if (m == 0) continue;
    const __m256i pick = _mm256_load_si256(reinterpret_cast<const __m256i*>(kCompress.idx[m]));
    _mm256_storeu_ps(dst[0] + n, _mm256_permutevar8x32_ps(px, pick));
    _mm256_storeu_ps(dst[1] + n, _mm256_permutevar8x32_ps(py, pick));
    _mm256_storeu_ps(dst[2] + n, _mm256_permutevar8x32_ps(pz, pick));
    _mm256_storeu_ps(dst[3] + n, _mm256_permutevar8x32_ps(r2, pick));
    for (int k = 4; k < 15; ++k)
      _mm256_storeu_ps(dst[k] + n, _mm256_permutevar8x32_ps(_mm256_loadu_ps(src[k] + i), pick));
    n += unsigned(__builtin_popcount(m));
  }
  return n;
}

// value_avx2's sums over every group of 8 of a block (a brick's, or a run's
// compacted points, SegmentDolbow::gather_block), in place.
PBLS_TARGET_AVX2_FMA float value_groups_avx2(const Vec3f& x, const SegmentDolbow::Block& b) {
  const __m256 vx = _mm256_set1_ps(x.x()), vy = _mm256_set1_ps(x.y()), vz = _mm256_set1_ps(x.z());
  const __m256 one = _mm256_set1_ps(1.0f), four = _mm256_set1_ps(4.0f);
  __m256 P = _mm256_setzero_ps(), W = _mm256_setzero_ps();
  const float* px = b.x.data();
  const float* py = b.y.data();
  const float* pz = b.z.data();
  const float* pr2 = b.r2.data();
  const float* pinv_r = b.inv_r.data();
  const float* c[10];
  for (int k = 0; k < 10; ++k) c[k] = b.c[k].data();
  const uint32_t end = uint32_t(b.n);
  for (uint32_t i = 0; i < end; i += 8) {
    const __m256 dx = _mm256_sub_ps(vx, _mm256_loadu_ps(px + i));
    const __m256 dy = _mm256_sub_ps(vy, _mm256_loadu_ps(py + i));
    const __m256 dz = _mm256_sub_ps(vz, _mm256_loadu_ps(pz + i));
    const __m256 r2 = _mm256_fmadd_ps(dz, dz, _mm256_fmadd_ps(dy, dy, _mm256_mul_ps(dx, dx)));
    const __m256 in = _mm256_cmp_ps(r2, _mm256_loadu_ps(pr2 + i), _CMP_LT_OQ);
    // A group may have no point reaching this sample; it would add exact
    // zeros (P and W never hold -0), so skipping it leaves the bits alone.
    if (_mm256_movemask_ps(in) == 0) continue;
    const __m256 q = _mm256_mul_ps(_mm256_sqrt_ps(r2), _mm256_loadu_ps(pinv_r + i));
    const __m256 a = _mm256_sub_ps(one, q);
    const __m256 a2 = _mm256_mul_ps(a, a);
    const __m256 w = _mm256_and_ps(in, _mm256_mul_ps(_mm256_mul_ps(a2, a2), _mm256_fmadd_ps(four, q, one)));
    __m256 S = _mm256_fmadd_ps(dx, _mm256_fmadd_ps(_mm256_loadu_ps(c[4] + i), dx, _mm256_loadu_ps(c[1] + i)),
                               _mm256_loadu_ps(c[0] + i));
    S = _mm256_fmadd_ps(dy, _mm256_fmadd_ps(_mm256_loadu_ps(c[5] + i), dy, _mm256_loadu_ps(c[2] + i)), S);
    S = _mm256_fmadd_ps(dz, _mm256_fmadd_ps(_mm256_loadu_ps(c[6] + i), dz, _mm256_loadu_ps(c[3] + i)), S);
    S = _mm256_fmadd_ps(_mm256_loadu_ps(c[7] + i), _mm256_mul_ps(dx, dy), S);
    S = _mm256_fmadd_ps(_mm256_loadu_ps(c[8] + i), _mm256_mul_ps(dy, dz), S);
    S = _mm256_fmadd_ps(_mm256_loadu_ps(c[9] + i), _mm256_mul_ps(dx, dz), S);
    P = _mm256_add_ps(P, _mm256_and_ps(in, _mm256_mul_ps(w, S)));
    W = _mm256_add_ps(W, w);
  }
  const float sw = hsum(W), sp = hsum(P);
  return sw > 0.0f ? sp / sw : kUndefined;
}

// Adds the terms w, p of the lanes set in m (the terms with weight of one
// group of 8) to the sums W, P so that the r-th term with weight, r counted
// over the whole sum in index order (`count` so far), goes to lane r mod 8:
// the group's terms are compressed to the low lanes (kCompress) and rotated
// by the count (kRotate). Each lane then adds its terms in index order, and
// how the terms fell into groups does not matter. face_value_avx2 and
// core_value_avx2 both add through here, which is what makes their bits
// equal.
PBLS_TARGET_AVX2_FMA __attribute__((always_inline)) inline void add_in_order(unsigned m, __m256 w, __m256 p,
                                                                              __m256& W, __m256& P,
                                                                              unsigned& count) {
  const int k = __builtin_popcount(m);
  const __m256i rot = _mm256_load_si256(reinterpret_cast<const __m256i*>(kRotate[count & 7]));
  const __m256i pick =
      _mm256_permutevar8x32_epi32(_mm256_load_si256(reinterpret_cast<const __m256i*>(kCompress.idx[m])), rot);
  const __m256 take = _mm256_castsi256_ps(_mm256_cmpgt_epi32(_mm256_set1_epi32(k), rot));
  W = _mm256_add_ps(W, _mm256_and_ps(take, _mm256_permutevar8x32_ps(w, pick)));
  P = _mm256_add_ps(P, _mm256_and_ps(take, _mm256_permutevar8x32_ps(p, pick)));
  count += unsigned(k);
}

// SegmentDolbow::face_value: the terms of value_groups_avx2 over every
// group of the block (or the selected ones), summed so that the result
// depends only on the sequence of terms with weight, in the block's order,
// and not on how they fall into groups of 8, which differs between two
// blocks: term r is added to lane r mod 8, and the lanes are summed in a
// fixed order at the end.
// `groups` (first entries, increasing), or every group when null: a group
// left out holds no point with weight at x, and a point without weight adds
// nothing to the lane-by-lane sums, so both give the same bits.
PBLS_TARGET_AVX2_FMA float face_value_avx2(const Vec3f& x, const SegmentDolbow::Block& b, const uint32_t* groups,
                                           size_t ngroups) {
  const __m256 vx = _mm256_set1_ps(x.x()), vy = _mm256_set1_ps(x.y()), vz = _mm256_set1_ps(x.z());
  const __m256 one = _mm256_set1_ps(1.0f), four = _mm256_set1_ps(4.0f);
  __m256 W = _mm256_setzero_ps(), P = W;
  unsigned count = 0;  // terms with weight so far
  const size_t ng = groups ? ngroups : (b.n + 7) / 8;
  for (size_t gi = 0; gi < ng; ++gi) {
    const uint32_t i = groups ? groups[gi] : uint32_t(8 * gi);
    const __m256 dx = _mm256_sub_ps(vx, _mm256_loadu_ps(b.x.data() + i));
    const __m256 dy = _mm256_sub_ps(vy, _mm256_loadu_ps(b.y.data() + i));
    const __m256 dz = _mm256_sub_ps(vz, _mm256_loadu_ps(b.z.data() + i));
    const __m256 r2 = _mm256_fmadd_ps(dz, dz, _mm256_fmadd_ps(dy, dy, _mm256_mul_ps(dx, dx)));
    const __m256 in = _mm256_cmp_ps(r2, _mm256_loadu_ps(b.r2.data() + i), _CMP_LT_OQ);
    unsigned m = unsigned(_mm256_movemask_ps(in));
    if (m == 0) continue;
    const __m256 q = _mm256_mul_ps(_mm256_sqrt_ps(r2), _mm256_loadu_ps(b.inv_r.data() + i));
    const __m256 a = _mm256_sub_ps(one, q);
    const __m256 a2 = _mm256_mul_ps(a, a);
    const __m256 w = _mm256_mul_ps(_mm256_mul_ps(a2, a2), _mm256_fmadd_ps(four, q, one));
    __m256 S = _mm256_fmadd_ps(dx, _mm256_fmadd_ps(_mm256_loadu_ps(b.c[4].data() + i), dx, _mm256_loadu_ps(b.c[1].data() + i)),
                               _mm256_loadu_ps(b.c[0].data() + i));
    S = _mm256_fmadd_ps(dy, _mm256_fmadd_ps(_mm256_loadu_ps(b.c[5].data() + i), dy, _mm256_loadu_ps(b.c[2].data() + i)), S);
    S = _mm256_fmadd_ps(dz, _mm256_fmadd_ps(_mm256_loadu_ps(b.c[6].data() + i), dz, _mm256_loadu_ps(b.c[3].data() + i)), S);
    S = _mm256_fmadd_ps(_mm256_loadu_ps(b.c[7].data() + i), _mm256_mul_ps(dx, dy), S);
    S = _mm256_fmadd_ps(_mm256_loadu_ps(b.c[8].data() + i), _mm256_mul_ps(dy, dz), S);
    S = _mm256_fmadd_ps(_mm256_loadu_ps(b.c[9].data() + i), _mm256_mul_ps(dx, dz), S);
    add_in_order(m, w, _mm256_mul_ps(w, S), W, P, count);
  }
  const float sw = hsum(W), sp = hsum(P);
  return sw > 0.0f ? sp / sw : kUndefined;
}

// SegmentDolbow::core_value: face_value_avx2's sum read straight from the
// level set's grid, columns and compact fits. The grid's 3^3 cells around x
// hold every point with weight at x and come as ranges in increasing index
// order, so the terms with weight form the same sequence as in any block
// whose box holds x; each term is formed by the block's very operations
// (positions as stored; r^2 = r r and 1 / r; the fits decoded as
// build_block decodes them, the Hessian's diagonal halved after decoding),
// so the sum has the block's bits.
PBLS_TARGET_AVX2_FMA float core_value_avx2(const LevelSet<3>& ls, const Vec3f& x) {
  const NeighborGrid<3>& grid = ls.grid();
  uint32_t rg[NeighborGrid<3>::kMaxRanges][2];
  const int nr = grid.ranges(x, grid.cell_size(), rg);
  const PointCloud<3>& pc = ls.points();
  const bool per_point = pc.has_radius();
  const FitStorage<3>& f = ls.fits();
  const float R = ls.radius();
  const __m256 vx = _mm256_set1_ps(x.x()), vy = _mm256_set1_ps(x.y()), vz = _mm256_set1_ps(x.z());
  const __m256 one = _mm256_set1_ps(1.0f), four = _mm256_set1_ps(4.0f), half = _mm256_set1_ps(0.5f);
  const __m256 vR2 = _mm256_set1_ps(R * R), vinvR = _mm256_set1_ps(1.0f / R);
  const float* px = pc.pos[0].data();
  const float* py = pc.pos[1].data();
  const float* pz = pc.pos[2].data();
  const float* rad = pc.radius.data();
  __m256 W = _mm256_setzero_ps(), P = W;
  unsigned count = 0;
  for (int r = 0; r < nr; ++r) {
    const uint32_t e = rg[r][1];
    for (uint32_t i = rg[r][0]; i < e; i += 8) {
      const uint32_t left = e - i;
      const __m256i lanes = left >= 8 ? _mm256_set1_epi32(-1)
                                      : _mm256_loadu_si256(reinterpret_cast<const __m256i*>(kTail + 8 - left));
      const __m256 dx = _mm256_sub_ps(vx, _mm256_maskload_ps(px + i, lanes));
      const __m256 dy = _mm256_sub_ps(vy, _mm256_maskload_ps(py + i, lanes));
      const __m256 dz = _mm256_sub_ps(vz, _mm256_maskload_ps(pz + i, lanes));
      const __m256 r2 = _mm256_fmadd_ps(dz, dz, _mm256_fmadd_ps(dy, dy, _mm256_mul_ps(dx, dx)));
      __m256 rj2 = vR2, inv_r = vinvR;
      if (per_point) {
        const __m256 rj = _mm256_maskload_ps(rad + i, lanes);
        rj2 = _mm256_mul_ps(rj, rj);
        inv_r = _mm256_div_ps(one, rj);
      }
      const __m256 in = _mm256_and_ps(_mm256_cmp_ps(r2, rj2, _CMP_LT_OQ), _mm256_castsi256_ps(lanes));
      const unsigned m = unsigned(_mm256_movemask_ps(in));
      if (m == 0) continue;
      const __m256 q = _mm256_mul_ps(_mm256_sqrt_ps(r2), inv_r);
      const __m256 a = _mm256_sub_ps(one, q);
      const __m256 a2 = _mm256_mul_ps(a, a);
      const __m256 w = _mm256_mul_ps(_mm256_mul_ps(a2, a2), _mm256_fmadd_ps(four, q, one));
      // The fit columns carry FitStorage::kPad entries past the last point,
      // so whole loads are safe at a tail (its lanes are not picked).
      const __m256 sg = fit_lanes::scale8(f.eg.data(), i), sh = fit_lanes::scale8(f.eh.data(), i);
      const __m256 c0 = _mm256_loadu_ps(f.a.data() + i);
      const __m256 c1 = fit_lanes::decode8(f.m[0].data(), i, sg), c2 = fit_lanes::decode8(f.m[1].data(), i, sg),
                   c3 = fit_lanes::decode8(f.m[2].data(), i, sg);
      const __m256 c4 = _mm256_mul_ps(half, fit_lanes::decode8(f.m[3].data(), i, sh)),
                   c5 = _mm256_mul_ps(half, fit_lanes::decode8(f.m[4].data(), i, sh)),
                   c6 = _mm256_mul_ps(half, fit_lanes::decode8(f.m[5].data(), i, sh));
      const __m256 c7 = fit_lanes::decode8(f.m[6].data(), i, sh), c8 = fit_lanes::decode8(f.m[7].data(), i, sh),
                   c9 = fit_lanes::decode8(f.m[8].data(), i, sh);
      __m256 S = _mm256_fmadd_ps(dx, _mm256_fmadd_ps(c4, dx, c1), c0);
      S = _mm256_fmadd_ps(dy, _mm256_fmadd_ps(c5, dy, c2), S);
      S = _mm256_fmadd_ps(dz, _mm256_fmadd_ps(c6, dz, c3), S);
      S = _mm256_fmadd_ps(c7, _mm256_mul_ps(dx, dy), S);
      S = _mm256_fmadd_ps(c8, _mm256_mul_ps(dy, dz), S);
      S = _mm256_fmadd_ps(c9, _mm256_mul_ps(dx, dz), S);
      add_in_order(m, w, _mm256_mul_ps(w, S), W, P, count);
    }
  }
  const float sw = hsum(W), sp = hsum(P);
  return sw > 0.0f ? sp / sw : kUndefined;
}

// SegmentDolbow::gradient: sum_j w_j (g_j + H_j d_j), d_j = x - x_j.
// Over `groups` or, when null, every group of the block (as face_value_avx2).
PBLS_TARGET_AVX2_FMA bool gradient_avx2(const Vec3f& x, const SegmentDolbow::Block& b, const uint32_t* groups,
                                        size_t ngroups, Vec3f* g) {
  const __m256 vx = _mm256_set1_ps(x.x()), vy = _mm256_set1_ps(x.y()), vz = _mm256_set1_ps(x.z());
  const __m256 one = _mm256_set1_ps(1.0f), four = _mm256_set1_ps(4.0f);
  __m256 W = _mm256_setzero_ps(), G0 = W, G1 = W, G2 = W;
  const size_t count = groups ? ngroups : (b.n + 7) / 8;
  for (size_t gi = 0; gi < count; ++gi) {
    const uint32_t i = groups ? groups[gi] : uint32_t(8 * gi);
    const __m256 dx = _mm256_sub_ps(vx, _mm256_loadu_ps(b.x.data() + i));
    const __m256 dy = _mm256_sub_ps(vy, _mm256_loadu_ps(b.y.data() + i));
    const __m256 dz = _mm256_sub_ps(vz, _mm256_loadu_ps(b.z.data() + i));
    const __m256 r2 = _mm256_fmadd_ps(dz, dz, _mm256_fmadd_ps(dy, dy, _mm256_mul_ps(dx, dx)));
    const __m256 in = _mm256_cmp_ps(r2, _mm256_loadu_ps(b.r2.data() + i), _CMP_LT_OQ);
    if (_mm256_movemask_ps(in) == 0) continue;
    const __m256 q = _mm256_mul_ps(_mm256_sqrt_ps(r2), _mm256_loadu_ps(b.inv_r.data() + i));
    const __m256 a = _mm256_sub_ps(one, q);
    const __m256 a2 = _mm256_mul_ps(a, a);
    const __m256 w = _mm256_and_ps(in, _mm256_mul_ps(_mm256_mul_ps(a2, a2), _mm256_fmadd_ps(four, q, one)));
    // The block holds H_kk / 2; doubling is exact.
    const __m256 h0 = _mm256_loadu_ps(b.c[4].data() + i), h1 = _mm256_loadu_ps(b.c[5].data() + i),
                 h2 = _mm256_loadu_ps(b.c[6].data() + i);
    const __m256 h01 = _mm256_loadu_ps(b.c[7].data() + i), h12 = _mm256_loadu_ps(b.c[8].data() + i),
                 h02 = _mm256_loadu_ps(b.c[9].data() + i);
    __m256 g0 = _mm256_fmadd_ps(_mm256_add_ps(h0, h0), dx, _mm256_loadu_ps(b.c[1].data() + i));
    __m256 g1 = _mm256_fmadd_ps(_mm256_add_ps(h1, h1), dy, _mm256_loadu_ps(b.c[2].data() + i));
    __m256 g2 = _mm256_fmadd_ps(_mm256_add_ps(h2, h2), dz, _mm256_loadu_ps(b.c[3].data() + i));
    g0 = _mm256_fmadd_ps(h01, dy, _mm256_fmadd_ps(h02, dz, g0));
    g1 = _mm256_fmadd_ps(h01, dx, _mm256_fmadd_ps(h12, dz, g1));
    g2 = _mm256_fmadd_ps(h12, dy, _mm256_fmadd_ps(h02, dx, g2));
    // Lanes outside the support: w is an exact 0, but select rather than
    // trust 0 * g (far padding entries are zeros, real far points finite).
    G0 = _mm256_add_ps(G0, _mm256_and_ps(in, _mm256_mul_ps(w, g0)));
    G1 = _mm256_add_ps(G1, _mm256_and_ps(in, _mm256_mul_ps(w, g1)));
    G2 = _mm256_add_ps(G2, _mm256_and_ps(in, _mm256_mul_ps(w, g2)));
    W = _mm256_add_ps(W, w);
  }
  if (!(hsum(W) > 0.0f)) return false;
  *g = Vec3f(hsum(G0), hsum(G1), hsum(G2));
  return true;
}

// The sums of SegmentDolbow::value over n (a multiple of 8) gathered points.
PBLS_TARGET_AVX2_FMA float value_avx2(const Vec3f& x, size_t n, const float* px, const float* py, const float* pz,
                                      const float* pr2, const float* pinv_r, const std::vector<float>* c) {
  const __m256 vx = _mm256_set1_ps(x.x()), vy = _mm256_set1_ps(x.y()), vz = _mm256_set1_ps(x.z());
  const __m256 one = _mm256_set1_ps(1.0f), four = _mm256_set1_ps(4.0f);
  __m256 P = _mm256_setzero_ps(), W = _mm256_setzero_ps();
  for (size_t i = 0; i < n; i += 8) {
    const __m256 dx = _mm256_sub_ps(vx, _mm256_loadu_ps(px + i));
    const __m256 dy = _mm256_sub_ps(vy, _mm256_loadu_ps(py + i));
    const __m256 dz = _mm256_sub_ps(vz, _mm256_loadu_ps(pz + i));
    const __m256 r2 = _mm256_fmadd_ps(dz, dz, _mm256_fmadd_ps(dy, dy, _mm256_mul_ps(dx, dx)));
    const __m256 in = _mm256_cmp_ps(r2, _mm256_loadu_ps(pr2 + i), _CMP_LT_OQ);
    // Wendland C2, eq. 2.2: (1 - q)^4 (4 q + 1), q = |d| / r.
    const __m256 q = _mm256_mul_ps(_mm256_sqrt_ps(r2), _mm256_loadu_ps(pinv_r + i));
    const __m256 a = _mm256_sub_ps(one, q);
    const __m256 a2 = _mm256_mul_ps(a, a);
    const __m256 w = _mm256_and_ps(in, _mm256_mul_ps(_mm256_mul_ps(a2, a2), _mm256_fmadd_ps(four, q, one)));
    // S(d) = a + sum_k d_k (g_k + H_kk / 2 d_k) + H01 dx dy + H12 dy dz + H02 dx dz.
    __m256 S = _mm256_fmadd_ps(dx, _mm256_fmadd_ps(_mm256_loadu_ps(c[4].data() + i), dx, _mm256_loadu_ps(c[1].data() + i)),
                               _mm256_loadu_ps(c[0].data() + i));
    S = _mm256_fmadd_ps(dy, _mm256_fmadd_ps(_mm256_loadu_ps(c[5].data() + i), dy, _mm256_loadu_ps(c[2].data() + i)), S);
    S = _mm256_fmadd_ps(dz, _mm256_fmadd_ps(_mm256_loadu_ps(c[6].data() + i), dz, _mm256_loadu_ps(c[3].data() + i)), S);
    S = _mm256_fmadd_ps(_mm256_loadu_ps(c[7].data() + i), _mm256_mul_ps(dx, dy), S);
    S = _mm256_fmadd_ps(_mm256_loadu_ps(c[8].data() + i), _mm256_mul_ps(dy, dz), S);
    S = _mm256_fmadd_ps(_mm256_loadu_ps(c[9].data() + i), _mm256_mul_ps(dx, dz), S);
    P = _mm256_add_ps(P, _mm256_and_ps(in, _mm256_mul_ps(w, S)));
    W = _mm256_add_ps(W, w);
  }
  const float sw = hsum(W), sp = hsum(P);
  return sw > 0.0f ? sp / sw : kUndefined;
}
#endif

}  // namespace

SegmentDolbow::Records SegmentDolbow::pack(const LevelSet<3>& ls) {
  Records rec;
  const size_t n = ls.size();
  rec.data.assign((n + 1) * kRecord, 0.0f);
  const auto addr = reinterpret_cast<uintptr_t>(rec.data.data());
  rec.offset = ((64 - addr % 64) % 64) / sizeof(float);
  float* out = rec.data.data() + rec.offset;
  const PointCloud<3>& pc = ls.points();
  const bool per_point = pc.has_radius();
  LevelSet<3>::PositionCursor at(ls);
  for (size_t i = 0; i < n; ++i) {
    float* r = out + i * kRecord;
    const Vec3f p = at(uint32_t(i));
    r[0] = p[0];
    r[1] = p[1];
    r[2] = p[2];
    // The same expressions as the copy in gather(), so the same bits.
    const float rad = per_point ? pc.radius[i] : ls.radius();
    r[3] = rad * rad;
    r[4] = 1.0f / rad;
    for (int k = 0; k < 10; ++k) r[5 + k] = (k >= 4 && k < 7 ? 0.5f : 1.0f) * ls.coefficient(k, i);
  }
  return rec;
}

void SegmentDolbow::gather(const LevelSet<3>& ls, const Vec3f& a, const Vec3f& b, const Records* records) {
  block_ = nullptr;
  index_.clear();
  n_ = 0;
  const NeighborGrid<3>& grid = ls.grid();
  const PointCloud<3>& pc = ls.points();
  const bool per_point = pc.has_radius();
  // The grid's cell is the largest support radius; widened like the grid's
  // own queries so that rounding never drops a point.
  const float reach = grid.cell_size() * (1.0f + 1e-6f);
  const auto& dims = grid.dims();
  int lo[3], hi[3];
  for (int k = 0; k < 3; ++k) {
    const float fa = std::floor((std::min(a[k], b[k]) - reach - grid.origin()[k]) / grid.cell_size());
    const float fb = std::floor((std::max(a[k], b[k]) + reach - grid.origin()[k]) / grid.cell_size());
    if (!(fb >= 0.0f) || !(fa <= float(dims[k] - 1))) return;  // also NaN
    lo[k] = fa < 0.0f ? 0 : int(fa);
    hi[k] = fb > float(dims[k] - 1) ? dims[k] - 1 : int(fb);
  }
  // Distance from p to the segment: p - a - t (b - a), t = clamp((p - a).(b - a) / |b - a|^2, 0, 1).
  const Vec3f ab = b - a;
  const float l2 = ab.squaredNorm();
  const float inv_l2 = l2 > 0.0f ? 1.0f / l2 : 0.0f;
  const float R2 = ls.radius() * ls.radius() * (1.0f + 2e-6f);
  const float* px = pc.pos[0].data();
  const float* py = pc.pos[1].data();
  const float* pz = pc.pos[2].data();
  const float* rad = pc.radius.data();
  for (int z = lo[2]; z <= hi[2]; ++z) {
    for (int y = lo[1]; y <= hi[1]; ++y) {
      const size_t row = (size_t(z) * size_t(dims[1]) + size_t(y)) * size_t(dims[0]);
      const uint32_t begin = grid.cell_begin(row + size_t(lo[0])), end = grid.cell_end(row + size_t(hi[0]));
#if PBLS_AVX2_KERNELS
      if (use_avx2_fma() && !ls.compact_positions()) {
        gather_row_avx2(px, py, pz, per_point ? rad : nullptr, a, ab, inv_l2, R2, 1.0f + 2e-6f, begin, end, index_);
        continue;
      }
#endif
      LevelSet<3>::PositionCursor at(ls, row + size_t(lo[0]));
      for (uint32_t i = begin; i < end; ++i) {
        const Vec3f d = at(i) - a;
        const float t = std::clamp(d.dot(ab) * inv_l2, 0.0f, 1.0f);
        const float r2 = per_point ? rad[i] * rad[i] * (1.0f + 2e-6f) : R2;
        if ((d - t * ab).squaredNorm() < r2) index_.push_back(i);
      }
    }
  }
  // Copy the gathered points column by column, padded to whole blocks of 8
  // with points that never weigh (radius 0).
  n_ = index_.size();
  const size_t padded = (n_ + 7) / 8 * 8;
  if (records) {
    // Record by record (one cache line each) into the columns, padded to
    // whole blocks of 8 with points that never weigh (radius 0).
    x_.resize(padded);
    y_.resize(padded);
    z_.resize(padded);
    r2_.resize(padded);
    inv_r_.resize(padded);
    for (auto& c : c_) c.resize(padded);
    const float* base = records->get();
    for (size_t k = 0; k < n_; ++k) {
      const float* r = base + size_t(index_[k]) * kRecord;
      x_[k] = r[0];
      y_[k] = r[1];
      z_[k] = r[2];
      r2_[k] = r[3];
      inv_r_[k] = r[4];
      for (int m = 0; m < 10; ++m) c_[m][k] = r[5 + m];
    }
    for (size_t k = n_; k < padded; ++k) {
      x_[k] = y_[k] = z_[k] = r2_[k] = inv_r_[k] = 0.0f;
      for (auto& c : c_) c[k] = 0.0f;
    }
    return;
  }
  x_.assign(padded, 0.0f);
  y_.assign(padded, 0.0f);
  z_.assign(padded, 0.0f);
  {
    // index_ increases (rows in cell order), as the cursor wants.
    LevelSet<3>::PositionCursor at(ls);
    for (size_t k = 0; k < n_; ++k) {
      const Vec3f p = at(index_[k]);
      x_[k] = p[0];
      y_[k] = p[1];
      z_[k] = p[2];
    }
  }
  // Decoded from the level set's compact fits (fit_storage.h), exactly:
  // the same floats as build_block's.
  for (int k = 0; k < 10; ++k) {
    std::vector<float>& dst = c_[k];
    const float scale = k >= 4 && k < 7 ? 0.5f : 1.0f;
    dst.resize(padded);
    for (size_t j = 0; j < n_; ++j) dst[j] = scale * ls.coefficient(k, index_[j]);
    std::fill(dst.begin() + std::ptrdiff_t(n_), dst.end(), 0.0f);
  }
  r2_.resize(padded);
  inv_r_.resize(padded);
  for (size_t k = 0; k < n_; ++k) {
    const float r = per_point ? rad[index_[k]] : ls.radius();
    r2_[k] = r * r;
    inv_r_[k] = 1.0f / r;
  }
  std::fill(r2_.begin() + std::ptrdiff_t(n_), r2_.end(), 0.0f);
  std::fill(inv_r_.begin() + std::ptrdiff_t(n_), inv_r_.end(), 0.0f);
}

static std::vector<Vec3f>& position_scratch();

void SegmentDolbow::build_block(const LevelSet<3>& ls, const int32_t cell_lo[3], int cells, const Box<3>& box,
                                Block& block) {
  block.n = 0;
  const NeighborGrid<3>& grid = ls.grid();
  const PointCloud<3>& pc = ls.points();
  const bool per_point = pc.has_radius();
  const auto& dims = grid.dims();
  // A point's support (radius at most the grid's cell) reaches the brick
  // only from the brick's cells and the layer of cells around them.
  int lo[3], hi[3];
  for (int k = 0; k < 3; ++k) {
    lo[k] = std::max(0, int(cell_lo[k]) - 1);
    hi[k] = std::min(dims[k] - 1, int(cell_lo[k]) + cells);
  }
  std::vector<uint32_t>& keep = index_scratch();
  keep.clear();
  std::vector<Vec3f>& keep_pos = position_scratch();
  keep_pos.clear();
  const float R = ls.radius();
  for (int z = lo[2]; z <= hi[2]; ++z) {
    for (int y = lo[1]; y <= hi[1]; ++y) {
      const size_t row = (size_t(z) * size_t(dims[1]) + size_t(y)) * size_t(dims[0]);
      if (lo[0] > hi[0]) continue;
      const uint32_t begin = grid.cell_begin(row + size_t(lo[0])), end = grid.cell_end(row + size_t(hi[0]));
      LevelSet<3>::PositionCursor at(ls, row + size_t(lo[0]));
      for (uint32_t i = begin; i < end; ++i) {
        const Vec3f pi = at(i);
        float d2 = 0.0f;
        for (int k = 0; k < 3; ++k) {
          const float p = pi[k];
          const float g = std::max(0.0f, std::max(box.lo[k] - p, p - box.hi[k]));
          d2 += g * g;
        }
        const float r = per_point ? pc.radius[i] : R;
        // 1 + 1e-4: a sample just outside the box by rounding of o + t d
        // still finds every point whose support reaches it.
        if (d2 < r * r * (1.0f + 1e-4f)) {
          keep.push_back(i);
          keep_pos.push_back(pi);
        }
      }
    }
  }
  const size_t n = keep.size(), padded = (n + 7) / 8 * 8;
  block.n = n;
  block.x.assign(padded, 0.0f);
  block.y.assign(padded, 0.0f);
  block.z.assign(padded, 0.0f);
  for (size_t k = 0; k < n; ++k) {
    block.x[k] = keep_pos[k][0];
    block.y[k] = keep_pos[k][1];
    block.z[k] = keep_pos[k][2];
  }
  // The level set's compact fits (fit_storage.h) decoded, exactly: the
  // same floats as gather()'s copy. The block keeps floats, not the
  // compact form: decoding in the marcher's innermost loop cost 12% of the
  // close-up view's rays/s (docs/tracing.md sec. 8, memory).
  for (int k = 0; k < 10; ++k) {
    std::vector<float>& dst = block.c[k];
    const float scale = k >= 4 && k < 7 ? 0.5f : 1.0f;
    dst.assign(padded, 0.0f);
    for (size_t j = 0; j < n; ++j) dst[j] = scale * ls.coefficient(k, keep[j]);
  }
  block.r2.assign(padded, 0.0f);
  block.inv_r.assign(padded, 0.0f);
  for (size_t k = 0; k < n; ++k) {
    const float r = per_point ? pc.radius[keep[k]] : R;
    block.r2[k] = r * r;
    block.inv_r[k] = 1.0f / r;
  }
}

static std::vector<Vec3f>& position_scratch() {
  thread_local std::vector<Vec3f> v;
  return v;
}

std::vector<uint32_t>& SegmentDolbow::index_scratch() {
  thread_local std::vector<uint32_t> v;
  return v;
}

void SegmentDolbow::gather_block(const Block& block, const Vec3f& a, const Vec3f& b) {
  block_ = &run_;
  const Vec3f ab = b - a;
  const float l2 = ab.squaredNorm();
  const float inv_l2 = l2 > 0.0f ? 1.0f / l2 : 0.0f;
  const uint32_t n = uint32_t(block.n);
  // Room for every point of the block and one group's whole store past them.
  const size_t room = (size_t(n) + 7) / 8 * 8 + 8;
  if (run_.x.size() < room) {
    for (std::vector<float>* v : {&run_.x, &run_.y, &run_.z, &run_.r2, &run_.inv_r}) v->resize(room);
    for (auto& c : run_.c) c.resize(room);
  }
  uint32_t kept = 0;
#if PBLS_AVX2_KERNELS
  if (use_avx2_fma()) {
    kept = compress_avx2(block, a, ab, inv_l2, run_);
  } else
#endif
  {
    for (uint32_t i = 0; i < n; ++i) {
      const Vec3f d(block.x[i] - a.x(), block.y[i] - a.y(), block.z[i] - a.z());
      const float t = std::clamp(d.dot(ab) * inv_l2, 0.0f, 1.0f);
      if (!((d - t * ab).squaredNorm() < block.r2[i] * (1.0f + 2e-6f))) continue;
      run_.x[kept] = block.x[i];
      run_.y[kept] = block.y[i];
      run_.z[kept] = block.z[i];
      run_.r2[kept] = block.r2[i];
      run_.inv_r[kept] = block.inv_r[i];
      for (int k = 0; k < 10; ++k) run_.c[k][kept] = block.c[k][i];
      ++kept;
    }
  }
  // Padding to a whole group: radius 0 never weighs (the other columns
  // hold finite leftovers, masked out with it).
  const uint32_t padded = (kept + 7) / 8 * 8;
  for (uint32_t k = kept; k < padded; ++k) run_.r2[k] = 0.0f;
  run_.n = padded;
  n_ = kept;
}

// Block point i's term of the scalar Dolbow sums at x: the Wendland
// weight w and w times its quadratic S (docs/method.md), added to sw and
// sp; nothing when x is outside its support. The scalar fallback of
// value() and face_value(), in one place so both sum the same bits.
static void add_block_point(const SegmentDolbow::Block& b, size_t i, const Vec3f& x, float& sw, float& sp) {
  const float dx = x.x() - b.x[i], dy = x.y() - b.y[i], dz = x.z() - b.z[i];
  const float r2 = dx * dx + dy * dy + dz * dz;
  if (!(r2 < b.r2[i])) return;
  const float q = std::sqrt(r2) * b.inv_r[i];
  const float a = 1.0f - q, a2 = a * a;
  const float w = a2 * a2 * (4.0f * q + 1.0f);
  const float S = b.c[0][i] + dx * (b.c[1][i] + b.c[4][i] * dx) + dy * (b.c[2][i] + b.c[5][i] * dy) +
                  dz * (b.c[3][i] + b.c[6][i] * dz) + b.c[7][i] * dx * dy + b.c[8][i] * dy * dz +
                  b.c[9][i] * dx * dz;
  sp += w * S;
  sw += w;
}

float SegmentDolbow::value(const Vec3f& x) const {
  if (block_) {
    const Block& b = *block_;
#if PBLS_AVX2_KERNELS
    if (use_avx2_fma()) return value_groups_avx2(x, b);
#endif
    float sw = 0.0f, sp = 0.0f;
    for (size_t i = 0; i < b.n; ++i) add_block_point(b, i, x, sw, sp);
    return sw > 0.0f ? sp / sw : kUndefined;
  }
  const size_t n = x_.size();
#if PBLS_AVX2_KERNELS
  if (use_avx2_fma()) return value_avx2(x, n, x_.data(), y_.data(), z_.data(), r2_.data(), inv_r_.data(), c_);
#endif
  float sw = 0.0f, sp = 0.0f;
  for (size_t i = 0; i < n; ++i) {
    const float dx = x.x() - x_[i], dy = x.y() - y_[i], dz = x.z() - z_[i];
    const float r2 = dx * dx + dy * dy + dz * dz;
    if (!(r2 < r2_[i])) continue;
    const float q = std::sqrt(r2) * inv_r_[i];
    const float a = 1.0f - q, a2 = a * a;
    const float w = a2 * a2 * (4.0f * q + 1.0f);
    const float S = c_[0][i] + dx * (c_[1][i] + c_[4][i] * dx) + dy * (c_[2][i] + c_[5][i] * dy) +
                    dz * (c_[3][i] + c_[6][i] * dz) + c_[7][i] * dx * dy + c_[8][i] * dy * dz + c_[9][i] * dx * dz;
    sp += w * S;
    sw += w;
  }
  return sw > 0.0f ? sp / sw : kUndefined;
}

// The scalar forms of face_value and gradient, over `groups` or, when
// null, every group of the block.
static float face_value_scalar(const SegmentDolbow::Block& b, const uint32_t* groups, size_t ngroups,
                               const Vec3f& x) {
  // One point at a time in the block's order (see the header).
  float sw = 0.0f, sp = 0.0f;
  const size_t count = groups ? ngroups : (b.n + 7) / 8;
  for (size_t gi = 0; gi < count; ++gi) {
    const uint32_t g = groups ? groups[gi] : uint32_t(8 * gi);
    for (uint32_t i = g; i < g + 8; ++i) add_block_point(b, i, x, sw, sp);
  }
  return sw > 0.0f ? sp / sw : kUndefined;
}

static bool gradient_scalar(const SegmentDolbow::Block& b, const uint32_t* groups, size_t ngroups, const Vec3f& x,
                            Vec3f* g) {
  float sw = 0.0f;
  Vec3f G = Vec3f::Zero();
  const size_t count = groups ? ngroups : (b.n + 7) / 8;
  for (size_t gi = 0; gi < count; ++gi) {
    const uint32_t first = groups ? groups[gi] : uint32_t(8 * gi);
    for (uint32_t i = first; i < first + 8; ++i) {
      const Vec3f d(x.x() - b.x[i], x.y() - b.y[i], x.z() - b.z[i]);
      const float r2 = d.squaredNorm();
      if (!(r2 < b.r2[i])) continue;  // padding entries have r2 = 0
      const float q = std::sqrt(r2) * b.inv_r[i];
      const float a = 1.0f - q, a2 = a * a;
      const float w = a2 * a2 * (4.0f * q + 1.0f);
      // grad S = g + H d; the block holds H_kk / 2.
      const Vec3f gs(b.c[1][i] + 2.0f * b.c[4][i] * d.x() + b.c[7][i] * d.y() + b.c[9][i] * d.z(),
                     b.c[2][i] + 2.0f * b.c[5][i] * d.y() + b.c[7][i] * d.x() + b.c[8][i] * d.z(),
                     b.c[3][i] + 2.0f * b.c[6][i] * d.z() + b.c[8][i] * d.y() + b.c[9][i] * d.x());
      G += w * gs;
      sw += w;
    }
  }
  if (!(sw > 0.0f)) return false;
  *g = G;
  return true;
}

bool SegmentDolbow::canonical(const LevelSet<3>& ls) {
#if PBLS_AVX2_KERNELS
  return use_avx2_fma() && !ls.compact_positions();
#else
  (void)ls;
  return false;
#endif
}

float SegmentDolbow::core_value(const LevelSet<3>& ls, const Vec3f& x) {
#if PBLS_AVX2_KERNELS
  return core_value_avx2(ls, x);
#else
  (void)ls;
  (void)x;
  return std::numeric_limits<float>::quiet_NaN();
#endif
}

float SegmentDolbow::face_value(const Block& b, const Vec3f& x) {
#if PBLS_AVX2_KERNELS
  if (use_avx2_fma()) return face_value_avx2(x, b, nullptr, 0);
#endif
  return face_value_scalar(b, nullptr, 0, x);
}

float SegmentDolbow::face_value(const Vec3f& x) const {
#if PBLS_AVX2_KERNELS
  if (use_avx2_fma()) return face_value_avx2(x, *block_, nullptr, 0);
#endif
  return face_value_scalar(*block_, nullptr, 0, x);
}

bool SegmentDolbow::gradient(const Block& b, const Vec3f& x, Vec3f* g) {
#if PBLS_AVX2_KERNELS
  if (use_avx2_fma()) return gradient_avx2(x, b, nullptr, 0, g);
#endif
  return gradient_scalar(b, nullptr, 0, x, g);
}

bool SegmentDolbow::gradient(const Vec3f& x, Vec3f* g) const {
#if PBLS_AVX2_KERNELS
  if (use_avx2_fma()) return gradient_avx2(x, *block_, nullptr, 0, g);
#endif
  return gradient_scalar(*block_, nullptr, 0, x, g);
}

}  // namespace pbls::render
