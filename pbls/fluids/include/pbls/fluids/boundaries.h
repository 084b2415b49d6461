/// @file boundaries.h
/// @brief Solid walls by reflected ghost points, Dirichlet points outside the
/// fluid and the two-phase density blend (thesis sec. 7.7.4, eq. 7.19 to
/// 7.22), folded into MLS operators that act on the particles' own values.
///
/// Walls. The fluid is where the wall's signed distance function is
/// negative; psi(x) = -wall.sdf(x) > 0 is a particle's distance to the wall
/// and n = grad sdf / |grad sdf| the outward unit normal. Every particle i
/// closer than the kernel radius R to the wall gets one ghost (eq. 7.19)
///     x_i^G = x_i + 2 psi_i n_i,
/// its mirror image across the nearest wall. The thesis prints the factor
/// as "s psi": eq. 7.21 divides by |x^G - x| = 2 psi, so s = 2 (docs/chapter7.md,
/// "errata"). The ghost's pressure (eq. 7.20) is
///     p_i^G = p_i + 2 psi_i q_i,
/// with q_i the prescribed normal derivative dp/dn; the thesis writes
/// q = u . n (eq. 7.21) for the projection with rho = dt = 1. For a planar
/// wall and a quadratic p, p(x^G) - p(x) = 2 psi dp/dn at the foot point
/// x + psi n exactly (the midpoint rule is exact for quadratics), so the
/// folded operators stay exact on quadratics when q is dp/dn there. A
/// particle near a corner is reflected across its nearest wall only (the
/// SDF names one wall); the corner quadrant then holds no ghosts.
///
/// Velocity at the ghosts (the projection's divergence and smoothing):
/// Reflected, u^G = u - 2 (u . n) n (the normal component changes sign, the
/// tangential one is kept), which is what the thesis' mirror construction
/// implies; or Copied, u^G = u (even extension of every component), the
/// choice consistent with the pressure ghosts, offered for comparison.
///
/// Dirichlet points: points given outside the fluid (the thesis places them
/// there, sec. 7.7.4) that hold known pressures. They take part in the
/// particles' pressure fits but get no fit of their own and no velocity.
///
/// Two phases (eq. 7.22). A phase level set phi decides each node's phase:
/// phi <= 0 has density_inside, phi > 0 density_outside. The pressure fit at
/// particle j is made to the values (p_i - p_j) / rho_ij instead of p_i, so
/// the Laplacian row approximates div((1/rho) grad p) and the gradient row
/// (1/rho) grad p. For a pair on opposite sides
///     rho_ij = phi_i / (phi_i - phi_j) rho_i - phi_j / (phi_i - phi_j) rho_j,
/// the arithmetic blend weighted by the fraction of the segment on each side
/// (the ghost fluid method's effective coefficient). Rule for a pair on the
/// same side (phi_i and phi_j both <= 0 or both > 0): rho_ij = rho_i = rho_j,
/// the formula's own value whenever phi_i != phi_j, defined here also where
/// phi_i = phi_j (the printed formula is 0/0 there).
#pragma once

#include "pbls/core/level_set.h"
#include "pbls/core/shapes.h"
#include "pbls/fluids/poisson.h"

#include <memory>

namespace pbls {

/// A point-based level set (Dolbow interpolation, thesis eq. 2.9 to 2.11) as
/// a wall or phase SDF. gradient() is the Dolbow average of the fits'
/// gradients (weight derivatives ignored, as the thesis does). sdf() throws
/// pbls::Error where no point's support reaches x.
template <int D>
class LevelSetShape : public Shape<D> {
 public:
  explicit LevelSetShape(std::shared_ptr<const LevelSet<D>> level_set);
  double sdf(const VecD<D>& x) const override;
  VecD<D> gradient(const VecD<D>& x) const override;
  Box<D> bounds() const override;
  std::string name() const override { return "point-based level set"; }

 private:
  std::shared_ptr<const LevelSet<D>> ls_;
};

enum class GhostVelocity { Reflected, Copied };

template <int D>
struct WallGhosts {
  std::vector<VecD<D>> position;  ///< x^G = x_s + 2 psi n (eq. 7.19, s = 2)
  std::vector<uint32_t> source;   ///< index s of the reflected particle
  std::vector<double> psi;        ///< distance of the source to the wall, > 0
  std::vector<VecD<D>> normal;    ///< outward unit normal at the source
  size_t size() const { return source.size(); }
};

/// One ghost per particle within `radius` of the wall. Throws pbls::Error
/// naming the particle for a particle on or inside the wall (sdf >= 0), a
/// non-finite distance or a vanishing SDF gradient.
template <int D>
WallGhosts<D> reflect_across_wall(const std::vector<VecD<D>>& particles, const Shape<D>& wall, double radius);

/// Eq. 7.22 with the same-side rule above.
double pair_density(double phi_i, double rho_i, double phi_j, double rho_j);

template <int D>
struct BoundaryDomain {
  MlsOperatorParams<D> mls;            ///< radius; periodic excludes a wall
  const Shape<D>* wall = nullptr;      ///< Neumann walls; nullptr: none
  std::vector<VecD<D>> dirichlet_points;  ///< pressures held here (outside the fluid)
  const Shape<D>* phase = nullptr;     ///< two phases when set
  double density_inside = 1.0;         ///< phi <= 0 (or everywhere when phase is null)
  double density_outside = 1.0;        ///< phi > 0
  GhostVelocity ghost_velocity = GhostVelocity::Reflected;
};

/// Operators on the N particles' values with the ghosts and Dirichlet points
/// folded in. For pressures p (particles), ghost data q (dp/dn per ghost)
/// and Dirichlet values d,
///     div((1/rho) grad p) ~ lap p + lap_ghost q + lap_dirichlet d,
///     (1/rho) grad_k p    ~ grad[k] p + grad_ghost[k] q + grad_dirichlet[k] d,
/// and for a velocity stacked component-major, U = (u_0 of all particles,
/// u_1 of all, ...), with the ghosts' velocity from the GhostVelocity rule,
///     div u ~ div U,   smoothed U = smooth U.
/// The velocity operators are fitted over particles and ghosts only (the
/// Dirichlet points carry no velocity).
template <int D>
struct BoundedOperators {
  size_t particles = 0;
  WallGhosts<D> ghosts;
  std::vector<double> density;  ///< per particle
  std::vector<double> phi;      ///< phase level set per particle (0 when single phase)
  SparseRowMatrix lap, lap_ghost, lap_dirichlet;
  std::array<SparseRowMatrix, D> grad, grad_ghost, grad_dirichlet;
  SparseRowMatrix div;     ///< N x D N
  SparseRowMatrix smooth;  ///< D N x D N
  size_t max_neighbors = 0;
};

/// Builds the operators. Throws pbls::Error naming the particle for a
/// particle in the wall, too few neighbours or a singular fit, and for a wall
/// combined with a periodic box or non-positive densities.
template <int D>
BoundedOperators<D> build_bounded_operators(const std::vector<VecD<D>>& particles, const BoundaryDomain<D>& domain);

/// A sparse LU factorisation of A = lap, or of the bordered
///     [ A    s 1 ] [p]   [b        ]
///     [ s 1^T  0 ] [l] = [s n mean ]
/// when `fix_mean` is set (pure Neumann or periodic: constants are in A's
/// null space; s is A's largest diagonal entry, keeping pivots on one scale).
/// Factorised once, solved for many right-hand sides (the projection's
/// dense map needs 2N solves).
class PressureSystem {
 public:
  PressureSystem(const SparseRowMatrix& a, bool fix_mean);
  ~PressureSystem();
  PressureSystem(PressureSystem&&) noexcept;
  PressureSystem& operator=(PressureSystem&&) noexcept;
  std::vector<double> solve(const std::vector<double>& b, double mean = 0.0) const;
  bool fixes_mean() const { return fix_mean_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  bool fix_mean_ = false;
  size_t n_ = 0;
};

/// Solves div((1/rho) grad p) = f at the particles with Neumann data q per
/// ghost and Dirichlet values d (sparse LU). Without Dirichlet points the
/// problem is pure Neumann (or periodic) and the mean of p is fixed to
/// `mean`. Throws pbls::Error naming the entry for non-finite input or a
/// size mismatch.
template <int D>
std::vector<double> solve_poisson_bounded(const BoundedOperators<D>& ops, const std::vector<double>& f,
                                          const std::vector<double>& q, const std::vector<double>& d,
                                          double mean = 0.0);

}  // namespace pbls
