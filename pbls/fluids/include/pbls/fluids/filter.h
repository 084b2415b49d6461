/// @file filter.h
/// @brief The post-solve filter of thesis sec. 7.7.3 and the 1D experiment
/// of its fig. 7.1.
///
/// The filter is the Wendland-weighted local average over each point's
/// kernel neighbourhood (MlsOperators::smoothing in poisson.h):
///     (W u)_j = sum_i w(|x_i - x_j| / R_j) u_i / sum_i w(|x_i - x_j| / R_j).
/// Why the thesis needs it: the MLS Laplacian smooths high frequencies, so
/// inverting it in the Poisson solve sharpens them, and a discontinuous
/// right-hand side leaves point-to-point noise in the solution.
///
/// What it does to a smooth u (the bound tests/fluids/test_filter.cpp
/// checks): with d_i = x_i - x_j, Taylor's theorem with the Lagrange
/// remainder gives u_i = u_j + grad u(x_j) . d_i + d_i^T H(xi_i) d_i / 2, so
///     |(W u)_j - u_j| <= |grad u(x_j) . m1_j| + K m2_j / 2,
///     m1_j = sum_i W_ji d_i,   m2_j = sum_i W_ji |d_i|^2 <= R_j^2,
/// with K a bound on the Hessian's 2-norm. m1 vanishes for a neighbourhood
/// symmetric about x_j (an interior lattice point) and is O(R) otherwise
/// (random points, boundaries): on unorganised points the filter is only
/// first-order accurate, |W u - u| <= |grad u| R + K R^2 / 2.
#pragma once

#include "pbls/fluids/poisson.h"

#include <cstdint>
#include <vector>

namespace pbls {

/// W u for a smoothing matrix of build_mls_operators. Throws pbls::Error
/// for a size mismatch or a non-finite value (naming the point).
std::vector<double> wendland_filter(const SparseRowMatrix& smoothing, const std::vector<double>& values);

/// Fig. 7.1: lap y = f on (lo, hi) = (0, 2) with the discontinuous f of
/// eq. 7.18 (2 for x < 1, -2 for x >= 1), whose solution is eq. 7.17,
///     y = x^2 + x (x < 1),   y = -x^2 + 5x - 2 (x >= 1)
/// (C^1 at x = 1: both pieces give y = 2, y' = 3). `points` uniformly
/// random points in (lo, hi) (the thesis: "randomly sampled"), Dirichlet
/// values from eq. 7.17 at `outside_points` points beyond each end at the
/// mean spacing (the thesis: "placing particles outside the domain where
/// the value is known"). The kernel radius gives every point at least
/// `neighbors` other points inside it (the thesis: "at least 5 valid
/// neighbours"), read two ways:
///  - Global: one radius for all, radius_factor times the largest distance
///    from a point to its neighbors-th nearest point ("the kernel size was
///    set so that ...");
///  - PerPoint: R_j = radius_factor times point j's own such distance.
/// radius_factor > 1 keeps the last neighbour off the kernel's edge, where
/// the Wendland weight vanishes (1.1: that neighbour's weight is 2.5e-3).
/// Per-point radii can leave a cluster of points whose rows reference only
/// each other, never (row by row) a Dirichlet point: then L has constants
/// on the cluster in its null space and the solve is singular; the
/// experiment reports that (`disconnected`) instead of solving.
struct DiscontinuousPoissonParams {
  int points = 100;
  int outside_points = 3;
  int neighbors = 5;  ///< others, the centre not counted
  enum class RadiusRule { Global, PerPoint } rule = RadiusRule::Global;
  double radius_factor = 1.1;
  uint64_t seed = 1;
  /// Points with |x - 1| < near_band_over_radius * (mean kernel radius)
  /// count as "near the discontinuity", the other interior points as "away".
  double near_band_over_radius = 2.0;
};

struct DiscontinuousPoissonResult {
  std::vector<double> x, exact, raw, filtered;  ///< sorted by x, outside points included
  std::vector<bool> outside;                    ///< Dirichlet points outside the domain
  std::vector<double> radius;                   ///< kernel radius used (0 at outside points)
  double mean_radius = 0.0;
  /// Some points' rows never lead to a Dirichlet point (a singular
  /// system): nothing was solved (raw and filtered empty).
  bool disconnected = false;
  double near_band = 0.0;                       ///< half-width of the "near" band
  size_t near_count = 0, far_count = 0;
  double raw_near_max = 0, raw_near_rms = 0, raw_far_max = 0, raw_far_rms = 0;
  double filtered_near_max = 0, filtered_near_rms = 0, filtered_far_max = 0, filtered_far_rms = 0;
  /// Point-to-point roughness near the discontinuity: RMS of the second
  /// difference of the error over consecutive interior points in the band
  /// (the "high frequency artifacts" the thesis filters).
  double raw_near_roughness = 0, filtered_near_roughness = 0;
};

/// Eq. 7.17 (the exact solution), either side of x = 1.
double discontinuous_poisson_exact(double x);

DiscontinuousPoissonResult solve_discontinuous_poisson_1d(const DiscontinuousPoissonParams& params,
                                                          const SolverParams& solver = {});

}  // namespace pbls
