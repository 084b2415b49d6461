/// @file fluid_validation.h
/// @brief The three validation cases of the incompressible solver
/// (fluid_solver.h, docs/fluids.md sec. 5), shared by `pbls bench fluid-*`
/// and tests/fluids/test_fluid_solver.cpp so the test and the benchmark run
/// the same set-up at different resolutions.
#pragma once

#include "pbls/fluids/fluid_solver.h"

#include <array>
#include <vector>

namespace pbls {

/// A tank of width `height` (2D; 3D: a square footprint of that width)
/// filled to `height` and left at rest under g = 9.81 for `end_time`.
struct HydrostaticResult {
  size_t particles = 0;
  double spacing = 0.0;
  /// RMS over the particles of p - rho g depth, over rho g H, at the end
  /// (depth below the initial surface).
  double pressure_rel_rms = 0.0;
  /// The same restricted to particles deeper than 3 spacings (the free
  /// surface layer, where the SPH density sum is truncated, left out).
  double pressure_rel_rms_interior = 0.0;
  /// RMS speed over sqrt(g H): the largest sampled after t = 1 s, and at the end.
  double rms_velocity_ratio_max = 0.0;
  double rms_velocity_ratio_end = 0.0;
  double surface_drop = 0.0;  ///< (initial - final) mean height of the top layer, in spacings
  FluidStats stats;
};
template <int D>
HydrostaticResult run_hydrostatic_tank(double height, int cells, double end_time, double cfl = 0.25);

/// The 2D Taylor-Green vortex on the periodic unit square: u = U sin(kx)
/// cos(ky), v = -U cos(kx) sin(ky), k = 2 pi, U = 1, nu = U / (k Re) ...
/// here nu = 1 / Re with L = 1. The kinetic energy decays as exp(-4 nu k^2 t).
struct TaylorGreenResult {
  size_t particles = 0;
  double spacing = 0.0, dt = 0.0;
  std::vector<double> times, energy_ratio, exact_ratio;
  /// max over the sample times of |E/E0 - exact| / exact.
  double max_rel_error = 0.0;
  /// (E/E0 - exact) / exact at end_time, signed: the spatial error makes it
  /// positive (too little dissipation), the time error negative, so the
  /// orders are taken from signed values (docs/fluids.md sec. 5).
  double rel_error_end = 0.0;
  double seconds = 0.0;  ///< wall time of the run
  FluidStats stats;
};
/// `cells` particles per side; `max_dt` > 0 fixes the step (else the CFL
/// and viscous bounds choose it).
TaylorGreenResult run_taylor_green(int cells, double reynolds, double end_time, double max_dt = 0.0);

/// The spatial error of the Taylor-Green energy at `cells` per side with
/// the time error taken out: the step is first order in dt, so E(dt) =
/// E_h + c dt + O(dt^2) and 2 E(dt / 2) - E(dt) = E_h + O(dt^2) (Richardson).
/// Returns the signed relative error of that extrapolated energy at
/// end_time, and the two runs in `coarse` and `fine` when given.
double taylor_green_spatial_error(int cells, double reynolds, double end_time, double dt,
                                  TaylorGreenResult* coarse = nullptr, TaylorGreenResult* fine = nullptr);

/// Martin and Moyce (1952): a column of width a and height 2a released at
/// t = 0 against the left wall of a tank 6a long and 3a high (3D: 0.5a deep
/// with walls front and back). The surge front z as Z = z / a at T = t
/// sqrt(2 g / a), three ways (docs/fluids.md sec. 5):
///   - Z: the largest x of any particle plus half a spacing (spray ahead of
///     the front counts);
///   - Z_connected: walking the particles in order of x from the wall, the
///     last one before a gap wider than the kernel support 2h (where the
///     fluid's level set would break), plus half a spacing;
///   - Z_floor: the same over the particles within 2 spacings of the floor
///     only (the leading edge on the floor, what the experiment read).
struct DamBreakResult {
  size_t particles = 0;
  double a = 0.0, spacing = 0.0;
  bool settled = true;
  std::vector<double> T, Z, Z_connected, Z_floor, Z_experiment;
  double max_rel_diff = 0.0;  ///< max over T <= 3.33 of |Z - Z_exp| / Z_exp
  double max_rel_diff_connected = 0.0, max_rel_diff_floor = 0.0;
  double sound_speed = 0.0;
  double seconds = 0.0;
  FluidStats stats;
};
/// The experiment's (T, Z) pairs as the issue quotes them.
const std::vector<std::array<double, 2>>& martin_moyce_data();
/// `settle`: the column starts in its hydrostatic compression (settled(),
/// fluid_validation.cpp); false: on the uncompressed lattice at rho0.
template <int D>
DamBreakResult run_dam_break(double a, int cells_per_a, double cfl = 0.25, double T_end = 3.33, bool settle = true);

extern template HydrostaticResult run_hydrostatic_tank<2>(double, int, double, double);
extern template HydrostaticResult run_hydrostatic_tank<3>(double, int, double, double);
extern template DamBreakResult run_dam_break<2>(double, int, double, double, bool);
extern template DamBreakResult run_dam_break<3>(double, int, double, double, bool);

}  // namespace pbls
