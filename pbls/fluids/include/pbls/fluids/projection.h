/// @file projection.h
/// @brief The approximate projection with smoothing, walls and two phases
/// (thesis sec. 7.7.1, 7.7.5), its dense linear map and that map's spectrum
/// (figs. 7.3, 7.4).
///
/// One projection of u* over a step dt, with the operators of boundaries.h:
///  1. smoothing (sec. 7.7.5): u~ = W u*, the Wendland average over the
///     particles and the ghosts (ghost velocity by the GhostVelocity rule);
///     skipped when `smooth` is off;
///  2. wall data: q_g = rho_s (u~_s . n_g) / dt per ghost, the dp/dn that
///     makes u . n = 0 at the wall (eq. 7.20, 7.21 with rho and dt kept;
///     the thesis sets both to 1);
///  3. pressure (eq. 7.12 with dt): div((1/rho) grad p) = div u~ / dt,
///     Dirichlet points holding given pressures; without Dirichlet points
///     the pressure's mean is fixed to 0;
///  4. update (eq. 7.13): u = u~ - dt (1/rho) grad p.
/// p is then a pressure in the units of rho g h. With zero Dirichlet values
/// the map u* -> u is linear; matrix() assembles it densely, column by
/// column through the same apply(), so the eigen-analysis studies exactly
/// the projection the experiments run.
#pragma once

#include "pbls/fluids/boundaries.h"

#include <Eigen/Dense>

#include <complex>

namespace pbls {

template <int D>
class Projection {
 public:
  /// Builds and factorises the operators. Throws pbls::Error as
  /// build_bounded_operators does, or for dt <= 0.
  Projection(std::vector<VecD<D>> particles, const BoundaryDomain<D>& domain, double dt, bool smooth);

  /// Projects u* (D arrays of N). `dirichlet_pressure` (one per Dirichlet
  /// point, empty means zeros). Throws pbls::Error naming the particle for a
  /// non-finite velocity.
  std::array<std::vector<double>, D> apply(const std::array<std::vector<double>, D>& u_star,
                                           const std::vector<double>& dirichlet_pressure = {},
                                           std::vector<double>* pressure = nullptr) const;

  /// The dense D N x D N matrix of u* -> u with zero Dirichlet values,
  /// velocity stacked component-major (u_0 of every particle, then u_1 ...).
  Eigen::MatrixXd matrix() const;

  const BoundedOperators<D>& operators() const { return ops_; }
  const std::vector<VecD<D>>& particles() const { return x_; }

 private:
  Eigen::VectorXd apply_stacked(const Eigen::VectorXd& u, const Eigen::VectorXd& d, Eigen::VectorXd* p) const;

  std::vector<VecD<D>> x_;
  BoundedOperators<D> ops_;
  PressureSystem system_;
  double dt_;
  bool smooth_;
};

/// The 2D tank of the wall experiments (sec. 7.7.5, fig. 7.2): particles
/// on the cell centres ((i + 1/2) h, (j + 1/2) h) of an nx x ny lattice
/// jittered by up to +-jitter h per axis (jitter < 0.5 keeps every particle
/// at least (0.5 - jitter) h from the walls), the wall a box from y = 0 to
/// 2 H (its top face lies far above the fluid and makes no ghosts), and the
/// free surface y = H = ny h held by Dirichlet points on the continued
/// lattice above it, layers (k + 1/2) h for k = 0 .. ceil(radius / h).
struct Tank {
  std::vector<VecD<2>> particles;
  std::vector<VecD<2>> air;  ///< Dirichlet points above the surface
  std::shared_ptr<const BoxShape<2>> wall;
  double h = 0.0, width = 0.0, height = 0.0;
};
Tank make_tank(int nx, int ny, double h, double jitter, uint64_t seed, double radius);

/// Eigenvalues of a dense map with |lambda| sorted in decreasing order and
/// the eigenvector of the largest |lambda| (real part, unit length).
struct Spectrum {
  std::vector<std::complex<double>> eigenvalues;  ///< sorted by |lambda|, largest first
  Eigen::VectorXd worst_mode;                     ///< real part of the leading eigenvector
  double spectral_radius() const { return eigenvalues.empty() ? 0.0 : std::abs(eigenvalues.front()); }
  /// Number of eigenvalues with |lambda| > 1 + tol.
  size_t growing(double tol = 1e-9) const;
};

/// Eigen::EigenSolver (real Schur form) of a square matrix. Throws
/// pbls::Error if it does not converge.
Spectrum spectrum(const Eigen::MatrixXd& m);

}  // namespace pbls
