#include "pbls/evolution/resampling.h"

#include "pbls/base/error.h"
#include "pbls/base/rng.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <sstream>
#include <unordered_map>

namespace pbls {

namespace {

// Integer lattice coordinates packed into one key: 32 bits per axis in 2D,
// 21 in 3D (offset so that negative coordinates pack too).
template <int D>
struct LatticeKey {
  static constexpr int kBits = D == 3 ? 21 : 32;
  static constexpr int64_t kOffset = int64_t(1) << (kBits - 1);
  static uint64_t pack(const Eigen::Matrix<int64_t, D, 1>& c) {
    uint64_t k = 0;
    for (int a = D - 1; a >= 0; --a) k = (k << kBits) | uint64_t(c[a] + kOffset);
    return k;
  }
  static Eigen::Matrix<int64_t, D, 1> unpack(uint64_t k) {
    Eigen::Matrix<int64_t, D, 1> c;
    const uint64_t mask = (uint64_t(1) << kBits) - 1;
    for (int a = 0; a < D; ++a) {
      c[a] = int64_t(k & mask) - kOffset;
      k >>= kBits;
    }
    return c;
  }
  static uint64_t of(const Vec<D>& x, double inv_h) {
    Eigen::Matrix<int64_t, D, 1> c;
    for (int a = 0; a < D; ++a) {
      const double f = std::floor(double(x[a]) * inv_h);
      if (!(std::abs(f) < double(kOffset - 1))) {
        std::ostringstream os;
        os << "resampling: coordinate " << x[a] << " is outside the lattice range at spacing " << 1.0 / inv_h;
        throw Error(os.str());
      }
      c[a] = int64_t(f);
    }
    return pack(c);
  }
};

// A small hash of points by cell, for sequential "is anything near x" tests
// while a set grows.
template <int D>
class CellHash {
 public:
  explicit CellHash(float cell) : inv_(1.0 / double(cell)) {}
  void insert(uint32_t id, const Vec<D>& x) {
    cells_[LatticeKey<D>::of(x, inv_)].push_back(id);
    pts_.emplace(id, x);
  }
  // Any stored point within r (r <= cell) of x?
  bool any_within(const Vec<D>& x, float r) const {
    Eigen::Matrix<int64_t, D, 1> c = LatticeKey<D>::unpack(LatticeKey<D>::of(x, inv_));
    Eigen::Matrix<int64_t, D, 1> o = Eigen::Matrix<int64_t, D, 1>::Constant(-1);
    const float r2 = r * r;
    for (;;) {
      auto it = cells_.find(LatticeKey<D>::pack(c + o));
      if (it != cells_.end())
        for (uint32_t id : it->second)
          if ((pts_.at(id) - x).squaredNorm() < r2) return true;
      int a = 0;
      for (; a < D; ++a) {
        if (++o[a] <= 1) break;
        o[a] = -1;
      }
      if (a == D) return false;
    }
  }

 private:
  double inv_;
  std::unordered_map<uint64_t, std::vector<uint32_t>> cells_;
  std::unordered_map<uint32_t, Vec<D>> pts_;
};

}  // namespace

template <int D>
SurfaceResampleReport resample_surface(SurfaceSamples<D>& P, const SurfaceResampleParams& params,
                                       uint32_t generation) {
  const float s = params.spacing;
  if (!(s > 0.0f) || !std::isfinite(s)) throw Error("surface resampling: spacing must be positive and finite");
  if (!(params.remove_factor > 0.0f && params.insert_factor > 2.0f * params.remove_factor))
    throw Error("surface resampling: need insert_factor > 2 remove_factor > 0 (else inserted samples are removed)");
  SurfaceResampleReport rep;
  rep.before = P.size();
  if (P.empty()) return rep;

  // Removal, greedy in priority order (older generation, then lower index).
  // The grid's cell is the insertion reach, not r_rm: a cell much smaller
  // than the sample spacing would only make the cell table huge.
  const float r_rm = params.remove_factor * s;
  const float d_min = params.insert_factor * s;
  const float r_pair = 2.0f * d_min;
  {
    PointCloud<D> pc = P.as_cloud();
    NeighborGrid<D> grid;
    const std::vector<uint32_t> orig = grid.sort(pc, r_pair);
    std::vector<uint32_t> order(P.size());
    std::iota(order.begin(), order.end(), 0u);
    std::stable_sort(order.begin(), order.end(),
                     [&](uint32_t a, uint32_t b) { return P.generation[a] < P.generation[b]; });
    std::vector<char> kept(P.size(), 0);
    std::vector<uint32_t> nb;
    for (uint32_t i : order) {
      const Vec<D> x = P.position(i), n = P.normal_of(i);
      grid.radius_query(pc, x, r_rm, nb);
      bool clump = false;
      for (uint32_t sidx : nb) {
        const uint32_t j = orig[sidx];
        if (j != i && kept[j] && n.dot(P.normal_of(j)) > 0.0f) {
          clump = true;
          break;
        }
      }
      kept[i] = !clump;
      rep.removed += size_t(clump);
    }
    P.compact(kept);
  }

  // Insertion at the Hermite midpoints of long Gabriel edges.
  // The first pass looks at every sample; a later pass only at the samples
  // within r_pair of one inserted by the pass before (elsewhere nothing
  // changed). A pair is examined by its lower index unless only the higher
  // one is dirty.
  constexpr float kPairCos = 0.5f;  // normals within 60 degrees
  std::vector<char> dirty(P.size(), 1);
  size_t fresh_begin = P.size();
  for (int pass = 0; pass < params.passes; ++pass) {
    PointCloud<D> pc = P.as_cloud();
    NeighborGrid<D> grid;
    const std::vector<uint32_t> orig = grid.sort(pc, r_pair);
    if (pass > 0) {
      dirty.assign(P.size(), 0);
      std::vector<uint32_t> nb;
      for (size_t k = fresh_begin; k < P.size(); ++k) {
        grid.radius_query(pc, P.position(k), r_pair, nb);
        for (uint32_t sidx : nb) dirty[orig[sidx]] = 1;
      }
    }
    struct Cand {
      Vec<D> x, n;
    };
    std::vector<std::vector<Cand>> per(P.size());
    tbb::parallel_for(tbb::blocked_range<size_t>(0, P.size(), 256), [&](const tbb::blocked_range<size_t>& range) {
      std::vector<uint32_t> nb, js;
      std::vector<Vec<D>> xs;
      for (size_t i = range.begin(); i != range.end(); ++i) {
        if (!dirty[i]) continue;
        const Vec<D> p = P.position(i), np = P.normal_of(i);
        grid.radius_query(pc, p, r_pair, nb);
        js.clear();
        for (uint32_t sidx : nb) js.push_back(orig[sidx]);
        xs.clear();
        for (uint32_t j : js) xs.push_back(P.position(j));
        for (size_t a = 0; a < js.size(); ++a) {
          const uint32_t j = js[a];
          if (j == i || (j < i && dirty[j])) continue;
          const Vec<D>& q = xs[a];
          const Vec<D> nq = P.normal_of(j);
          const float d = (q - p).norm();
          if (d <= d_min || np.dot(nq) <= kPairCos) continue;
          // The diametral ball lies within d <= r_pair of p, so p's
          // neighbour list holds every sample that could be in it.
          const Vec<D> m0 = 0.5f * (p + q);
          const float rb2 = (0.475f * d) * (0.475f * d);
          bool empty = true;
          for (size_t c = 0; c < xs.size() && empty; ++c) empty = (xs[c] - m0).squaredNorm() >= rb2;
          if (!empty) continue;
          const Vec<D> m = m0 - 0.25f * (((m0 - p).dot(np)) * np + ((m0 - q).dot(nq)) * nq);
          // The Hermite correction moves m off the chord (by d^2 kappa / 8):
          // where the normals differ a lot it can land next to a sample,
          // which the next removal pass would drop again (a cycle).
          const float rm2 = r_rm * r_rm;
          bool clear = true;
          for (size_t c = 0; c < xs.size() && clear; ++c) clear = (xs[c] - m).squaredNorm() >= rm2;
          if (!clear) continue;
          per[i].push_back({m, (np + nq).normalized()});
        }
      }
    });
    CellHash<D> accepted(std::max(r_rm, 1e-6f));
    size_t added = 0;
    const size_t n0 = P.size();
    for (size_t i = 0; i < n0; ++i)
      for (const Cand& c : per[i]) {
        if (accepted.any_within(c.x, r_rm)) continue;
        accepted.insert(uint32_t(added), c.x);
        P.push_back(c.x, c.n, generation);
        ++added;
      }
    rep.inserted += added;
    fresh_begin = n0;
    if (added == 0) break;
  }
  rep.after = P.size();
  return rep;
}

template <int D>
BandResampleReport resample_band(PointCloud<D>& cloud, const SurfaceSamples<D>& P, const BandResampleParams& params,
                                 float radius) {
  const float h = params.spacing, b = params.band;
  if (!(h > 0.0f) || !std::isfinite(h)) throw Error("band resampling: spacing must be positive and finite");
  if (!(b > 0.0f) || !std::isfinite(b)) throw Error("band resampling: band must be positive and finite");
  if (params.max_per_cell < 1) throw Error("band resampling: max_per_cell must be at least 1");
  BandResampleReport rep;
  rep.before = rep.after = cloud.size();
  if (P.empty()) return rep;
  const double inv_h = 1.0 / double(h);

  // Band cells: those met by the normal segments through the samples,
  // walked in steps of h / 2.
  const int K = int(std::ceil(b / (0.5f * h)));
  const size_t per = size_t(2 * K + 1);
  std::vector<uint64_t> band(P.size() * per);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, P.size(), 512), [&](const tbb::blocked_range<size_t>& range) {
    for (size_t i = range.begin(); i != range.end(); ++i) {
      const Vec<D> p = P.position(i), n = P.normal_of(i);
      for (int k = -K; k <= K; ++k) {
        const float t = std::clamp(float(k) * 0.5f * h, -b, b);
        band[i * per + size_t(k + K)] = LatticeKey<D>::of(Vec<D>(p + t * n), inv_h);
      }
    }
  });
  std::sort(band.begin(), band.end());
  band.erase(std::unique(band.begin(), band.end()), band.end());
  rep.band_cells = band.size();

  // Existing points by cell (stable: cloud order within a cell).
  const size_t n = cloud.size();
  std::vector<std::pair<uint64_t, uint32_t>> keyed(n);
  for (size_t i = 0; i < n; ++i) keyed[i] = {LatticeKey<D>::of(cloud.position(i), inv_h), uint32_t(i)};
  std::sort(keyed.begin(), keyed.end());
  std::vector<char> keep(n, 0);
  std::vector<char> occupied(band.size(), 0);
  for (size_t a = 0; a < n;) {
    size_t e = a;
    while (e < n && keyed[e].first == keyed[a].first) ++e;
    auto it = std::lower_bound(band.begin(), band.end(), keyed[a].first);
    const bool in_band = it != band.end() && *it == keyed[a].first;
    if (!in_band) {
      rep.removed_far += e - a;
    } else {
      occupied[size_t(it - band.begin())] = 1;
      const size_t take = std::min(e - a, size_t(params.max_per_cell));
      for (size_t k = a; k < a + take; ++k) keep[keyed[k].second] = 1;
      rep.removed_clumped += (e - a) - take;
    }
    a = e;
  }

  // Optional arrays are filled by hand: PointCloud::enable_radius and
  // enable_velocity do nothing on an empty cloud (an empty array means
  // "absent"), so they cannot switch the arrays on before the first point.
  PointCloud<D> out;
  out.reserve(n + band.size() / 4);
  const bool rad = cloud.has_radius(), vel = cloud.has_velocity();
  auto add = [&](const Vec<D>& x, float v, float r, const Vec<D>& u) {
    for (int a = 0; a < D; ++a) out.pos[a].push_back(x[a]);
    out.value.push_back(v);
    if (rad) out.radius.push_back(r);
    if (vel)
      for (int a = 0; a < D; ++a) out.velocity[a].push_back(u[a]);
  };
  for (size_t i = 0; i < n; ++i) {
    if (!keep[i]) continue;
    add(cloud.position(i), cloud.value[i], rad ? cloud.radius[i] : radius, vel ? cloud.velocity_of(i) : Vec<D>::Zero());
  }
  // Jitter of half a cell, as the initial sampling's default.
  for (size_t c = 0; c < band.size(); ++c) {
    if (occupied[c]) continue;
    const auto ci = LatticeKey<D>::unpack(band[c]);
    Rng rng(params.seed, band[c]);
    Vec<D> x;
    for (int a = 0; a < D; ++a) x[a] = float((double(ci[a]) + 0.5 + 0.5 * (double(rng.uniform()) - 0.5)) * double(h));
    add(x, 0.0f, radius, Vec<D>::Zero());
    ++rep.inserted;
  }
  cloud = std::move(out);
  rep.after = cloud.size();
  return rep;
}

template SurfaceResampleReport resample_surface(SurfaceSamples<2>&, const SurfaceResampleParams&, uint32_t);
template SurfaceResampleReport resample_surface(SurfaceSamples<3>&, const SurfaceResampleParams&, uint32_t);
template BandResampleReport resample_band(PointCloud<2>&, const SurfaceSamples<2>&, const BandResampleParams&, float);
template BandResampleReport resample_band(PointCloud<3>&, const SurfaceSamples<3>&, const BandResampleParams&, float);

}  // namespace pbls
