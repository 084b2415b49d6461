/// @file stepper.h
/// @brief The time stepper of the particle fluid (thesis sec. 7.4, 7.5):
/// the operator splitting of eq. 7.4 to 7.6 on particles that carry the
/// flow, with a pluggable pressure step and pluggable walls.
///
/// One step from (x, u) at time t, with dt, gravity g and viscosity nu:
///   1. MLS operators at the current positions over the particles and the
///      walls' ghost points (each particle's own radius, rows for
///      particles only: ghosts are unfitted, Dirichlet-like points);
///   2. u += dt g                       body force, eq. 7.4;
///   3. u += dt nu L u                  viscosity, explicit (stable for
///                                      dt nu / h^2 below about 0.1);
///   4. the pressure step               eq. 7.6: a projection (sec. 7.7)
///                                      or the weakly compressible update
///                                      of eq. 7.8 to 7.10 (sec. 7.6);
///   5. x += dt u                       eq. 7.5 / 7.7. The particles move
///                                      with the flow, so u . grad u is
///                                      carried by them and never computed
///                                      (sec. 7.5);
///   6. the walls' enforce(): particles that crossed a wall are put back.
/// With the velocity updated before the positions this is the symplectic
/// (semi-implicit) Euler scheme: a particle in free fall follows
/// x_n = x_0 + u_0 n dt + g dt^2 n (n + 1) / 2 exactly.
///
/// Ghost points (the "reflection" wall treatment of sec. 7.6): a wall may
/// add mirror images of the particles near it. A ghost carries its source
/// particle's scalars (density, pressure) and the source velocity reflected
/// in the wall, v - 2 (v . n) n (GhostSet::velocity_map); StepContext::extend builds those fields so
/// that an operator row (over particles and ghosts) can act on them.
#pragma once

#include "pbls/fluids/particles.h"
#include "pbls/fluids/poisson.h"

#include <functional>
#include <memory>

namespace pbls {

template <int D>
struct GhostSet {
  std::vector<VecD<D>> position;
  std::vector<size_t> source;  ///< the particle each ghost mirrors
  /// Ghost velocity = velocity_map * source velocity: I - 2 n n^T for a
  /// mirror in a wall of unit normal n, the product of two at a corner,
  /// the identity for a plain copy.
  std::vector<Eigen::Matrix<double, D, D>> velocity_map;
  size_t size() const { return position.size(); }
  void clear() {
    position.clear();
    source.clear();
    velocity_map.clear();
  }
};

/// Walls (and other boundaries) of the fluid domain.
template <int D>
class FluidBoundary {
 public:
  virtual ~FluidBoundary() = default;
  /// Throws pbls::Error naming the first particle that lies outside the
  /// domain (called by fluid_step before the first step of a state).
  virtual void check(const FluidParticles<D>& f) const = 0;
  /// Ghost points for this state (cleared first); none by default.
  virtual void ghosts(const FluidParticles<D>& f, GhostSet<D>& out) const { out.clear(); }
  /// After advection: moves particles that left the domain back in and
  /// adjusts their velocity.
  virtual void enforce(FluidParticles<D>& f) const = 0;
};

/// The axis-aligned box [lo, hi]; walls[2k] is the wall at lo[k],
/// walls[2k + 1] at hi[k], each on or off (an open top: the last one off).
///  - Reflection (sec. 7.6, "reflecting particles to the outside of the
///    domain"): every particle whose mirror image in an active wall lies
///    within its kernel radius gets that image as a ghost (and the image
///    across both walls of a corner);
///    a particle that crosses the wall is mirrored back and its normal
///    velocity reversed (an elastic bounce).
///  - Collision (sec. 7.6, "simple particle collision analysis"): no
///    ghosts; a particle that crosses the wall is put on the wall, and its
///    normal velocity becomes -restitution times itself.
template <int D>
class BoxWalls final : public FluidBoundary<D> {
 public:
  enum class Mode { Reflection, Collision };
  BoxWalls(const VecD<D>& lo, const VecD<D>& hi, Mode mode, std::array<bool, 2 * D> walls, double restitution = 0.0);
  void check(const FluidParticles<D>& f) const override;
  void ghosts(const FluidParticles<D>& f, GhostSet<D>& out) const override;
  void enforce(FluidParticles<D>& f) const override;
  Mode mode() const { return mode_; }

 private:
  VecD<D> lo_, hi_;
  Mode mode_;
  std::array<bool, 2 * D> walls_;
  double restitution_;
};

/// The periodic box of `box`: positions wrap into [lo, lo + length).
template <int D>
class PeriodicBoundary final : public FluidBoundary<D> {
 public:
  explicit PeriodicBoundary(const PeriodicBox<D>& box) : box_(box) {}
  void check(const FluidParticles<D>& f) const override;
  void enforce(FluidParticles<D>& f) const override;

 private:
  PeriodicBox<D> box_;
};

/// What a pressure step sees: the operators of this step (rows 0..n-1 for
/// the particles, columns over particles then ghosts), the ghosts, dt.
template <int D>
struct StepContext {
  const MlsOperators<D>& ops;
  const GhostSet<D>& ghosts;
  double dt;
  /// A particle scalar extended to the ghosts (each ghost: its source's value).
  std::vector<double> extend(const std::vector<double>& particle_values) const;
  /// The particle velocity extended to the ghosts, reflected in each ghost's wall.
  std::array<std::vector<double>, D> extend(const std::array<std::vector<double>, D>& particle_velocity) const;
  /// Row-wise product (ops matrix) * (extended field), the particles' rows only.
  std::vector<double> apply(const SparseRowMatrix& m, const std::vector<double>& extended) const;
};

/// The pressure part of a step (eq. 7.6): updates f.velocity (and
/// density, pressure) in place.
template <int D>
using PressureStep = std::function<void(FluidParticles<D>& f, const StepContext<D>& ctx)>;

template <int D>
struct FluidStepParams {
  double dt = 0.0;                     ///< > 0
  VecD<D> gravity = VecD<D>::Zero();   ///< body force per unit mass (eq. 7.4)
  double viscosity = 0.0;              ///< kinematic viscosity nu >= 0
  /// radius: the neighbour-grid cell (keep it near the particles' radii);
  /// min_neighbors, max_widening, periodic and box as in poisson.h. The
  /// per-point radii come from FluidParticles::radius.
  MlsOperatorParams<D> mls;
};

struct FluidStepStats {
  double seconds = 0.0;        ///< wall time of the step
  size_t ghosts = 0;
  int widened_points = 0;      ///< particles whose radius the operators widened
  double max_speed = 0.0;      ///< after the step
};

/// One step as above. Throws pbls::Error naming the particle for bad state
/// (non-finite velocity or position, non-positive density: checked before
/// and after the step), for a particle the operators cannot fit ("point i"
/// is particle i), or bad parameters. On a throw the state may be partly
/// updated. `boundary` and `pressure` may be null (no walls, no pressure).
template <int D>
FluidStepStats fluid_step(FluidParticles<D>& f, const FluidStepParams<D>& params, const PressureStep<D>& pressure,
                          const FluidBoundary<D>* boundary);

/// The pressure step of the approximate projection on a periodic box
/// (sec. 7.7.1, project_velocity in poisson.h; rho = 1, no smoothing):
/// writes the projection's pressure into f.pressure. Needs params.mls periodic.
template <int D>
PressureStep<D> periodic_projection_step(const MlsOperatorParams<D>& mls, const SolverParams& solver = {});

}  // namespace pbls
