#include "render/tracing/level_set_geometry.h"
#include "pbls/base/timing.h"

#include "segment_dolbow.h"

#include "pbls/base/error.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <limits>

namespace pbls::render {

namespace {

// phi where no support reaches (LevelSet::dolbow's convention).
constexpr float kUndefined = std::numeric_limits<float>::infinity();

}  // namespace

struct LevelSetGeometry::Packed {
  SegmentDolbow::Records records;
};

LevelSetGeometry::LevelSetGeometry(std::shared_ptr<const LevelSet<3>> level_set, const LevelSetGeometryParams& params)
    : ls_(std::move(level_set)), params_(params) {
  const auto t0 = Clock::now();
  if (!ls_ || ls_->empty()) throw Error("level-set geometry: the level set has no points");
  // Four cells make 16^3 sub-cells, a 512-byte mask per brick.
  if (params_.brick_cells < 1 || params_.brick_cells > 4)
    throw Error("level-set geometry: brick_cells must be in [1, 4], got " + std::to_string(params_.brick_cells));
  if (!(params_.step_fraction > 0.0f && params_.step_fraction <= 1.0f))
    throw Error("level-set geometry: step_fraction must be in (0, 1]");
  if (!(params_.min_step >= 0.0f) || !(params_.tolerance >= 0.0f) || !std::isfinite(params_.min_step) ||
      !std::isfinite(params_.tolerance))
    throw Error("level-set geometry: min_step and tolerance must be finite and non-negative");
  if (params_.max_steps < 1) throw Error("level-set geometry: max_steps must be positive");
  if (params_.block_after < -1) throw Error("level-set geometry: block_after must be -1 (default) or non-negative");
  if (params_.block_after < 0) {
    params_.block_after = kDefaultBlockAfter;
    if (const char* env = std::getenv("PBLS_BLOCK_AFTER"); env && *env) {
      char* end = nullptr;
      const long v = std::strtol(env, &end, 10);
      if (*end != '\0' || v < 0 || v > 1000000)
        throw Error(std::string("level-set geometry: PBLS_BLOCK_AFTER must be an integer in [0, 1000000], got '") +
                    env + "'");
      params_.block_after = int(v);
    }
  }
  const float R = ls_->radius();
  // 0.05 R: a step that small misses only slivers thinner than about
  // min_step^2 / (8 curvature radius), far below the point spacing; smaller
  // steps only cost evaluations (bench render measures it).
  min_step_ = params_.min_step > 0.0f ? params_.min_step : 0.05f * R;
  // 1e-4 R: far below the interpolant's own error (about 1e-3 R at R = 2h)
  // and well above float rounding of positions of size 1000 R.
  tolerance_ = params_.tolerance > 0.0f ? params_.tolerance : 1e-4f * R;
  cell_ = ls_->grid().cell_size();
  origin_ = ls_->grid().origin();
  per_point_radius_ = ls_->points().has_radius();
  sub_per_edge_ = kSubcellsPerCell * params_.brick_cells;
  sub_ = cell_ / float(kSubcellsPerCell);
  words_ = (sub_per_edge_ * sub_per_edge_ * sub_per_edge_ + 63) / 64;
  if (ls_->points().has_velocity() && !ls_->empty()) {
    const auto& v = ls_->points().velocity;
    vmin_ = Vec3f::Constant(kInf);
    vmax_ = Vec3f::Constant(-kInf);
    for (size_t i = 0; i < ls_->size(); ++i) {
      for (int a = 0; a < 3; ++a) {
        const float va = v[size_t(a)][i];
        if (!std::isfinite(va))
          throw Error("level-set geometry: the velocity of point " +
                      (ls_->input_index().empty() ? std::to_string(i) + " (in cell order)"
                                                  : std::to_string(ls_->input_index()[i])) +
                      " is not finite");
        vmin_[a] = std::min(vmin_[a], va);
        vmax_[a] = std::max(vmax_[a], va);
      }
    }
    vcentre_ = 0.5f * (vmin_ + vmax_);
    has_velocity_ = vmin_ != Vec3f::Zero() || vmax_ != Vec3f::Zero();
  }
  static std::atomic<uint64_t> next_id{1};
  id_ = next_id.fetch_add(1, std::memory_order_relaxed);
  build_bricks();
  if (params_.packed_gather) packed_ = std::make_shared<const Packed>(Packed{SegmentDolbow::pack(*ls_)});
  build_seconds_ = seconds_since(t0);
}

size_t LevelSetGeometry::memory_bytes() const {
  size_t b = bricks_.capacity() * sizeof(Brick) + masks_.capacity() * sizeof(uint64_t);
  if (packed_) b += packed_->records.bytes();
  return b;
}

double LevelSetGeometry::marched_fraction() const {
  size_t bits = 0;
  for (uint64_t w : masks_) bits += size_t(std::popcount(w));
  const double total = double(bricks_.size()) * double(sub_per_edge_) * double(sub_per_edge_) * double(sub_per_edge_);
  return total > 0.0 ? double(bits) / total : 0.0;
}

Box<3> LevelSetGeometry::brick_box(uint32_t brick) const {
  const Brick& b = bricks_[brick];
  const int k = params_.brick_cells;
  Box<3> box;
  for (int a = 0; a < 3; ++a) {
    box.lo[a] = origin_[a] + float(b.c[a]) * cell_;
    box.hi[a] = origin_[a] + float(b.c[a] + k) * cell_;
  }
  return box;
}

bool LevelSetGeometry::marched_at(const Vec3f& x) const {
  const int k = params_.brick_cells;
  int32_t key[3];
  int sub[3];
  for (int a = 0; a < 3; ++a) {
    // Bricks start at cell -1, every k cells.
    const float u = (x[a] - origin_[a]) / cell_ + 1.0f;
    const int b = int(std::floor(u / float(k)));
    key[a] = b * k - 1;
    sub[a] = std::clamp(int(std::floor((x[a] - (origin_[a] + float(key[a]) * cell_)) / sub_)), 0, sub_per_edge_ - 1);
  }
  // build_bricks emits bricks in (z, y, x) order.
  const auto it = std::lower_bound(bricks_.begin(), bricks_.end(), key, [](const Brick& b, const int32_t* c) {
    for (int a = 2; a >= 0; --a)
      if (b.c[a] != c[a]) return b.c[a] < c[a];
    return false;
  });
  if (it == bricks_.end() || it->c[0] != key[0] || it->c[1] != key[1] || it->c[2] != key[2]) return false;
  const size_t brick = size_t(it - bricks_.begin());
  const int bit = (sub[2] * sub_per_edge_ + sub[1]) * sub_per_edge_ + sub[0];
  return ((masks_[brick * size_t(words_) + size_t(bit >> 6)] >> (bit & 63)) & 1u) != 0;
}

Box<3> LevelSetGeometry::brick_bounds(uint32_t brick) const {
  Box<3> box = brick_box(brick);
  // 1e-4 of the brick plus a few float steps of the coordinates: enough that
  // Embree's float slab test never rejects a ray that touches the exact box.
  const float mag = std::max(box.lo.cwiseAbs().maxCoeff(), box.hi.cwiseAbs().maxCoeff());
  const float pad = 1e-4f * float(params_.brick_cells) * cell_ + 8.0f * mag * std::numeric_limits<float>::epsilon();
  box.lo.array() -= pad;
  box.hi.array() += pad;
  return box;
}

// ---------------------------------------------------------------------------
// Occupancy (see the header for the argument).

namespace {

// Interval [lo, hi] products and squares.
inline void mul_interval(float a0, float a1, float b0, float b1, float& lo, float& hi) {
  const float p0 = a0 * b0, p1 = a0 * b1, p2 = a1 * b0, p3 = a1 * b1;
  lo = std::min(std::min(p0, p1), std::min(p2, p3));
  hi = std::max(std::max(p0, p1), std::max(p2, p3));
}
inline void sqr_interval(float a0, float a1, float& lo, float& hi) {
  const float s0 = a0 * a0, s1 = a1 * a1;
  hi = std::max(s0, s1);
  lo = (a0 <= 0.0f && a1 >= 0.0f) ? 0.0f : std::min(s0, s1);
}

// Enclosure [lo, hi] of the quadratic q (Taylor layout, see quadratic.h)
// over the offsets d in the box [dl, du] (already clipped to the support),
// by interval arithmetic, intersected with the bounds |g| rho and
// |H|_F rho^2 / 2 that hold over the support ball (rho: largest |d|).
inline void enclose(const float* q, const float dl[3], const float du[3], float rho, float gn, float hn,
                    float margin, float& lo, float& hi) {
  float l_lo = 0.0f, l_hi = 0.0f;
  for (int a = 0; a < 3; ++a) {
    const float u0 = q[1 + a] * dl[a], u1 = q[1 + a] * du[a];
    l_lo += std::min(u0, u1);
    l_hi += std::max(u0, u1);
  }
  l_lo = std::max(l_lo, -gn * rho);
  l_hi = std::min(l_hi, gn * rho);
  float q_lo = 0.0f, q_hi = 0.0f;
  for (int a = 0; a < 3; ++a) {
    float s0, s1;
    sqr_interval(dl[a], du[a], s0, s1);
    const float h = 0.5f * q[4 + a];
    q_lo += std::min(h * s0, h * s1);
    q_hi += std::max(h * s0, h * s1);
  }
  constexpr int pa[3] = {0, 1, 0}, pb[3] = {1, 2, 2};
  for (int m = 0; m < 3; ++m) {
    float s0, s1;
    mul_interval(dl[pa[m]], du[pa[m]], dl[pb[m]], du[pb[m]], s0, s1);
    const float h = q[7 + m];
    q_lo += std::min(h * s0, h * s1);
    q_hi += std::max(h * s0, h * s1);
  }
  const float qb = 0.5f * hn * rho * rho;
  lo = q[0] + l_lo + std::max(q_lo, -qb) - margin;
  hi = q[0] + l_hi + std::min(q_hi, qb) + margin;
}

}  // namespace

// Per point, what classification needs again and again.
struct LevelSetGeometry::PointBounds {
  float gn, hn;    // |g| and |H|_F of the fit
  float margin;    // rounding allowance of an evaluation of S_j
  int8_t sign;     // +1 or -1 when S_j has that sign over its whole support, else 0
};

struct LevelSetGeometry::Scratch {
  std::vector<uint32_t> points;  // candidates that reach the brick
  std::vector<Vec3f> pos;        // their positions (LevelSet::PositionCursor)
  std::vector<uint64_t> nonpos, nonneg;
  std::vector<float> tab;
};

bool LevelSetGeometry::classify_brick(const int32_t c[3], const PointBounds* pb, uint64_t* mask,
                                      Scratch& sc) const {
  const NeighborGrid<3>& grid = ls_->grid();
  const auto& dims = grid.dims();
  const int k = params_.brick_cells;
  const int S = sub_per_edge_;
  int lo[3], hi[3];
  Vec3f blo, bhi;
  for (int a = 0; a < 3; ++a) {
    lo[a] = std::max(c[a] - 1, 0);
    hi[a] = std::min(c[a] + k, dims[a] - 1);
    if (lo[a] > hi[a]) return false;
    blo[a] = origin_[a] + float(c[a]) * cell_;
    bhi[a] = origin_[a] + float(c[a] + k) * cell_;
  }
  const float R = ls_->radius();
  auto radius_of = [&](uint32_t i) { return per_point_radius_ ? ls_->points().radius[i] : R; };

  // Pass 1, the whole brick: which points reach it, and may phi change sign
  // in it at all?
  sc.points.clear();
  sc.pos.clear();
  bool nonpos = false, nonneg = false;
  for (int z = lo[2]; z <= hi[2]; ++z) {
    for (int y = lo[1]; y <= hi[1]; ++y) {
      const size_t row = (size_t(z) * size_t(dims[1]) + size_t(y)) * size_t(dims[0]);
      const uint32_t b = grid.cell_begin(row + size_t(lo[0])), e = grid.cell_end(row + size_t(hi[0]));
      LevelSet<3>::PositionCursor at(*ls_, row + size_t(lo[0]));
      for (uint32_t i = b; i < e; ++i) {
        const float r = radius_of(i);
        const Vec3f p = at(i);
        float near2 = 0.0f;
        for (int a = 0; a < 3; ++a) {
          const float gap = std::max(0.0f, std::max(blo[a] - p[a], p[a] - bhi[a]));
          near2 += gap * gap;
        }
        if (near2 >= r * r) continue;  // the support misses the brick
        sc.points.push_back(i);
        sc.pos.push_back(p);
        if (pb[i].sign != 0) {
          nonneg = nonneg || pb[i].sign > 0;
          nonpos = nonpos || pb[i].sign < 0;
          continue;
        }
        if (nonpos && nonneg) continue;  // decided; only the candidates are still wanted
        float dl[3], du[3], far2 = 0.0f;
        for (int a = 0; a < 3; ++a) {
          dl[a] = std::max(blo[a] - p[a], -r);
          du[a] = std::min(bhi[a] - p[a], r);
          far2 += std::max(dl[a] * dl[a], du[a] * du[a]);
        }
        float elo, ehi;
        enclose(ls_->fit(i).c, dl, du, std::min(r, std::sqrt(far2)), pb[i].gn, pb[i].hn, pb[i].margin, elo, ehi);
        nonpos = nonpos || elo <= 0.0f;
        nonneg = nonneg || ehi >= 0.0f;
      }
    }
  }
  if (!(nonpos && nonneg)) return false;

  // Pass 2, the sub-cells, over the points found. Sub-cell boxes are
  // dilated by 1e-3 of their size, so a zero that float rounding of the
  // marcher's sub-cell walk places just across a face is still inside a box
  // that admits it.
  const float dil = 1e-3f * sub_;
  sc.nonpos.assign(size_t(words_), 0);
  sc.nonneg.assign(size_t(words_), 0);
  // Per axis a and sub-cell index m, structure of arrays: the interval of
  // g_a d_a, the squared gap from the point to the sub-cell and the largest
  // squared offset inside it (offsets clipped to the support [-r, r]).
  sc.tab.resize(size_t(4 * 3 * S));
  float* lin_lo = sc.tab.data();
  float* lin_hi = lin_lo + 3 * S;
  float* gap2 = lin_hi + 3 * S;
  float* far2 = gap2 + 3 * S;
  for (size_t j = 0; j < sc.points.size(); ++j) {
    const uint32_t i = sc.points[j];
    const float r = radius_of(i), r2 = r * r;
    const Vec3f p = sc.pos[j];
    const Quadratic<3> fit = ls_->fit(i);
    const float* q = fit.c;
    const float half_h = 0.5f * pb[i].hn, margin = pb[i].margin;
    const bool definite = pb[i].sign != 0;
    int mlo[3], mhi[3];
    for (int a = 0; a < 3; ++a) {
      mlo[a] = std::clamp(int(std::floor((p[a] - r - blo[a]) / sub_)), 0, S - 1);
      mhi[a] = std::clamp(int(std::floor((p[a] + r - blo[a]) / sub_)), 0, S - 1);
      for (int m = 0; m < S; ++m) {
        const float l = blo[a] + float(m) * sub_ - dil, u = blo[a] + float(m + 1) * sub_ + dil;
        const float dl = std::max(l - p[a], -r), du = std::min(u - p[a], r);
        const float g0 = q[1 + a] * dl, g1 = q[1 + a] * du;
        const float gap = std::max(0.0f, std::max(l - p[a], p[a] - u));
        lin_lo[a * S + m] = std::min(g0, g1);
        lin_hi[a * S + m] = std::max(g0, g1);
        gap2[a * S + m] = gap * gap;
        far2[a * S + m] = std::max(dl * dl, du * du);
      }
    }
    std::vector<uint64_t>& sign_bits = pb[i].sign > 0 ? sc.nonneg : sc.nonpos;
    // Rows of sub-cells along x in blocks of four (S is a multiple of 4, so a
    // block's bits never straddle two words); branch-free inside a block.
    for (int mz = mlo[2]; mz <= mhi[2]; ++mz) {
      for (int my = mlo[1]; my <= mhi[1]; ++my) {
        const float gyz = gap2[S + my] + gap2[2 * S + mz];
        if (gyz >= r2) continue;
        const float lo_yz = q[0] + lin_lo[S + my] + lin_lo[2 * S + mz];
        const float hi_yz = q[0] + lin_hi[S + my] + lin_hi[2 * S + mz];
        const float far_yz = far2[S + my] + far2[2 * S + mz];
        for (int blk = mlo[0] / 4; blk <= mhi[0] / 4; ++blk) {
          unsigned reach = 0, np = 0, nn = 0;
          for (int l = 0; l < 4; ++l) {
            const int m = 4 * blk + l;
            const unsigned in = gyz + gap2[m] < r2;
            // The linear part by intervals (separable), the quadratic part
            // by |H|_F rho^2 / 2 with rho the largest offset in the sub-cell.
            const float qb = half_h * std::min(r2, far_yz + far2[m]) + margin;
            reach |= in << l;
            np |= (in & unsigned(lo_yz + lin_lo[m] - qb <= 0.0f)) << l;
            nn |= (in & unsigned(hi_yz + lin_hi[m] + qb >= 0.0f)) << l;
          }
          const int bit = (mz * S + my) * S + 4 * blk;
          const size_t w = size_t(bit >> 6);
          const int sh = bit & 63;
          if (definite) {
            sign_bits[w] |= uint64_t(reach) << sh;
          } else {
            sc.nonpos[w] |= uint64_t(np) << sh;
            sc.nonneg[w] |= uint64_t(nn) << sh;
          }
        }
      }
    }
  }
  bool straddle = false;
  for (int w = 0; w < words_; ++w) {
    mask[w] = sc.nonpos[size_t(w)] & sc.nonneg[size_t(w)];
    straddle = straddle || mask[w] != 0;
  }
  return straddle;
}

void LevelSetGeometry::build_bricks() {
  const auto& dims = ls_->grid().dims();
  const int k = params_.brick_cells;
  // Lattice of bricks over cells -1 .. dims (the grid dilated by one cell).
  int nb[3];
  for (int a = 0; a < 3; ++a) nb[a] = (dims[a] + 2 + k - 1) / k;
  // Per-point bounds, computed once for all bricks.
  const size_t n = ls_->size();
  std::vector<PointBounds> pb(n);
  tbb::parallel_for(size_t(0), n, [&](size_t i) {
    const Quadratic<3> fit = ls_->fit(i);
    const float* q = fit.c;
    const float r = per_point_radius_ ? ls_->points().radius[i] : ls_->radius();
    PointBounds& b = pb[i];
    b.gn = std::sqrt(q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    b.hn = std::sqrt(q[4] * q[4] + q[5] * q[5] + q[6] * q[6] + 2.0f * (q[7] * q[7] + q[8] * q[8] + q[9] * q[9]));
    // Rounding of the float evaluation is a few ulps of the terms' size.
    b.margin = 1e-5f * (std::abs(q[0]) + b.gn * r + b.hn * r * r);
    // Over its whole support S_j lies within a +- (|g| r + |H|_F r^2 / 2).
    const float ball = b.gn * r + 0.5f * b.hn * r * r + b.margin;
    b.sign = q[0] > ball ? 1 : (q[0] < -ball ? -1 : 0);
  });
  struct Slab {
    std::vector<Brick> bricks;
    std::vector<uint64_t> masks;
  };
  std::vector<Slab> slabs(static_cast<size_t>(nb[2]));
  tbb::parallel_for(0, nb[2], [&](int bz) {
    Slab& out = slabs[size_t(bz)];
    std::vector<uint64_t> mask(static_cast<size_t>(words_));
    Scratch scratch;
    for (int by = 0; by < nb[1]; ++by) {
      for (int bx = 0; bx < nb[0]; ++bx) {
        const int32_t c[3] = {bx * k - 1, by * k - 1, bz * k - 1};
        if (!classify_brick(c, pb.data(), mask.data(), scratch)) continue;
        out.bricks.push_back(Brick{{c[0], c[1], c[2]}});
        out.masks.insert(out.masks.end(), mask.begin(), mask.end());
      }
    }
  });
  bricks_.clear();
  masks_.clear();
  for (const auto& sl : slabs) {
    bricks_.insert(bricks_.end(), sl.bricks.begin(), sl.bricks.end());
    masks_.insert(masks_.end(), sl.masks.begin(), sl.masks.end());
  }
  bounds_ = Box<3>();
  for (uint32_t i = 0; i < bricks_.size(); ++i) bounds_.extend(brick_box(i));
  // Embree drops a primitive whose bounds are not finite, silently.
  if (!bricks_.empty() && !(bounds_.lo.allFinite() && bounds_.hi.allFinite()))
    throw Error("level-set geometry: brick bounds are not finite (points too far from the origin for float?)");
}

// ---------------------------------------------------------------------------
// Evaluation: the core's vectorised Dolbow sums, value only while marching.

float LevelSetGeometry::value(const Vec3f& x) const { return ls_->dolbow<kValue>(x).value; }

Vec3f LevelSetGeometry::normal(const Vec3f& x, const Vec3f& fallback) const {
  const DolbowSample<3> s = ls_->dolbow<kValue | kGradient>(x);
  const float n = s.gradient.norm();
  if (!s.valid() || !(n > 0.0f) || !std::isfinite(n)) return fallback;
  return s.gradient / n;
}

// ---------------------------------------------------------------------------
// Motion (see the header).

bool LevelSetGeometry::velocity_at(const Vec3f& x, Vec3f* u) const {
  // The weights of eq. 2.9 (LevelSet::sums_scalar's loop) applied to v_j.
  const PointCloud<3>& c = ls_->points();
  if (!has_velocity_) return false;
  const float R = ls_->radius();
  double W = 0.0;
  Eigen::Vector3d U = Eigen::Vector3d::Zero();
  LevelSet<3>::PositionCursor at(*ls_);
  ls_->grid().for_each_range(x, ls_->grid().cell_size(), [&](uint32_t b, uint32_t e) {
    for (uint32_t i = b; i < e; ++i) {
      const Vec3f p = at(i);
      float r2 = 0.0f;
      for (int k = 0; k < 3; ++k) {
        const float dk = x[k] - p[k];
        r2 += dk * dk;
      }
      const float ri = per_point_radius_ ? c.radius[i] : R;
      if (r2 >= ri * ri) continue;
      const double w = wendland_q(std::sqrt(r2) / ri);
      W += w;
      for (int k = 0; k < 3; ++k) U[k] += w * double(c.velocity[size_t(k)][i]);
    }
  });
  if (!(W > 0.0)) return false;
  *u = (U / W).cast<float>();
  return true;
}

float LevelSetGeometry::value_at_time(const Vec3f& x, float tau) const {
  if (tau == 0.0f || !has_velocity_) return value(x);
  // One fixed-point step of x0 = x - tau u(x0) from x0 = x - tau c.
  Vec3f u;
  if (!velocity_at(x - tau * vcentre_, &u)) return kUndefined;
  return value(x - tau * u);
}

Vec3f LevelSetGeometry::normal_at_time(const Vec3f& x, float tau, const Vec3f& fallback) const {
  if (tau == 0.0f || !has_velocity_) return normal(x, fallback);
  Vec3f u;
  if (!velocity_at(x - tau * vcentre_, &u)) return fallback;
  return normal(x - tau * u, fallback);
}

Box<3> LevelSetGeometry::moved(Box<3> box, float tau) const {
  if (tau == 0.0f || !has_velocity_) return box;
  for (int a = 0; a < 3; ++a) {
    const float p = tau * vmin_[a], q = tau * vmax_[a];
    // Rounding of x - tau u in float: a few ulps of the coordinates.
    const float ulp = 4.0f * std::numeric_limits<float>::epsilon() *
                      (std::max(std::abs(box.lo[a]), std::abs(box.hi[a])) + std::max(std::abs(p), std::abs(q)));
    box.lo[a] += std::min(p, q) - ulp;
    box.hi[a] += std::max(p, q) + ulp;
  }
  return box;
}

namespace {

// Slab test: narrows [t0, t1] to the part of the ray o + t d inside `box`;
// false when nothing is left. A zero direction component gives +-inf (or
// NaN when o lies on the face); std::max/min drop the NaN, which keeps rays
// lying in a face inside the (closed) box.
inline bool clip_to_box(const Box<3>& box, const Vec3f& o, const Vec3f& d, float& t0, float& t1) {
  for (int a = 0; a < 3; ++a) {
    const float inv = 1.0f / d[a];
    float ta = (box.lo[a] - o[a]) * inv, tb = (box.hi[a] - o[a]) * inv;
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  return t0 < t1;
}

}  // namespace

Box<3> LevelSetGeometry::brick_box_at(uint32_t brick, float tau) const { return moved(brick_box(brick), tau); }

Box<3> LevelSetGeometry::brick_bounds_at(uint32_t brick, float tau) const {
  return moved(brick_bounds(brick), tau);
}

bool LevelSetGeometry::intersect_brick_at(uint32_t brick, float tau, const Vec3f& o, const Vec3f& d, float tnear,
                                          float tfar, float* t_hit, MarchCounters* counters) const {
  if (tau == 0.0f || !has_velocity_) return intersect_brick(brick, o, d, tnear, tfar, t_hit, counters);
  const Box<3> box = brick_box_at(brick, tau);
  float t0 = tnear, t1 = tfar;
  if (!clip_to_box(box, o, d, t0, t1)) return false;
  const float dn = d.norm();
  if (!(dn > 0.0f)) return false;
  MarchCounters local;
  MarchCounters& cnt = counters ? *counters : local;
  ++cnt.bricks;
  const float inv_dn = 1.0f / dn;
  // As in intersect_brick: a quarter sub-cell where phi is undefined. phi(., tau)
  // is Lipschitz with constant about 1 + |tau| |Du| near the zero set, so
  // the static step fraction (0.75 of |phi|) keeps its margin while the
  // shutter's motion gradient |tau Du| is well below 1/3.
  const float blind_step = 0.25f * sub_ * inv_dn;
  auto phi = [&](float tt) { return value_at_time(o + tt * d, tau); };
  int budget = params_.max_steps;
  float t = t0, f = phi(t);
  ++cnt.evaluations;
  for (;;) {
    if (--budget < 0) return false;
    const bool valid = f < kUndefined;
    const float dt = valid ? (params_.step_fraction * std::abs(f) + min_step_) * inv_dn : blind_step;
    float tn = t + dt;
    const bool last = !(tn < t1);
    if (last) tn = t1;
    if (!(tn > t)) return false;
    const float fn = phi(tn);
    ++cnt.evaluations;
    if (valid && fn < kUndefined && ((f < 0.0f) != (fn < 0.0f))) {
      const float th = refine(phi, dn, t, f, tn, fn, cnt);
      if (th > tnear && th < tfar) {
        *t_hit = th;
        ++cnt.hits;
        return true;
      }
      if (!std::isnan(th) && th >= tfar) return false;
    }
    if (last) return false;
    t = tn;
    f = fn;
  }
}

// ---------------------------------------------------------------------------
// Marching.

template <class Phi>
float LevelSetGeometry::refine(Phi&& phi, float dn, float ta, float fa, float tb, float fb,
                               MarchCounters& counters) const {
  // Regula falsi, Illinois variant (Dowell and Jarratt 1971): when the same
  // end survives twice, halve its value so the iteration stays superlinear.
  int side = 0;
  for (int it = 0; it < 40; ++it) {
    if ((tb - ta) * dn <= tolerance_) break;
    float tc = tb - fb * (tb - ta) / (fb - fa);
    if (!(tc > ta && tc < tb)) tc = 0.5f * (ta + tb);
    if (!(tc > ta && tc < tb)) break;  // the bracket is one float wide
    const float fc = phi(tc);
    ++counters.evaluations;
    ++counters.refinements;
    if (!(fc < kUndefined)) return std::numeric_limits<float>::quiet_NaN();
    if (std::abs(fc) <= 0.125f * tolerance_) return tc;
    if ((fc < 0.0f) == (fb < 0.0f)) {
      tb = tc;
      fb = fc;
      if (side == -1) fa *= 0.5f;
      side = -1;
    } else {
      ta = tc;
      fa = fc;
      if (side == 1) fb *= 0.5f;
      side = 1;
    }
  }
  const float denom = fb - fa;
  const float t = denom != 0.0f ? tb - fb * (tb - ta) / denom : 0.5f * (ta + tb);
  return (t >= ta && t <= tb) ? t : 0.5f * (ta + tb);
}

namespace {

// Bytes held by the brick caches of all threads (their blocks' capacities:
// a block's vectors only grow, so the sum only grows).
std::atomic<size_t>& cache_bytes() {
  static std::atomic<size_t> b{0};
  return b;
}

}  // namespace

size_t LevelSetGeometry::brick_cache_bytes() { return cache_bytes().load(std::memory_order_relaxed); }

namespace {

// This thread's brick cache, direct mapped by brick index.
std::vector<SegmentDolbow::Block>& thread_blocks() {
  thread_local std::vector<SegmentDolbow::Block> blocks(LevelSetGeometry::kBrickCacheSlots);
  return blocks;
}

}  // namespace

const SegmentDolbow::Block* LevelSetGeometry::cached_block(uint32_t brick) const {
  const SegmentDolbow::Block& blk = thread_blocks()[brick % uint32_t(kBrickCacheSlots)];
  return blk.owner == id_ && blk.key == brick ? &blk : nullptr;
}

const SegmentDolbow::Block& LevelSetGeometry::brick_block(uint32_t brick, MarchCounters& cnt) const {
  // A block's content depends only on the brick, so renders stay the same
  // for any thread count and any order of rays.
  SegmentDolbow::Block& blk = thread_blocks()[brick % uint32_t(kBrickCacheSlots)];
  if (blk.owner != id_ || blk.key != brick) {
    const size_t before = blk.bytes();
    SegmentDolbow::build_block(*ls_, bricks_[brick].c, params_.brick_cells, brick_box(brick), blk);
    cache_bytes().fetch_add(blk.bytes() - before, std::memory_order_relaxed);
    blk.owner = id_;
    blk.key = brick;
    ++cnt.block_builds;
  }
  return blk;
}

Vec3f LevelSetGeometry::normal_in_brick(uint32_t brick, const Vec3f& x, const Vec3f& fallback,
                                        MarchCounters* counters, bool incoherent) const {
  if (!block_faces_for(incoherent)) return normal(x, fallback);
  MarchCounters local;
  Vec3f g;
  if (!SegmentDolbow::gradient(brick_block(brick, counters ? *counters : local), x, &g)) return fallback;
  const float n = g.norm();
  if (!(n > 0.0f) || !std::isfinite(n)) return fallback;
  return g / n;
}

bool LevelSetGeometry::intersect_brick(uint32_t brick, const Vec3f& o, const Vec3f& d, float tnear, float tfar,
                                       float* t_hit, MarchCounters* counters, MarchCache* cache,
                                       bool incoherent, Vec3f* normal_out, bool* has_normal) const {
  if (has_normal) *has_normal = false;
  const Box<3> box = brick_box(brick);
  float t0 = tnear, t1 = tfar;
  if (!clip_to_box(box, o, d, t0, t1)) return false;
  const float dn = d.norm();
  if (!(dn > 0.0f)) return false;
  MarchCounters local;
  MarchCounters& cnt = counters ? *counters : local;
  ++cnt.bricks;
  const uint64_t* mask = masks_.data() + size_t(brick) * size_t(words_);
  const int S = sub_per_edge_;

  // Walk the sub-cells the ray crosses (Amanatides and Woo 1987) and march
  // only in those whose enclosure admits a zero; phi has one sign all
  // through the others, so no crossing can hide there.
  // Face m of the sub-cell lattice along axis a; faces 0 and S are the
  // brick's own, bit for bit, so the walk ends where the slab test does.
  auto sub_face = [&](const Box<3>& bx, int a, int m) {
    return m <= 0 ? bx.lo[a] : (m >= S ? bx.hi[a] : bx.lo[a] + float(m) * sub_);
  };
  const Vec3f entry = o + t0 * d;
  int idx[3], step[3];
  float tnext[3];
  for (int a = 0; a < 3; ++a) {
    const float u = std::floor((entry[a] - box.lo[a]) / sub_);
    idx[a] = std::clamp(int(std::max(u, -1.0f)), 0, S - 1);
    step[a] = d[a] > 0.0f ? 1 : (d[a] < 0.0f ? -1 : 0);
    tnext[a] = step[a] == 0 ? kInf : (sub_face(box, a, idx[a] + (step[a] > 0)) - o[a]) / d[a];
  }
  const float inv_dn = 1.0f / dn;
  // Where no support reaches, phi is undefined; a quarter sub-cell is short
  // enough not to step over a defined region, which is at least a support
  // ball wide wherever it holds a sign change.
  const float blind_step = 0.25f * sub_ * inv_dn;
  int budget = params_.max_steps;
  auto marked = [&] {
    const int bit = (idx[2] * S + idx[1]) * S + idx[0];
    return ((mask[bit >> 6] >> (bit & 63)) & 1u) != 0;
  };
  auto exit_t = [&] { return std::min(std::min(tnext[0], tnext[1]), std::min(tnext[2], t1)); };
  // Moves to the next sub-cell along the ray; false when that leaves the brick.
  auto advance = [&] {
    const int a = tnext[0] < tnext[1] ? (tnext[0] < tnext[2] ? 0 : 2) : (tnext[1] < tnext[2] ? 1 : 2);
    idx[a] += step[a];
    if (idx[a] < 0 || idx[a] >= S) return false;
    tnext[a] = (sub_face(box, a, idx[a] + (step[a] > 0)) - o[a]) / d[a];
    return true;
  };
  float t_enter = t0;
  int core_left = incoherent ? params_.block_after : 0;
  const bool faces_from_block = block_faces_for(incoherent);
  // Where the level set's own sums give a block's bits (SegmentDolbow::
  // core_value), an incoherent query samples a brick from its block when
  // this thread's cache already holds it and from the level set otherwise:
  // the bits, and so the hit, are the same either way.
  const bool canon = params_.brick_cache && SegmentDolbow::canonical(*ls_);
  for (;;) {
    if (!marked()) {
      const float te = exit_t();
      if (!(te < t1) || !advance()) return false;
      t_enter = std::max(t_enter, te);
      continue;
    }
    // A run of consecutive marked sub-cells is marched as one segment.
    float run_end = exit_t();
    bool inside = true;
    while (run_end < t1) {
      inside = advance();
      if (!inside) {
        // Rounding put the last sub-cell face a hair before the brick's
        // exit; the run must still end exactly at the exit, where the next
        // brick starts, or a crossing on the seam falls between the two.
        run_end = t1;
        break;
      }
      if (!marked()) break;
      run_end = std::max(run_end, exit_t());
    }
    if (run_end > t_enter) {
      // Sphere tracing over [t_enter, run_end], thesis ch. 6. Samples on the
      // brick's faces are summed point by point in index order over the
      // brick's block (SegmentDolbow::face_value), which gives the same bits
      // from both sides of the face (the neighbour's block holds the same
      // points with weight there); those inside, over the groups of the
      // block selected for the run. The selection waits for the first
      // sample inside the run: a run crossed in one step needs none.
      // Without the brick cache, faces use the level set's own evaluation
      // (the same bits from both sides too) and the rest the grid-row gather.
      thread_local SegmentDolbow segment;
      bool gathered = false;
      const SegmentDolbow::Block* blk = nullptr;
      // Selects (copies out) the block's points that reach this run.
      auto gather_run = [&] {
        segment.gather_block(*blk, o + t_enter * d, o + run_end * d);
        gathered = true;
        ++cnt.gathers;
        cnt.gathered += segment.size();
      };
      auto phi = [&](float tt) {
        if (canon && incoherent) {
          const Vec3f x = o + tt * d;
          const bool face = tt == t0 || tt == t1;
          if (!blk && (blk = cached_block(brick)) == nullptr) {
            // The first block_after samples inside the brick without a
            // cached block come from the level set; a ray that needs more
            // builds the block (LevelSetGeometryParams::block_after).
            if (face || core_left > 0) {
              if (!face) {
                --core_left;
                ++cnt.core_samples;
              }
              return SegmentDolbow::core_value(*ls_, x);
            }
            blk = &brick_block(brick, cnt);
          }
          if (!gathered) {
            if (face) return SegmentDolbow::face_value(*blk, x);
            gather_run();
          }
          return segment.face_value(x);
        }
        if (params_.brick_cache) {
          if ((tt == t0 || tt == t1) && !faces_from_block) return value(o + tt * d);
          // The first block_after samples inside the brick: the core's sums
          // (see LevelSetGeometryParams::block_after). Counted per brick
          // and ray, across runs, so the choice is the ray's own.
          if (!blk && core_left > 0 && tt != t0 && tt != t1) {
            --core_left;
            ++cnt.core_samples;
            return value(o + tt * d);
          }
          if (!blk) blk = &brick_block(brick, cnt);
          // A face sample is always an end of the run (t_enter or run_end),
          // so once the run is gathered its points hold every
          // point with weight there: the same bits as the whole block's.
          if (tt == t0 || tt == t1)
            return gathered ? segment.face_value(o + tt * d) : SegmentDolbow::face_value(*blk, o + tt * d);
          if (!gathered) gather_run();
          return segment.value(o + tt * d);
        }
        if (tt == t0 || tt == t1) return value(o + tt * d);
        if (!gathered) {
          segment.gather(*ls_, o + t_enter * d, o + run_end * d, packed_ ? &packed_->records : nullptr);
          gathered = true;
          ++cnt.gathers;
          cnt.gathered += segment.size();
        }
        return segment.value(o + tt * d);
      };
      float t = t_enter;
      float f;
      if (cache && cache->owner == this && cache->t == t && cache->o == o && cache->d == d) {
        f = cache->value;
      } else {
        f = phi(t);
        ++cnt.evaluations;
      }
      for (;;) {
        if (--budget < 0) return false;
        const bool valid = f < kUndefined;
        const float dt = valid ? (params_.step_fraction * std::abs(f) + min_step_) * inv_dn : blind_step;
        float tn = t + dt;
        // Clamp to the run's exit and evaluate exactly there: past it phi
        // has one sign (or the brick ends, and the next brick starts from
        // that very point), so a crossing just before it is not lost.
        const bool last = !(tn < run_end);
        if (last) tn = run_end;
        if (!(tn > t)) return false;  // t stopped moving in float
        const float fn = phi(tn);
        ++cnt.evaluations;
        if (valid && fn < kUndefined && ((f < 0.0f) != (fn < 0.0f))) {
          const float th = refine(phi, dn, t, f, tn, fn, cnt);
          if (th > tnear && th < tfar) {
            *t_hit = th;
            ++cnt.hits;
            // The normal from the run's gathered points: th lies on the
            // gathered segment, so they hold every point with weight there.
            // Not for an incoherent query that may have found the block in
            // the cache: its normal would then depend on the cache.
            if (normal_out && gathered && segment.from_block() && !(canon && incoherent)) {
              Vec3f g;
              const float gn = segment.gradient(o + th * d, &g) ? g.norm() : 0.0f;
              *normal_out = gn > 0.0f && std::isfinite(gn) ? Vec3f(g / gn) : Vec3f(-d * inv_dn);
              *has_normal = true;
            }
            return true;
          }
          if (!std::isnan(th) && th >= tfar) return false;
        }
        if (last) {
          if (cache && tn == t1) *cache = MarchCache{this, o, d, tn, fn};
          break;
        }
        t = tn;
        f = fn;
      }
    }
    if (!(run_end < t1) || !inside) return false;
    t_enter = run_end;
  }
}

bool LevelSetGeometry::intersect_brute_force(const Vec3f& o, const Vec3f& d, float tnear, float tfar,
                                             float* t_hit, float tau, bool incoherent) const {
  bool hit = false;
  const bool static_frame = tau == 0.0f || !has_velocity_;
  for (uint32_t b = 0; b < bricks_.size(); ++b) {
    float t;
    if (static_frame ? intersect_brick(b, o, d, tnear, tfar, &t, nullptr, nullptr, incoherent)
                     : intersect_brick_at(b, tau, o, d, tnear, tfar, &t)) {
      tfar = t;
      hit = true;
    }
  }
  if (hit) *t_hit = tfar;
  return hit;
}

}  // namespace pbls::render
