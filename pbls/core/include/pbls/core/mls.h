/// @file mls.h
/// @brief Weighted least-squares quadratic fits (thesis eq. 2.1 to 2.4, sec. 2.3).
///
/// At a centre x_j with kernel radius r the fit minimises
///   sum_i w(|x_i - x_j|) (S(x_i - x_j) - s_i)^2          (eq. 2.1)
/// over quadratics S, with the Wendland weight of eq. 2.2. The normal
/// equations are assembled in the scaled variable u = (x_i - x_j) / r, in
/// double: in raw coordinates the moment matrix carries entries from 1 to
/// r^4 and loses about log10(r^-4) digits; in u they are all O(1)
/// (docs/method.md sec. 1.3). Coefficients are rescaled to world units afterwards.
///
/// Adaptivity (sec. 2.3) and the fallback for degenerate neighbourhoods:
///  1. fewer than min_neighbors points within r: grow r by `growth` until
///     there are, capped at max_radius_factor times the point's radius;
///  2. the quadratic system is rank deficient (a pivot of its Cholesky
///     factorisation falls below pivot_tolerance times its diagonal entry:
///     coincident, coplanar or collinear neighbours): grow r by `growth` and
///     retry, up to the cap;
///  3. still deficient at the cap: fit a linear polynomial instead, dropping
///     each linear term whose pivot fails (a plane of points keeps its two
///     in-plane slopes; coincident or isolated points keep only the weighted
///     mean value). The kind of every fit is recorded; no fit is NaN.
#pragma once

#include "pbls/core/grid.h"
#include "pbls/core/quadratic.h"

#include <vector>

namespace pbls {

/// Default minimum neighbour count for a quadratic fit: the quadratic has 10
/// coefficients in 3D (6 in 2D, 3 in 1D); about twice that many points keeps
/// the least-squares problem well determined when weights taper to zero.
constexpr int default_min_neighbors(int d) { return d == 3 ? 20 : (d == 2 ? 10 : 5); }

struct FitParams {
  int min_neighbors = 0;           ///< 0: default_min_neighbors(D)
  float max_radius_factor = 3.0f;  ///< cap on adaptive growth, times the point's radius
  float growth = 1.3f;             ///< radius factor per retry of a rank-deficient fit
  double pivot_tolerance = 1e-5;   ///< relative Cholesky pivot below which a term is undetermined
};

enum class FitKind : uint8_t {
  Quadratic = 0,   ///< full quadratic at the point's own radius
  Widened = 1,     ///< full quadratic at a radius grown by adaptivity
  Linear = 2,      ///< linear fallback, all D slopes determined
  Degenerate = 3,  ///< linear fallback with some slopes undetermined (set to 0)
};
const char* to_string(FitKind k);

template <int D>
struct FitResult {
  Quadratic<D> q;
  FitKind kind = FitKind::Quadratic;
  float radius = 0.0f;  ///< radius the accepted fit used
  int neighbors = 0;    ///< points within that radius, the centre included
};

/// Fits quadratics over one cloud and its grid. Holds scratch buffers, so use
/// one Fitter per thread.
template <int D>
class Fitter {
 public:
  Fitter(const PointCloud<D>& cloud, const NeighborGrid<D>& grid, const FitParams& params);

  /// Fit centred at x with starting radius r0 to the samples `values`
  /// (indexed like the cloud; usually cloud.value).
  FitResult<D> fit_at(const Vec<D>& x, float r0, const float* values);

  /// Fit centred at point j of the cloud to cloud.value.
  FitResult<D> fit_point(uint32_t j, float r0) { return fit_at(cloud_.position(j), r0, cloud_.value.data()); }

 private:
  /// Collects the points within r of x: offsets d = x_i - x, Wendland
  /// weights and values into the scratch arrays; returns their number.
  int gather(const Vec<D>& x, float r, const float* values);
  /// Normal equations M, b of the n gathered points in the scaled basis.
  void assemble(int n, float r);
  bool solve(int nterms, bool all_or_nothing, double* beta, int* rank) const;

  const PointCloud<D>& cloud_;
  const NeighborGrid<D>& grid_;
  FitParams params_;
  int min_neighbors_;
  // Gathered neighbours, one array per quantity, padded with zero-weight
  // entries to a multiple of 8 so vector loops need no remainder.
  std::vector<float> d_[D];    // offsets x_i - x
  std::vector<float> s_, w_;   // values and Wendland weights
  double M_[quadratic_size(D)][quadratic_size(D)];
  double b_[quadratic_size(D)];
};

extern template class Fitter<1>;
extern template class Fitter<2>;
extern template class Fitter<3>;

}  // namespace pbls
