/// @file poisson.h
/// @brief MLS differential operators, Poisson solve and approximate projection
/// on scattered points (thesis ch. 7, sec. 7.7.1 to 7.7.5).
///
/// Generalised MLS operators (thesis sec. 7.7.2, eq. 7.14 to 7.16). At point
/// j with kernel radius R the weighted least-squares quadratic fit of eq. 2.1
/// to values p_i of the neighbours x_i (|x_i - x_j| < R, j itself included)
/// has coefficients
///     c = S^-1 T p,   S = sum_i w_i phi_i phi_i^T,   T = [w_1 phi_1 ... w_n phi_n],
/// with phi_i the quadratic basis at the scaled offset u_i = (x_i - x_j) / R
/// and w_i the Wendland weight of eq. 2.2 at |u_i|. Every coefficient is a
/// fixed linear combination of the neighbour values: the rows of S^-1 T.
/// Of the fitted quadratic at the centre,
///     grad_k p(x_j)  = c_{u_k} / R,
///     lap p(x_j)     = sum_k 2 c_{u_k u_k} / R^2,
/// so stacking those rows over all points gives sparse matrices G_k and L
/// with L p ~ lap p and G_k p ~ d p / d x_k. Because the fit reproduces every
/// quadratic exactly, each row is exact on quadratics (hence each L row sums
/// to zero: constants are in its null space).
///
/// Positions here are double (unlike PointCloud's float): the convergence
/// studies divide by R^2 ~ 1e-3 and a float position error of 1e-7 would
/// show in the quadratic-reproduction check.
///
/// Boundaries (thesis sec. 7.7.4):
///  - Dirichlet: points flagged as boundary hold given values (an identity
///    row in the system); the thesis places such points on or outside the
///    domain boundary. Boundary points get no fit of their own.
///  - Periodic: offsets use the minimum image in a box [lo, lo + L); the
///    kernel radius must stay below L/2 on every axis so that a neighbour is
///    seen once. L then has constants in its null space; the solve fixes the
///    mean of the solution through a bordered system (see solve_poisson).
///
/// The post-solve filter of sec. 7.7.3 is MlsOperators::smoothing (see
/// docs/chapter7.md for what it does to the fig. 7.1 solve).
///
/// Neumann walls by ghost points, the two-phase density blend and the
/// smoothed projection for walls and two phases are in boundaries.h and
/// projection.h.
#pragma once

#include "pbls/core/types.h"

#include <Eigen/SparseCore>

#include <array>
#include <cstdint>
#include <vector>

namespace pbls {

template <int D>
struct PeriodicBox {
  VecD<D> lo = VecD<D>::Zero();
  VecD<D> length = VecD<D>::Ones();  ///< period per axis, > 0
};

template <int D>
struct MlsOperatorParams {
  double radius = 0.0;    ///< kernel radius R, > 0 (world units)
  int min_neighbors = 0;  ///< 0: 2 * quadratic_size(D) (12 in 2D), centre included
  bool periodic = false;
  PeriodicBox<D> box;     ///< used when periodic
  /// Reciprocal condition number of S (in the scaled basis) below which a
  /// fit is rejected: collinear or coincident neighbourhoods.
  double min_rcond = 1e-8;
  /// Per-point kernel radii R_j (one per point, > 0), used for point j's
  /// own fit and smoothing row instead of `radius` when non-empty (e.g.
  /// FluidParticles::radius). `radius` still sizes the neighbour grid: keep
  /// it near the typical R_j (a query visits ceil(R_j / radius) cells each
  /// way, at most 16).
  std::vector<double> point_radius;
  /// Adaptive widening (thesis sec. 2.3, and sec. 7.7.3's "a kernel size so
  /// that each particle had at least 5 valid neighbours"): a fitted point
  /// with fewer than min_neighbors neighbours, or a singular fit, retries
  /// with its radius times 1.25 until it has them or the radius reaches
  /// max_widening times its start. 1 (default): no widening.
  double max_widening = 1.0;
};

using SparseRowMatrix = Eigen::SparseMatrix<double, Eigen::RowMajor>;

template <int D>
struct MlsOperators {
  SparseRowMatrix laplacian;              ///< n x n, rows of unfitted points empty
  std::array<SparseRowMatrix, D> gradient;  ///< n x n each
  /// The Wendland-weighted average of sec. 7.7.3 (the post-solve filter,
  /// and the smoothing of u* in sec. 7.7.5): row j holds
  ///     w(|x_i - x_j| / R_j) / sum_i' w(|x_i' - x_j| / R_j)
  /// over the same neighbours as the fit (j included), so each row sums to
  /// one and constants pass unchanged. Rows of unfitted (boundary) points
  /// are identity rows: the filter keeps boundary values.
  SparseRowMatrix smoothing;
  std::vector<double> radius_used;        ///< R_j after widening (0 for unfitted points)
  int widened_points = 0;                 ///< points whose radius was widened
  size_t max_neighbors = 0;               ///< largest neighbourhood used
  size_t nonzeros = 0;                    ///< nonzeros of the Laplacian
};

/// Builds the MLS Laplacian and gradient rows for every point whose `fit`
/// flag is set (all points when `fit` is empty; other rows stay empty).
/// Throws pbls::Error naming the point index for a non-finite position, a
/// fitted point with fewer than min_neighbors neighbours or a singular fit,
/// a point outside the periodic box, or bad parameters.
template <int D>
MlsOperators<D> build_mls_operators(const std::vector<VecD<D>>& points, const MlsOperatorParams<D>& params,
                                    const std::vector<bool>& fit = {});

/// Linear solver settings. SparseLU (direct) is the default; BiCGSTAB with
/// an incomplete-LU (ILUT) or a diagonal (Jacobi) preconditioner stops at
/// |r| <= tolerance * |b|. The MLS Laplacian is not symmetric (row j is
/// fitted around x_j), so conjugate gradients do not apply.
struct SolverParams {
  enum class Method { SparseLU, BiCGSTAB, BiCGSTABJacobi } method = Method::SparseLU;
  double tolerance = 1e-10;
  int max_iterations = 2000;
};

struct PoissonStats {
  double assembly_seconds = 0.0;  ///< MLS fits and the sparse system, up to the solver call
  double solve_seconds = 0.0;     ///< factorisation (or iteration) and solve
  int iterations = 0;         ///< BiCGSTAB iterations (0 for SparseLU)
  double residual = 0.0;      ///< |A x - b| / |b| of the solved system
  size_t max_neighbors = 0;
  size_t nonzeros = 0;
};

template <int D>
struct PoissonProblem {
  std::vector<VecD<D>> points;
  std::vector<double> rhs;             ///< f_i of lap u = f at interior points
  /// Dirichlet: boundary[i] set means u_i = boundary_value[i]. Empty for a
  /// periodic problem. Ignored values at interior points.
  std::vector<bool> boundary;
  std::vector<double> boundary_value;
  MlsOperatorParams<D> mls;            ///< mls.periodic selects the periodic case
  double mean = 0.0;                   ///< periodic: the solution's mean
};

/// Solves lap u = f on the points (thesis sec. 7.7.2: the L rows set equal
/// to f). Dirichlet: boundary rows are identity rows, at least one point must
/// be a boundary point. Periodic: the bordered system
///     [ L    1 ] [u]   [f]
///     [ 1^T  0 ] [l] = [n * mean]
/// fixes the mean; the multiplier l absorbs the part of f outside the range
/// of L (f's discrete mean, nonzero for a sampled f), so a consistent f is
/// not required. Throws pbls::Error for NaN in rhs or boundary values
/// (naming the point), mismatched sizes, or a failed solve.
template <int D>
std::vector<double> solve_poisson(const PoissonProblem<D>& problem, const SolverParams& solver = {},
                                  PoissonStats* stats = nullptr);

/// Solves A x = b with the chosen method; shared by solve_poisson and the
/// projection. Throws pbls::Error if the factorisation or iteration fails.
std::vector<double> solve_sparse(const SparseRowMatrix& a, const std::vector<double>& b, const SolverParams& solver,
                                 PoissonStats* stats);

/// Divergence sum_k G_k v_k of a velocity given per component.
template <int D>
std::vector<double> mls_divergence(const MlsOperators<D>& ops, const std::array<std::vector<double>, D>& v);

struct ProjectionStats {
  double divergence_rms_before = 0.0;  ///< RMS of the MLS divergence of u*
  double divergence_rms_after = 0.0;   ///< ... of the projected velocity
  PoissonStats poisson;
};

/// Approximate projection on a periodic box (thesis sec. 7.7.1 and 7.7.5,
/// eq. 7.11 to 7.13 with rho = 1): solve L p = div u* for p (mean zero),
/// then u = u* - G p. Approximate because the MLS L is not the product of
/// the MLS divergence and gradient, so div u is small but not zero; it
/// shrinks with h. The thesis smooths u* first; this does not. `params`
/// must be periodic. Returns the projected velocity; `pressure` receives p.
template <int D>
std::array<std::vector<double>, D> project_velocity(const std::vector<VecD<D>>& points,
                                                    const std::array<std::vector<double>, D>& velocity,
                                                    const MlsOperatorParams<D>& params,
                                                    const SolverParams& solver = {},
                                                    ProjectionStats* stats = nullptr,
                                                    std::vector<double>* pressure = nullptr);

/// Points of the lattice lo + h * (i_0, ..., i_{D-1}), 0 <= i_k < counts[k],
/// each moved by an independent uniform offset in [-jitter h, jitter h) per
/// axis (deterministic in seed). Points with some i_k == 0 or
/// i_k == counts[k] - 1 move only when `jitter_edges` is set, so a
/// Dirichlet test keeps its boundary nodes on the boundary. `wrap` maps the
/// result into the periodic box [lo, lo + counts * h) (periodic tests).
/// Invariant: for jitter < 0.5 no two points coincide.
template <int D>
std::vector<VecD<D>> jittered_lattice(const VecD<D>& lo, double h, const Eigen::Matrix<int, D, 1>& counts,
                                      double jitter, uint64_t seed, bool jitter_edges, bool wrap);

}  // namespace pbls
