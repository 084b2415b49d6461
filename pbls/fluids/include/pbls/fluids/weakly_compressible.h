/// @file weakly_compressible.h
/// @brief The weakly compressible particle fluid of thesis sec. 7.6 and its
/// standing water column experiment.
///
/// Eq. 7.7 to 7.10:
///   x_t   = u                        (the stepper's advection)
///   u_t   = -(1/rho) grad p + g      (7.8)
///   rho_t = -rho div u               (7.9)
///   p     = c^2 (rho - rho0)         (7.10)
/// with div u and grad p from the MLS operators (poisson.h). The pressure
/// step below advances, in this order, with the velocity u the stepper
/// hands it (already pushed by g):
///   rho <- rho (1 - dt div u)        forward Euler of 7.9
///   p   <- EOS(rho)
///   u   <- u - dt grad p / rho
/// Tait's equation, as SPH codes use it (Monaghan 1994; Becker and Teschner
/// 2007), is the alternative EOS: p = B ((rho / rho0)^gamma - 1), B = c^2
/// rho0 / gamma, which has the same slope c^2 at rho0 and stiffens under
/// compression. c is the "artificial incompressibility factor": the speed
/// of sound; density varies by about (u / c)^2 (and by g H / c^2 under a
/// column of height H), so c ~ 10 u_max keeps it near 1%.
/// Stability: dt <= C h / c (acoustic CFL) and dt <= C sqrt(h / |g|).
#pragma once

#include "pbls/fluids/stepper.h"

#include <string>

namespace pbls {

struct EquationOfState {
  enum class Kind { Linear, Tait } kind = Kind::Linear;
  double rest_density = 1000.0;  ///< rho0
  double sound_speed = 10.0;     ///< c
  double gamma = 7.0;            ///< Tait exponent
  double pressure(double rho) const;
  /// dp / drho at rho (c^2 for the linear EOS; c^2 (rho / rho0)^(gamma - 1) for Tait's).
  double slope(double rho) const;
  /// Throws pbls::Error for non-positive or non-finite parameters.
  void check() const;
};

/// The pressure step of eq. 7.8 to 7.10 above. Throws pbls::Error naming
/// the particle whose density became non-positive or non-finite (the
/// expansion dt div u reached 1).
template <int D>
PressureStep<D> weakly_compressible_step(const EquationOfState& eos);

/// The thesis' standing column (sec. 7.6): a 2D column of water of width
/// W and height H at rest in a box open at the top, under gravity.
struct StandingColumnParams {
  double width = 0.5, height = 1.0;  ///< W, H (metres)
  double spacing = 1.0 / 20;         ///< lattice spacing h: particles at ((i + 1/2) h, (j + 1/2) h)
  double jitter = 0.25;              ///< each moved by up to +-jitter h per axis (unorganised points)
  double radius_over_h = 2.5;        ///< kernel radius R = radius_over_h h for every particle
  double max_widening = 1.6;         ///< adaptive widening cap (poisson.h)
  EquationOfState eos;
  double gravity = 9.81;
  double viscosity = 0.0;            ///< kinematic, m^2/s
  double cfl = 0.25;                 ///< dt = cfl min(h / c, sqrt(h / g))
  BoxWalls<2>::Mode walls = BoxWalls<2>::Mode::Reflection;
  double restitution = 0.0;          ///< collision walls
  /// false (the thesis): rho = rho0 everywhere at t = 0, so p = 0 and
  /// nothing holds the column up in the first step. true: density set so
  /// that the EOS gives the hydrostatic p = rho0 g (H - y).
  bool hydrostatic_start = false;
  double end_time = 1.0;
  double sample_interval = 0.05;
  uint64_t seed = 7;
};

struct ColumnSample {
  double time = 0.0;
  double rms_velocity = 0.0;      ///< sqrt(mean |u|^2) over the particles
  double max_velocity = 0.0;
  double top = 0.0;               ///< highest particle's y
  double mean_height = 0.0;       ///< 2 * mean y: the height of a uniform column with the same centroid
  double density_error_max = 0.0; ///< max |rho / rho0 - 1|
};

struct StandingColumnResult {
  std::vector<ColumnSample> samples;  ///< at t = 0, sample_interval, ... while the run lasted
  double dt = 0.0;
  int steps = 0;
  size_t particles = 0;
  double seconds = 0.0;               ///< wall time of the run
  double seconds_per_step = 0.0;
  int max_widened = 0;                ///< most widened particles in one step
  bool failed = false;                ///< the run stopped with an error before end_time
  double failure_time = 0.0;
  std::string failure;                ///< the error's message
  FluidParticles<2> final_state;      ///< the last valid state
};

/// Runs the column to end_time (or until a step throws: then `failed`,
/// the message and the time are recorded and the run stops there; bad
/// parameters throw).
StandingColumnResult run_standing_column(const StandingColumnParams& params);

}  // namespace pbls
