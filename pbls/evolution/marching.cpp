#include "pbls/evolution/marching.h"

#include "pbls/base/error.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <cmath>
#include <functional>
#include <queue>

namespace pbls {

template <int D>
float distance_from_sample(const SurfaceSamples<D>& P, size_t k, const Vec<D>& x, float R, float kappa) {
  float z = 0.0f, e2 = 0.0f;
  for (int a = 0; a < D; ++a) {
    const float d = x[a] - P.pos[a][k];
    z += d * P.normal[a][k];
    e2 += d * d;
  }
  // Signed distance to the sphere of curvature kappa through p with normal
  // n, |x - c| - 1/kappa with c = p - n / kappa, in a form without the
  // cancellation and exact as kappa -> 0 (where it is the plane distance z).
  const float q = std::max(0.0f, 1.0f + 2.0f * kappa * z + kappa * kappa * e2);
  const float sphere = (2.0f * z + kappa * e2) / (1.0f + std::sqrt(q));
  // At a sharp edge the closest sample lies off to the side and no sphere
  // through it fits: blend (C1, t^2 (3 - 2t)) to the Euclidean distance as
  // the lateral offset grows from R / 2 to R.
  const float e = std::sqrt(e2);
  const float lateral = std::sqrt(std::max(0.0f, e2 - z * z));
  const float t = std::clamp(2.0f * lateral / R - 1.0f, 0.0f, 1.0f);
  const float w = t * t * (3.0f - 2.0f * t);
  const float mag = (1.0f - w) * std::abs(sphere) + w * e;
  return sphere >= 0.0f ? mag : -mag;
}

template <int D>
MarchResult<D> march_distances(const PointCloud<D>& cloud, const NeighborGrid<D>& grid, float radius,
                               const SurfaceSamples<D>& P, float exact_radius) {
  if (!(exact_radius >= 0.0f) || !std::isfinite(exact_radius))
    throw Error("march: exact_radius must be non-negative and finite");
  if (!(radius > 0.0f) || !std::isfinite(radius)) throw Error("march: kernel radius must be positive and finite");
  if (grid.num_points() != cloud.size()) throw Error("march: the grid does not index this cloud");
  const size_t n = cloud.size();
  MarchResult<D> out;
  MarchReport& rep = out.report;
  rep.points = n;
  rep.surface_samples = P.size();
  out.values = cloud.value;
  out.closest.assign(n, UINT32_MAX);
  auto point_radius = [&](size_t i) { return cloud.has_radius() ? cloud.radius[i] : radius; };

  // Isolated points: no other point within their radius.
  std::vector<char> isolated(n, 0);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 1024), [&](const tbb::blocked_range<size_t>& range) {
    for (size_t i = range.begin(); i != range.end(); ++i) {
      const Vec<D> x = cloud.position(i);
      const float r = point_radius(i), r2 = r * r;
      bool any = false;
      grid.for_each_range(x, r, [&](uint32_t b, uint32_t e) {
        for (uint32_t j = b; j < e && !any; ++j)
          if (j != i && dist2_to(cloud, j, x) < r2) any = true;
      });
      isolated[i] = !any;
    }
  });
  for (char c : isolated) rep.isolated += size_t(c);
  if (P.empty()) {
    rep.unconnected = n;
    return out;
  }

  const std::vector<float> kappa = estimate_curvatures(P, radius);
  // A grid over P; sorted index s is sample porig[s] of P.
  PointCloud<D> pc = P.as_cloud();
  NeighborGrid<D> pgrid;
  const std::vector<uint32_t> porig = pgrid.sort(pc, radius);

  // Seeds: the nearest sample within the point's radius (ties: lower index).
  std::vector<float> key(n, std::numeric_limits<float>::infinity());
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 1024), [&](const tbb::blocked_range<size_t>& range) {
    for (size_t i = range.begin(); i != range.end(); ++i) {
      const Vec<D> x = cloud.position(i);
      const float r = point_radius(i);
      float best = r * r;
      uint32_t arg = UINT32_MAX;
      pgrid.for_each_range(x, r, [&](uint32_t b, uint32_t e) {
        for (uint32_t s = b; s < e; ++s) {
          const float d2 = dist2_to(pc, s, x);
          if (d2 < best || (d2 == best && arg != UINT32_MAX && porig[s] < arg)) {
            best = d2;
            arg = porig[s];
          }
        }
      });
      if (arg != UINT32_MAX) {
        key[i] = std::sqrt(best);
        out.closest[i] = arg;
      }
    }
  });

  using Entry = std::pair<float, uint32_t>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> heap;
  for (size_t i = 0; i < n; ++i)
    if (out.closest[i] != UINT32_MAX) {
      heap.emplace(key[i], uint32_t(i));
      ++rep.seeded;
    }
  rep.heap_pushes = heap.size();
  std::vector<char> done(n, 0), corrected(n, 0);
  std::vector<uint32_t> nb;
  while (!heap.empty()) {
    const auto [k, i] = heap.top();
    heap.pop();
    if (done[i] || k != key[i]) continue;  // stale entry
    done[i] = 1;
    ++rep.marched;
    const uint32_t p = out.closest[i];
    Vec<D> pp;
    for (int a = 0; a < D; ++a) pp[a] = P.pos[a][p];
    grid.radius_query(cloud, cloud.position(i), point_radius(i), nb);
    for (uint32_t j : nb) {
      if (done[j]) continue;
      const float cand = std::sqrt(dist2_to(cloud, j, pp));
      if (cand < key[j] || (cand == key[j] && p < out.closest[j])) {
        key[j] = cand;
        out.closest[j] = p;
        heap.emplace(cand, j);
        ++rep.heap_pushes;
      }
    }
  }

  // Unconnected points: widen the search to all of P.
  std::vector<uint32_t> knn_idx;
  std::vector<float> knn_d2;
  for (size_t i = 0; i < n; ++i) {
    if (done[i]) continue;
    ++rep.unconnected;
    pgrid.knn(pc, cloud.position(i), 1, knn_idx, knn_d2);
    out.closest[i] = porig[knn_idx[0]];
  }

  // Exact closest sample within the band: the marched |x - p| bounds the
  // distance to the closest sample from above, so searching P within it
  // finds that sample.
  if (exact_radius > 0.0f) {
    tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 256), [&](const tbb::blocked_range<size_t>& range) {
      for (size_t i = range.begin(); i != range.end(); ++i) {
        const Vec<D> x = cloud.position(i);
        const uint32_t c = out.closest[i];
        float best = 0.0f;
        for (int a = 0; a < D; ++a) {
          const float d = x[a] - P.pos[a][c];
          best += d * d;
        }
        const float reach = std::sqrt(best);
        if (reach > exact_radius * point_radius(i) || best == 0.0f) continue;
        uint32_t arg = c;
        pgrid.for_each_range(x, reach, [&](uint32_t b, uint32_t e) {
          for (uint32_t s = b; s < e; ++s) {
            const float d2 = dist2_to(pc, s, x);
            if (d2 < best || (d2 == best && porig[s] < arg)) {
              best = d2;
              arg = porig[s];
            }
          }
        });
        if (arg != c) ++corrected[i];
        out.closest[i] = arg;
      }
    });
    for (char c : corrected) rep.corrected += size_t(c);
  }

  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 1024), [&](const tbb::blocked_range<size_t>& range) {
    for (size_t i = range.begin(); i != range.end(); ++i)
      out.values[i] = distance_from_sample(P, out.closest[i], cloud.position(i), point_radius(i), kappa[out.closest[i]]);
  });
  // Points whose input value has the other sign (noisy data, or points a
  // flow carried across the interface's discrete sampling).
  for (size_t i = 0; i < n; ++i)
    if (cloud.value[i] != 0.0f) rep.sign_disagreements += size_t((out.values[i] < 0.0f) != (cloud.value[i] < 0.0f));
  return out;
}

template <int D>
RedistanceReport redistance(LevelSet<D>& ls, const ProjectionParams& params) {
  RedistanceReport rep;
  const SurfaceSamples<D> P = project_near_interface(ls, params, &rep.projection);
  MarchResult<D> m = march_distances(ls.points(), ls.grid(), ls.radius(), P);
  rep.march = m.report;
  ls.set_values(m.values);
  return rep;
}

template float distance_from_sample(const SurfaceSamples<2>&, size_t, const Vec<2>&, float, float);
template float distance_from_sample(const SurfaceSamples<3>&, size_t, const Vec<3>&, float, float);
template MarchResult<2> march_distances(const PointCloud<2>&, const NeighborGrid<2>&, float, const SurfaceSamples<2>&,
                                        float);
template MarchResult<3> march_distances(const PointCloud<3>&, const NeighborGrid<3>&, float, const SurfaceSamples<3>&,
                                        float);
template RedistanceReport redistance(LevelSet<2>&, const ProjectionParams&);
template RedistanceReport redistance(LevelSet<3>&, const ProjectionParams&);

}  // namespace pbls
