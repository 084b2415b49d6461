/// @file fluid_solver.h
/// @brief The particle fluid (weakly compressible: density within about 1%
/// of rest, docs/fluids.md) with solid walls, obstacles,
/// inflows and a free surface: what a scene file's `fluid` simulation and
/// the fluid benchmarks drive.
///
/// This header is the contract between the solver (fluid_solver*.cpp) and
/// its users (the scene's fluid sequence, the point caches, the benchmarks).
/// The solver's method is documented in docs/fluids.md.
///
/// Units are the caller's (SI in the shipped scenes: metres, seconds,
/// kg/m^3). The domain is the box [domain_lo, domain_hi]; each of its 2 D
/// faces is a solid wall unless switched off in `walls` (an open face lets
/// particles leave; they are then removed, and counted in FluidStats).
#pragma once

#include "pbls/fluids/particles.h"

#include <array>
#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <vector>

namespace pbls {

/// A solid the fluid flows around: its signed distance, negative inside the
/// solid (a level set's or an analytic shape's), and its outward normal
/// (the gradient of the distance; may be left empty, then the solver takes
/// central differences of `distance` at a step of spacing / 4).
template <int D>
struct FluidObstacle {
  std::string name;  ///< for error messages, e.g. "sequence.fluid.obstacles[1]"
  std::function<double(const VecD<D>&)> distance;
  std::function<VecD<D>(const VecD<D>&)> normal;
};

/// Particles emitted on the lattice of `spacing` inside the box [lo, hi]
/// with `velocity`, whenever the particles emitted earlier have moved on by
/// one spacing, while start <= t < end.
template <int D>
struct FluidInflow {
  std::string name;
  VecD<D> lo = VecD<D>::Zero(), hi = VecD<D>::Zero();
  VecD<D> velocity = VecD<D>::Zero();
  double start = 0.0;
  double end = std::numeric_limits<double>::infinity();
};

template <int D>
struct FluidParams {
  VecD<D> domain_lo = VecD<D>::Zero();
  VecD<D> domain_hi = VecD<D>::Ones();
  /// walls[2k]: the face at domain_lo[k]; walls[2k + 1]: at domain_hi[k].
  std::array<bool, 2 * D> walls = filled(true);
  std::vector<FluidObstacle<D>> obstacles;
  std::vector<FluidInflow<D>> inflows;
  VecD<D> gravity = VecD<D>::Zero();  ///< acceleration, e.g. (0, 0, -9.81)
  double density = 1000.0;            ///< rest density rho0, > 0
  double viscosity = 0.0;             ///< kinematic viscosity nu >= 0
  double spacing = 0.0;               ///< particle spacing h, > 0
  /// Time step control: dt <= cfl * spacing / (sound speed + max speed),
  /// and dt <= max_dt (> 0); 0 < cfl <= cfl_limit().
  double cfl = 0.25;
  double max_dt = 1e-2;
  /// A periodic box: every face wraps to the opposite one (positions are
  /// wrapped, neighbours found across the faces), `walls` is ignored and
  /// there is no free surface, so pressure may be negative. Obstacles and
  /// inflows are not allowed with it. Each side must be a whole number of
  /// spacings, at least 6 (3 kernel supports): every step remeshes the
  /// particles onto that lattice (docs/fluids.md sec. 5), so the particle
  /// count becomes the lattice's. Used by the Taylor-Green vortex.
  bool periodic = false;
  /// The periodic box's pressure projection (docs/fluids.md sec. 5) stops
  /// at a relative residual of 0.1 density_tolerance, and throws if
  /// max_iterations (> 0) do not reach it. With walls the weakly
  /// compressible method has no pressure iterations (both still validated);
  /// its density error is set by sound_speed (docs/fluids.md sec. 2).
  double density_tolerance = 1e-3;
  int max_iterations = 100;
  /// XSPH velocity filter strength eps in [0, 1) (docs/fluids.md sec. 3):
  /// damps the particles' relative jitter; 0 turns it off.
  double xsph = 0.0;
  /// The sound speed c0 of the weakly compressible method (docs/fluids.md
  /// sec. 2), >= 0; 0 chooses FluidSolver::automatic_sound_speed of the
  /// initial fluid (10 times the largest speed its columns and falls can
  /// reach), which keeps the density within about 1% of rest. Required
  /// (> 0) without gravity and inflows, e.g. in a periodic box.
  double sound_speed = 0.0;
  /// Monaghan's artificial viscosity alpha in [0, 1] (docs/fluids.md sec.
  /// 3): damps the acoustic noise; 0 turns it off.
  double artificial_viscosity = 0.02;

  static std::array<bool, 2 * D> filled(bool v) {
    std::array<bool, 2 * D> a;
    a.fill(v);
    return a;
  }
};

struct FluidStats {
  size_t steps = 0;              ///< steps taken since construction
  double last_dt = 0.0;
  double max_speed = 0.0;        ///< after the last step
  size_t removed = 0;            ///< particles that left through open faces
  size_t emitted = 0;            ///< particles the inflows added
  double seconds_neighbors = 0.0;  ///< wall time in neighbour search
  double seconds_assembly = 0.0;   ///< building the operators
  double seconds_solve = 0.0;      ///< the pressure solve
  double seconds_total = 0.0;      ///< all of advance_to
  size_t iterations = 0;           ///< pressure iterations, summed over the steps
  int last_iterations = 0;         ///< pressure iterations of the last step (0: no iterations)
  double last_density_error = 0.0; ///< the last step's largest compression, max(rho / rho0) - 1
  /// The largest rho / rho0 - 1 (compression) and 1 - rho / rho0
  /// (expansion) of any particle after any step since construction (walls
  /// and free surface only; 0 in a periodic box). Compression is what the
  /// pressure answers; expansion happens only where p = 0 (spray and the
  /// free surface, whose particles' supports empty), so it has no force.
  double max_compression = 0.0, max_expansion = 0.0;
};

template <int D>
class FluidSolver {
 public:
  /// Validates the parameters and the initial particles: throws pbls::Error
  /// naming the parameter (by its FluidParams field name) or the first
  /// particle that lies outside the domain or inside an obstacle.
  FluidSolver(const FluidParams<D>& params, std::vector<VecD<D>> fluid_positions);
  ~FluidSolver();
  FluidSolver(FluidSolver&&) noexcept;
  FluidSolver& operator=(FluidSolver&&) noexcept;

  /// Steps (each within the CFL bound, the last one shortened to land on
  /// t exactly) until time() == t. Throws pbls::Error naming the particle
  /// and the time if a velocity or position becomes non-finite.
  void advance_to(double t);

  double time() const;
  const FluidParams<D>& params() const;
  /// Positions, velocities, density, pressure of the current state.
  const FluidParticles<D>& particles() const;
  const FluidStats& stats() const;

  /// Replaces the state (a resume from a point cache): positions and
  /// velocities at `time`; the rest is recomputed. Two solvers restored
  /// from the same state and advanced to the same time agree bit for bit.
  /// The density is set from the positions (the SPH summation, raised to
  /// rho0 where it is short of it): right for a state at rest or a fresh
  /// start, but not for one in motion, whose density the continuity
  /// equation carries (docs/fluids.md sec. 4: a disordered pool restored
  /// this way erupts). A resume of a run in motion takes the overload below.
  void restore(double time, const std::vector<VecD<D>>& positions, const std::vector<VecD<D>>& velocities);
  /// The same with each particle's density (> 0, finite; a pbls::Error
  /// names the first particle that is not), which the run continues from
  /// unchanged: restoring the state a step left behind changes nothing but
  /// the rounding of what was stored.
  void restore(double time, const std::vector<VecD<D>>& positions, const std::vector<VecD<D>>& velocities,
               const std::vector<double>& densities);

  /// The sound speed c0 in use (FluidParams.sound_speed, or the automatic
  /// choice when that is 0), fixed at construction. A solver built without
  /// particles to be restored later should be given the c0 of the run it
  /// continues (the scene's caches store it), or it chooses from the
  /// domain's height.
  double sound_speed() const;
  /// 10 u, u the largest of: 2 sqrt(|g| Hc) for the tallest unbroken
  /// vertical column Hc of the fluid (the shallow-water front), sqrt(2 |g|
  /// (z_max - z_lo)) for a fall from the highest fluid to the domain's
  /// lowest point, and sqrt(|v|^2 + 2 |g| (top - z_lo)) for each inflow.
  /// Without fluid and inflows, 20 sqrt(|g| Z), Z the domain's height along
  /// g. docs/fluids.md sec. 2.
  static double automatic_sound_speed(const FluidParams<D>& params, const std::vector<VecD<D>>& fluid_positions);

  /// The largest cfl value the method is stable with.
  static double cfl_limit();

 private:
  struct Impl;
  Impl* impl_ = nullptr;
};

/// The lattice points of `params.spacing` (cell centres of a grid aligned
/// with domain_lo) where `inside` holds, that lie inside the domain and at
/// least spacing / 2 from every wall and obstacle: the initial fluid of a
/// region.
template <int D>
std::vector<VecD<D>> sample_fluid_region(const FluidParams<D>& params,
                                         const std::function<bool(const VecD<D>&)>& inside);

extern template class FluidSolver<2>;
extern template class FluidSolver<3>;
extern template std::vector<VecD<2>> sample_fluid_region(const FluidParams<2>&,
                                                         const std::function<bool(const VecD<2>&)>&);
extern template std::vector<VecD<3>> sample_fluid_region(const FluidParams<3>&,
                                                         const std::function<bool(const VecD<3>&)>&);

}  // namespace pbls
