/// @file fluid_surface.h
/// @brief The free surface of a particle fluid as a point-based level set,
/// straight from the particles (no mesh, no grid): what a scene's fluid
/// sequence renders and writes to its point caches (docs/method.md sec. 5.6).
///
/// Each particle stands for one cell of volume h^3 (h the spacing). The
/// smoothed indicator of the fluid is
///   F(x) = h^3 sum_i W(|x - x_i|),  W the Wendland C2 kernel of support
///   R_F = 3 h normalised to unit integral, W(r) = 21 / (2 pi R_F^3)
///   (1 - r/R_F)^4 (4 r/R_F + 1)  (int over the ball of 4 pi r^2 (1-q)^4
///   (4q+1) dr = 2 pi R_F^3 / 21),
/// so int F = N h^3, the fluid's volume, exactly. Inside a uniform lattice
/// F = 1 up to the lattice sum's aliasing (R_F = 3 h, not 2 h: the sum
/// over a cubic lattice then varies by 0.3%, not 3%, and the inversion
/// below, flat near F = 1, turns a 3% excess into points a kernel radius
/// too deep: the zero set moved out by 0.05 h, measured); at a flat face F = 1/2 on the
/// face of the particles' cells (W is even), so {F = 1/2} is the surface.
/// Smoothing a curved body shrinks that level set: to leading order the
/// convolution is the heat flow for a time sigma^2 / 2 (sigma^2 the
/// kernel's variance per axis), which moves a level set inwards by
/// delta = sigma^2 kappa / 2, kappa the sum of the principal curvatures
/// (2 / r on a ball of radius r). For this W, <r^2> = R_F^2 / 5, so
/// sigma^2 = R_F^2 / 15. The builder subtracts delta from the
/// distances (kappa from the MLS fits), which turns the O(h^2 kappa) volume
/// error of the plain threshold into a higher-order one (the tests measure
/// the order).
///
/// Points of the level set: every particle, then the nodes of a lattice of
/// spacing h within `band` of a near-surface particle where F < 1/2 (the
/// outside of the surface). Initial values: the distance d at which the
/// smoothed indicator of a half-space equals F (exact at a flat face,
/// +-R_F beyond the kernel's reach); then the signed distance by
/// marching (thesis sec. 3.2, redistance() in marching.h) from the
/// projected zero set, keeping each point's input sign (the march's own
/// side rule flips regions where a film is thinner than the sampling;
/// fluid_surface.cpp, redistance_keeping_signs), and the curvature
/// correction above. Each point gets
/// a velocity: a particle its own; a lattice node the Wendland-weighted
/// mean of the particles within band + h (for motion blur).
///
/// Balls (docs/fluids.md sec. 7). The indicator's surface loses what is
/// too sparse for F to reach 1/2: one particle alone has F = 21 / (54 pi)
/// = 0.12 at its centre and vanishes; a disordered sheet or spray drops
/// out (up to 9% of the dam break's particles lay outside their own
/// surface, its volume up to 15% below theirs). So the surface is the
/// union of the indicator's and one ball per particle,
///   phi = min(phi_F, min_p |x - x_p| - r_p),
/// which puts every particle's own sample inside by construction (the
/// interpolated surface leaves 4 of the 256 particles of a disordered
/// one-particle sheet just outside, the fits blended from their
/// neighbours'; none of a filament or an isolated particle), then
/// redistanced once more (the min of two distances is not one where the
/// two meet). The radius tapers with how deep the particle already lies in
/// the indicator's surface: r_p = r0 clamp(1 + phi_F(x_p) / (0.1 h), 0, 1),
/// none for a particle 0.1 h or more inside it, the full r0 on or outside
/// it, linear between (no jump as a particle crosses the surface). The
/// taper keeps lattice bodies as the indicator alone makes them: with
/// r0 for every particle, or tapered over h/2, the staircase particles of
/// a ball of radius 5 h stick out of the indicator's smooth surface and it
/// gains 1.6% (+0.3% without balls, +0.5% with this taper); a box of side
/// 8 h ends 0.28% above N h^3 (0.10% below with the taper, 0.32% below
/// without balls). r0 = 0.5 h, not the radius (3 / 4 pi)^(1/3) h =
/// 0.62 h of a ball of the particle's own volume h^3: the level set is
/// sampled at spacing h and interpolated with a kernel radius of 2 h,
/// which fattens a ball under h (measured with the interpolated level set,
/// tests/evolution/test_fluid_surface.cpp: an isolated particle with r0 =
/// 0.62 h encloses 1.48 to 1.76 h^3 depending on its offset from the node
/// lattice, with r0 = 0.5 h 0.75 to 1.08 h^3, mean 0.88). The radius uses
/// the rest volume m / rho0 = h^3, not m / rho_p: water's volume is
/// conserved, and the weakly compressible solver's spray density (down to
/// 0.46 rho0, p = 0 there) is its own artefact.
///
/// Volume correction (docs/fluids.md sec. 7.3). What the steps above
/// enclose still differs from the water's volume N h^3 where the particles
/// are not a lattice: a sheet one or two particles thick is rounded up by
/// the 2 h kernel, a ring of air thinner than the indicator's support
/// (a merge neck) is filled in, and a bottom layer the solver packs denser
/// than the lattice lowers a pool's top face. Measured on the shipped
/// scenes, those leave the volume up to 3.4% off (docs/fluids.md sec. 7.4). The last step offsets the
/// whole level set by one constant c, phi <- phi + c, with
///   V(c) = N h^3,   V(c) the volume measure_volume (volume.h) returns,
/// which is the global volume correction of level-set fluid solvers. The
/// fits reproduce constants, so the Dolbow interpolant moves by exactly c
/// and, phi being a signed distance, the zero set moves by c along its
/// normal: V(c) = V(0) - A c + O(c^2 A kappa), A the area. c is found by
/// secant steps from a trial shift of 0.05 h (the first step is exact to
/// that second-order term; a second is taken when it leaves more than
/// 1e-4 relative), and clamped to +-max_volume_offset h: a frame that
/// would need more is left as far off as the clamp leaves it and says so
/// (FluidVolumeCorrection::clamped). It is global: it cannot put back
/// volume lost in one place from another, so the particles outside their
/// surface and the bodies' count stay the local measures (bench
/// fluid-volume reports both, and the uncorrected volume).
#pragma once

#include "pbls/core/level_set.h"
#include "pbls/evolution/marching.h"

#include <vector>

namespace pbls {

struct FluidSurfaceParams {
  double spacing = 0.0;       ///< particle spacing h (> 0)
  float radius_factor = 2.0f; ///< the level set's kernel radius R, in h
  float band = 4.0f;          ///< how far outside the surface points are placed, in h
  bool curvature_correction = true;  ///< subtract sigma^2 kappa / 2 (see the file comment)
  /// r0, the radius of a particle's own ball in h (0: no balls; file
  /// comment, "Balls", for why 0.5 and not 0.62)
  float ball_radius = 0.5f;
  /// offset the level set so that it encloses N h^3 (file comment, "Volume correction")
  bool volume_correction = true;
  float max_volume_offset = 0.5f;  ///< the largest offset |c| the correction may apply, in h
};

/// What the volume correction did (all volumes from measure_volume at its
/// default cell, half the spacing with the default kernel radius).
struct FluidVolumeCorrection {
  bool applied = false;   ///< false when FluidSurfaceParams::volume_correction is off
  double target = 0.0;    ///< N h^3
  double before = 0.0;    ///< the volume the surface enclosed before the offset
  double after = 0.0;     ///< ... and after it
  double offset = 0.0;    ///< c, added to every value (positive shrinks), in length units
  int evaluations = 0;    ///< volume measurements taken
  bool clamped = false;   ///< |c| hit max_volume_offset h
};

struct FluidSurface {
  LevelSet<3> level_set;  ///< in cell order; input_index() < particles marks a particle
  size_t particles = 0;   ///< the first `particles` input points are the particles, in their order
  RedistanceReport redistance;
  size_t signs_restored = 0;  ///< points whose marched sign was set back to the input's (fluid_surface.cpp)
  FluidVolumeCorrection volume;
};

/// pbls::Error for no particles, a spacing not positive and finite, a
/// non-finite position or velocity (naming the particle), or sizes that
/// differ (velocities may be empty: then every velocity is zero).
FluidSurface build_fluid_surface(const std::vector<Vec3d>& positions, const std::vector<Vec3d>& velocities,
                                 const FluidSurfaceParams& params);

/// The level set's points in the order the builder gave them (particles
/// first), for writing a point cache that rebuilds the same level set.
PointCloud<3> input_order_points(const LevelSet<3>& ls);

}  // namespace pbls
