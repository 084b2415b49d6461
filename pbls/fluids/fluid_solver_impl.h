// The state and the parts of the particle fluid's solver (FluidSolver<D>::
// Impl, behind pbls/fluids/include/pbls/fluids/fluid_solver.h), private to
// pbls/fluids: the translation units that implement it include this header
// and each defines the members of one part of the method, explicitly
// instantiated for D = 2 and 3 at its end:
//   fluid_solver.cpp            the public API, construction and the
//                               lattice calibration (docs/fluids.md sec. 2)
//   fluid_solver_checks.cpp     the parameters' and particles' validation
//   fluid_solver_neighbors.cpp  the cell grid, the particle ordering and the
//                               Verlet lists (sec. 3, step 1)
//   fluid_solver_walls.cpp      walls, obstacles and inflows: the dummy
//                               particles and their pressure, the safety
//                               net (sec. 3, steps 4 and 6)
//   fluid_solver_step.cpp       the time step's size and the weakly
//                               compressible step (sec. 3)
//   fluid_solver_periodic.cpp   the periodic box: remesh and pressure
//                               projection (sec. 3, end; sec. 5)
// The section numbers in the comments are docs/fluids.md's. What is shared
// by several parts and hot in the inner loops (the kernel, the cell lookup,
// the minimum-image displacement, the neighbour walk) is defined here.
#pragma once

#include "pbls/fluids/fluid_solver.h"

#include "pbls/base/format.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <string>
#include <vector>

namespace pbls {

namespace fluid_detail {

template <int D>
std::string point_text(const VecD<D>& x) {
  std::string s = "(";
  for (int k = 0; k < D; ++k) s += (k ? ", " : "") + format_number(x[k]);
  return s + ")";
}

/// The cubic B-spline kernel with support radius H (docs/fluids.md sec. 2):
/// q = r / H, W = sigma (6 (q^3 - q^2) + 1) for q <= 1/2, 2 sigma (1 - q)^3
/// for q <= 1; sigma = 40 / (7 pi H^2) in 2D, 8 / (pi H^3) in 3D, so that W
/// integrates to 1.
template <int D>
struct CubicKernel {
  double H = 1.0, sigma = 1.0;
  explicit CubicKernel(double support) : H(support) {
    sigma = D == 2 ? 40.0 / (7.0 * std::numbers::pi * H * H) : 8.0 / (std::numbers::pi * H * H * H);
  }
  double W(double r) const {
    const double q = r / H;
    if (q >= 1.0) return 0.0;
    if (q <= 0.5) return sigma * (6.0 * (q * q * q - q * q) + 1.0);
    const double a = 1.0 - q;
    return sigma * 2.0 * a * a * a;
  }
  /// dW/dr.
  double dW(double r) const {
    const double q = r / H;
    if (q >= 1.0) return 0.0;
    if (q <= 0.5) return sigma / H * 6.0 * (3.0 * q * q - 2.0 * q);
    const double a = 1.0 - q;
    return -sigma / H * 6.0 * a * a;
  }
  /// grad_i W(x_i - x_j) for r = x_i - x_j.
  VecD<D> grad(const VecD<D>& r, double len) const {
    if (len <= 0.0) return VecD<D>::Zero();
    return (dW(len) / len) * r;
  }
};

constexpr size_t kGrain = 256;

template <class F>
void parallel(size_t n, F&& f) {
  // A fixed grain and simple_partitioner: which thread runs a block never
  // changes a result, since every loop writes only its own particles.
  tbb::parallel_for(
      tbb::blocked_range<size_t>(0, n, kGrain),
      [&](const tbb::blocked_range<size_t>& r) {
        for (size_t i = r.begin(); i < r.end(); ++i) f(i);
      },
      tbb::simple_partitioner());
}

}  // namespace fluid_detail

template <int D>
struct FluidSolver<D>::Impl {
  FluidParams<D> p;
  double t = 0.0;
  FluidStats stats;
  FluidParticles<D> out;  // the public copy, synced after every change

  double h = 0.0, H = 0.0, mass = 0.0, visc_scale = 1.0, grad_scale = 1.0;
  double c0 = 0.0, tait_B = 0.0;  // sound speed and Tait stiffness rho0 c0^2 / 7 (sec. 2)
  // Verlet lists (sec. 3): the pairs within Rs = H + skin, found when the
  // particles were last sorted (at x_built); reused, with their W and grad W
  // recomputed, until a particle has moved skin / 2 since. The periodic
  // projection rebuilds every step (skin 0).
  double skin = 0.0, Rs = 0.0;
  bool lists_valid = false;
  std::vector<VecD<D>> x_built;
  fluid_detail::CubicKernel<D> ker{1.0};

  // Fluid state (in cell order after each step's sort).
  std::vector<VecD<D>> x, v;
  std::vector<double> pres;
  // Per-step work arrays.
  // rho: the density, advanced by the continuity equation with delta-SPH
  // diffusion (sec. 3); set from the summation density (rsum) at the start
  // and after a restore (density_fresh = false).
  std::vector<double> rho, rsum, drho, p_rho2, bpres, brho2;
  bool density_fresh = false;
  std::vector<VecD<D>> vadv, acc;
  std::vector<char> bactive;
  std::vector<char> in_inflow;

  // Boundary (dummy) particles: fixed, on the fluid's lattice, each of the
  // fluid's lattice mass (docs/fluids.md sec. 3, item 4).
  std::vector<VecD<D>> bx;

  // The cell grid: cell size >= H, so a particle's neighbours lie in the
  // 3^D cells around its own.
  VecD<D> glo, cs;
  std::array<int, D> dims{};
  size_t ncell = 0;
  std::vector<uint32_t> fcell_start, bcell_start;

  // Neighbour lists (CSR): fluid-fluid and fluid-boundary, with grad W.
  std::vector<uint32_t> nstart, nidx, bstart, bidx;
  std::vector<VecD<D>> ngrad, bgrad;

  // ------------------------------------------------- fluid_solver.cpp (sec. 2)

  /// Validates the parameters, calibrates the kernel's mass and the lattice
  /// factors, chooses the sound speed, builds the grid and the walls.
  void init(const FluidParams<D>& params, const std::vector<VecD<D>>& fluid);
  /// Copies the state to `out`, the public FluidParticles.
  void sync_out();

  // ---------------------------------------------------- fluid_solver_checks.cpp

  /// pbls::Error naming the first FluidParams field that is out of range.
  void validate_params();
  /// Where a fluid position may not be: outside the domain, or inside an
  /// obstacle. Empty when allowed.
  std::string placement_error(const VecD<D>& q) const;
  /// pbls::Error "<where>: fluid particle i at (...) <placement_error>" for
  /// the first misplaced position.
  void check_placement(const std::vector<VecD<D>>& pos, const std::string& where) const;
  /// pbls::Error naming the first particle whose position or velocity is
  /// not finite after a step (at time t, step stats.steps + 1).
  void check_finite() const;

  // ------------------------------------------ fluid_solver_neighbors.cpp (sec. 3)

  /// The cell grid (glo, cs, dims, ncell) for the support Rs.
  void setup_grid();
  /// Counting sort of `pts` by cell (stable, so the order is a function of
  /// the positions only); returns the permutation and fills `start`.
  std::vector<uint32_t> sort_by_cell(const std::vector<VecD<D>>& pts, std::vector<uint32_t>& start) const;
  /// Sorts the fluid into cell order and rebuilds the neighbour lists, or
  /// refreshes them while no particle has moved skin / 2.
  void sort_and_search();
  /// The Verlet lists' pairs at the current positions: W and grad W (zero
  /// beyond H), and the summation density.
  void refresh_lists();

  /// The cell of q (clamped to the grid), and a cell's index into the cell
  /// starts (fcell_start, bcell_start).
  std::array<int, D> cell_of(const VecD<D>& q) const {
    std::array<int, D> c;
    for (int k = 0; k < D; ++k) c[k] = std::clamp(int(std::floor((q[k] - glo[k]) / cs[k])), 0, dims[k] - 1);
    return c;
  }
  size_t cell_id(const std::array<int, D>& c) const {
    size_t id = 0;
    for (int k = D - 1; k >= 0; --k) id = id * size_t(dims[k]) + size_t(c[k]);
    return id;
  }
  /// a - b, the minimum image in a periodic box.
  VecD<D> displacement(const VecD<D>& a, const VecD<D>& b) const {
    VecD<D> r = a - b;
    if (p.periodic)
      for (int k = 0; k < D; ++k) {
        const double L = p.domain_hi[k] - p.domain_lo[k];
        r[k] -= L * std::round(r[k] / L);
      }
    return r;
  }

  /// Calls f(j, r, len) for every point j of `pts` (sorted, with `start`)
  /// within Rs of q (r = q - x_j, minimum image when periodic).
  template <class F>
  void for_near(const VecD<D>& q, const std::vector<VecD<D>>& pts, const std::vector<uint32_t>& start, F&& f) const {
    const std::array<int, D> c = cell_of(q);
    std::array<int, D> o;
    o.fill(-1);
    const double H2 = Rs * Rs;
    while (true) {
      std::array<int, D> nc;
      bool ok = true;
      for (int k = 0; k < D; ++k) {
        nc[k] = c[k] + o[k];
        if (p.periodic)
          nc[k] = (nc[k] + dims[k]) % dims[k];
        else if (nc[k] < 0 || nc[k] >= dims[k])
          ok = false;
      }
      if (ok) {
        const size_t id = cell_id(nc);
        for (uint32_t j = start[id]; j < start[id + 1]; ++j) {
          const VecD<D> r = displacement(q, pts[j]);
          const double r2 = r.squaredNorm();
          if (r2 < H2) f(j, r, std::sqrt(r2));
        }
      }
      int k = 0;
      while (k < D && ++o[k] > 1) o[k++] = -1;
      if (k == D) break;
    }
  }

  // ------------------------------------------- fluid_solver_walls.cpp (sec. 3)

  /// Samples the walls' and obstacles' dummy particles into bx (cell order).
  void sample_boundary();
  /// Obstacle o's signed distance at q; pbls::Error if it is not finite.
  double obstacle_distance(size_t o, const VecD<D>& q) const;
  /// Obstacle o's unit outward normal at q (its own, or central
  /// differences of its distance).
  VecD<D> obstacle_normal(size_t o, const VecD<D>& q) const;
  /// bpres and brho2 of the dummy particles a fluid particle sees.
  void boundary_pressure();
  /// The walls' and obstacles' safety net for particle i after its move:
  /// pushed back inside with its inward velocity removed, or `keep` = 0
  /// when it left through an open face.
  void wall_net(size_t i, char& keep);
  /// Emits the active inflows' new particles.
  void emit_inflows();
  /// Whether q lies in an active inflow's box, and that inflow's velocity.
  bool inside_active_inflow(const VecD<D>& q, VecD<D>& vel) const;

  // -------------------------------------------- fluid_solver_step.cpp (sec. 3)

  /// The next step's size, landing on the target `remaining` ahead.
  double choose_dt(double remaining) const;
  /// One step of dt.
  void step(double dt);

  // --------------------------------------- fluid_solver_periodic.cpp (sec. 5)

  /// The M4' kernel at s spacings.
  static double m4prime(double s);
  /// Puts the particles back on the lattice (M4' interpolation).
  void periodic_remesh();
  /// The incremental pressure projection; returns the CG iterations.
  int periodic_projection(double dt, double& mean_err);
};

}  // namespace pbls
