/// @file accuracy.h
/// @brief How far a converted level set's zero set lies from the source mesh,
/// in both directions. Used by the tests (asserted), `pbls convert --check`
/// and `pbls bench convert` (printed).
///
///  - zero set to mesh: seeds near the surface (random points of random
///    faces, area-weighted, moved along the normal by up to one spacing) are
///    projected onto phi = 0 by Newton steps along the Dolbow gradient,
///    x <- x - phi grad phi / |grad phi|^2 (each step capped at one spacing),
///    until |phi| < tolerance; the distance of each projected point to the
///    mesh is measured exactly with the BVH.
///  - mesh to zero set: at random mesh points, |phi| / |grad phi|, the
///    first-order distance to the zero set; a point no kernel reaches counts
///    as infinitely far.
/// On an open mesh the zero set also spans the holes (the winding number's
/// 1/2 surface), which is meant and not an error of the conversion; near the
/// rim of a hole it turns from the mesh onto that surface, and the kernels
/// there blend the two. Points (of either kind) within hole_margin spacings
/// of a boundary edge, and zero-set points where |w - 1/2| < 1/4 (on a
/// hole's surface, however far from its rim; off the mesh elsewhere w is 0
/// or 1), are therefore counted apart and left out of the figures.
/// Distances are reported in units of the coarse spacing H.
#pragma once

#include "pbls/core/level_set.h"
#include "pbls/mesh/distance.h"

namespace pbls {

struct ZeroSetParams {
  size_t seeds = 20000;
  size_t mesh_samples = 20000;
  int max_iterations = 40;
  double tolerance = 1e-4;  ///< |phi| / H at which a projection has converged
  double hole_margin = 0.5; ///< spacings from a boundary edge within which points are left out
  uint64_t seed = 3;
};

struct ZeroSetReport {
  size_t seeds = 0;
  size_t converged = 0;
  size_t at_holes = 0;      ///< converged within hole_margin of a boundary edge (left out)
  double max = 0.0;         ///< zero set to mesh, largest / H
  double mean = 0.0;
  double p99 = 0.0;         ///< 99th percentile
  size_t mesh_samples = 0;
  size_t mesh_at_holes = 0; ///< mesh points within hole_margin of a boundary edge (left out)
  size_t unsupported = 0;   ///< mesh points with no kernel support
  double mesh_max = 0.0;    ///< mesh to zero set, largest / H
  double mesh_mean = 0.0;
};

/// Throws pbls::Error for a non-positive spacing.
ZeroSetReport measure_zero_set(const LevelSet<3>& level_set, const MeshDistance& mesh, double spacing,
                               const ZeroSetParams& params = {});

}  // namespace pbls
