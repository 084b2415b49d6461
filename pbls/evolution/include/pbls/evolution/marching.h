/// @file marching.h
/// @brief Signed distance upkeep by marching out from the projected surface
/// samples (thesis sec. 3.2).
///
/// The sets of the thesis: P, the surface samples (fixed during the march);
/// I, points whose closest sample of P is known; H, a heap of candidates
/// keyed on the distance to the sample they believe closest; U, the rest.
/// I starts with the points that have a sample of P within their kernel
/// radius (for those the nearest sample in P is found directly, so their
/// entry is exact); each point taken off the heap offers its closest sample
/// to the points within its radius, which enter H or improve their key. Each
/// point is popped once: O(n log n) for n points.
///
/// The value a point receives from its closest sample p (normal n, mean
/// curvature kappa estimated from P's normals, estimate_curvatures): the
/// signed distance to the sphere of curvature kappa touching the surface at
/// p, computed as
///   (2 z + kappa e^2) / (1 + sqrt(1 + 2 kappa z + kappa^2 e^2)),
///   z = (x - p) . n, e = |x - p|,
/// which is |x - c| - 1/kappa for the centre c = p - n / kappa without its
/// cancellation, and the tangent-plane distance z as kappa -> 0. It is exact
/// on a sphere for any offset of p from the foot point, and second order in
/// that offset in general; the plain Euclidean |x - p| errs by rho^2 / (2d)
/// at distance d for a lateral offset rho, and the plane by
/// (r + d) rho^2 / (2 r^2) on a sphere of radius r. At a sharp edge the
/// closest sample lies off to the side (lateral offset >= R / 2) and the
/// estimate blends smoothly (C1) to |x - p| by an offset of R. The sign is
/// the side of that sphere the point lies on: P is the interface, and the
/// march makes the values a signed distance to it. (Taking each point's own
/// sign instead lets a sign that was wrong once, say for a point inserted
/// into a sheet thinner than the sampling, survive every later march; in
/// Enright's test that leaves stray zero crossings 2h from the returned
/// sphere.) Points whose input value has the other sign are counted.
///
/// The heap passes on closest samples from neighbour to neighbour, which is
/// exact only up to O(h^2 / d) at distance d (a point inherits the closest
/// sample of a neighbour up to h away; on a sphere with R = 2h that is 0.1 h
/// to 0.2 h at d = 2R). Within exact_radius kernel radii of the surface
/// each point's closest sample is therefore looked up exactly afterwards:
/// the marched |x - p| bounds its distance to P from above, so the samples
/// of P within that distance include the closest one. Beyond, the marched
/// sample stands (its relative error falls off like h^2 / d^2).
///
/// A point with no other point within its radius is isolated; a point the
/// march cannot reach (isolated, or in a clump no chain of radius-R steps
/// links to P) is unconnected. Both are counted, and an unconnected point's
/// search is widened to the whole of P (sec. 3.2 suggests widening): it gets
/// the value from its nearest sample at any distance. With P empty (no
/// interface) every point keeps its input value and is counted unconnected.
#pragma once

#include "pbls/evolution/surface_samples.h"

#include <vector>

namespace pbls {

struct MarchReport {
  size_t points = 0;
  size_t surface_samples = 0;
  size_t seeded = 0;       ///< points with a sample of P within their radius
  size_t marched = 0;      ///< points finalised through the heap (seeded included)
  size_t isolated = 0;     ///< points with no other point within their radius
  size_t unconnected = 0;  ///< not reached by the march; given the nearest sample at any distance
  size_t sign_disagreements = 0; ///< points whose input value had the other sign
  size_t heap_pushes = 0;
  size_t corrected = 0;    ///< points whose marched closest sample the exact search improved
};

template <int D>
struct MarchResult {
  std::vector<float> values;      ///< signed distances, in cloud order
  std::vector<uint32_t> closest;  ///< index in P of each point's closest sample (UINT32_MAX if P is empty)
  MarchReport report;
};

/// Signed distance estimate of x from sample k of P with curvature kappa
/// (see the file comment).
template <int D>
float distance_from_sample(const SurfaceSamples<D>& P, size_t k, const Vec<D>& x, float R, float kappa);

constexpr float kExactRadius = 4.0f;

/// Marches distances from P through `cloud`, which must be in the cell order
/// of `grid`. `radius` is the default kernel radius (the cloud's per-point
/// radius, when present, overrides it point by point); exact_radius is in
/// kernel radii (0: no exact search).
template <int D>
MarchResult<D> march_distances(const PointCloud<D>& cloud, const NeighborGrid<D>& grid, float radius,
                               const SurfaceSamples<D>& P, float exact_radius = kExactRadius);

struct RedistanceReport {
  ProjectionReport projection;
  MarchReport march;
};

/// Thesis sec. 3.2 in one call: P from the near-interface points of ls,
/// march, set the values and refit.
template <int D>
RedistanceReport redistance(LevelSet<D>& ls, const ProjectionParams& params = {});

extern template float distance_from_sample(const SurfaceSamples<2>&, size_t, const Vec<2>&, float, float);
extern template float distance_from_sample(const SurfaceSamples<3>&, size_t, const Vec<3>&, float, float);
extern template MarchResult<2> march_distances(const PointCloud<2>&, const NeighborGrid<2>&, float,
                                               const SurfaceSamples<2>&, float);
extern template MarchResult<3> march_distances(const PointCloud<3>&, const NeighborGrid<3>&, float,
                                               const SurfaceSamples<3>&, float);
extern template RedistanceReport redistance(LevelSet<2>&, const ProjectionParams&);
extern template RedistanceReport redistance(LevelSet<3>&, const ProjectionParams&);

}  // namespace pbls
