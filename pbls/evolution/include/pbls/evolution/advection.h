/// @file advection.h
/// @brief Deformation by advection (thesis sec. 4.1): the points move with
/// the flow, the near-interface copies P move with them, and the distance
/// field is rebuilt by marching out from P (sec. 3.2).
///
/// State: volume points (a band about the interface, each with a value) and
/// the surface samples P (positions on the zero set with outward normals).
/// A step moves every volume point along its trajectory and every sample of
/// P together with its normal (dn/dt = -J^T n, velocity_field.h), by the
/// chosen Runge-Kutta scheme. In the Lagrangian frame phi is constant along
/// trajectories (phi_t + u . grad phi = 0 is d phi / dt = 0), so values ride
/// with their points unchanged between rebuilds.
///
/// Surface upkeep, every surface_interval steps (carry mode): P is resampled
/// (resampling.h); samples are never moved, only dropped where they clump
/// and added at Hermite midpoints of holes.
///
/// Field rebuild, every rebuild_interval steps (0, the default: only when a
/// level set is asked for in carry mode, every step in regenerate mode), and
/// always before level_set() returns:
///  1. the volume points are resampled against P (one to two per h^3 cell
///     of the band of half-width b about P);
///  2. distances are marched out from P to every volume point;
///  3. (regenerate mode) the thesis' recipe: the new points are fitted and P
///     is made afresh by copying and projecting the near-interface points.
/// In carry mode nothing flows from the field back into P, so how often the
/// field is rebuilt changes the cost, not the interface.
///
/// Why two modes. Regenerating P projects it onto the MLS zero set at every
/// rebuild, so each rebuild re-applies the reconstruction's error and makes
/// it permanent. On smooth shapes that costs little (about 6e-6 of a
/// sphere's volume per rebuild at R / r = 0.13), but across a sheet thinner
/// than about the spacing h the fits of a distance are biased (with R = 2h,
/// a slab of thickness w = 0.6 h gets faces 0.1 h further out, one of
/// w <= 0.4 h faces 0.1 h to 0.2 h further in and all but vanishes; from w = h
/// on the bias is below 0.003 h), and in Enright's test near t = T/2 much of
/// the surface is such a sheet: rebuilt every step, the sheets thicken step
/// after step
/// (measured: +28% of the volume by t = 1.5 and +47% by t = 3 at h = 0.01).
/// The cause is the kink of a distance on the medial axis, w/2 from each
/// face of a sheet (or gap) of width w: for w < 2R the quadratic fits at the
/// faces straddle it, and a parabola through a V (sheet) lies below it near
/// the faces, through a ridge (gap) above, so sheets thicken and gaps widen
/// by a fixed fraction of h per rebuild even with no flow at all (measured at
/// h = 0.04, w = h: +0.04 h per face and rebuild for a sheet, +0.05 h for a
/// gap; w = 2h: +0.002 h); on a sphere the re-projection drifts by O(h^4)
/// per rebuild (tests/evolution/test_regenerate.cpp).
/// Carrying P keeps the interface as exactly transported samples; the volume
/// points and their fits are only a reconstruction of it, rebuilt each time
/// and never fed back into P. What the fits cannot resolve at one moment is
/// still in P and reappears in the field when the flow thickens it again
/// (measured: 1e-5 of the volume at t = 3, same h).
///
/// Time integration error: the schemes are of order 1, 3 and 4 in dt on the
/// trajectories; marching and resampling introduce no time error.
#pragma once

#include "pbls/evolution/marching.h"
#include "pbls/evolution/resampling.h"
#include "pbls/evolution/velocity_field.h"

#include <string>

namespace pbls {

enum class SurfaceMode {
  Carry,       ///< P persists, moved with the flow and resampled (default)
  Regenerate,  ///< P re-projected from the rebuilt field at every rebuild (thesis sec. 4.1)
};
SurfaceMode parse_surface_mode(const std::string& name);  ///< "carry", "regenerate"
const char* to_string(SurfaceMode m);

struct AdvectionParams {
  Integrator integrator = Integrator::Rk4;
  float spacing = 0.0f;          ///< target volume point spacing h near the interface (> 0)
  float radius = 0.0f;           ///< kernel radius R; 0: 2 h
  float band = 0.0f;             ///< band half-width b; 0: 3 R
  float surface_spacing = 0.0f;  ///< target spacing s of P; 0: h / 2
  int rebuild_interval = 0;      ///< steps between field rebuilds; 0: on demand (carry), every step (regenerate)
  int surface_interval = 1;      ///< steps between resamplings of P (carry mode, >= 1)
  SurfaceMode surface = SurfaceMode::Carry;
  bool resample = true;          ///< resample P (carry mode) and the volume points at rebuilds
  FitParams fit;
  ProjectionParams projection;
  uint64_t seed = 1;             ///< jitter of inserted volume points

  /// Throws pbls::Error naming the first bad parameter.
  void validate() const;
};

struct AdvectionStats {
  size_t steps = 0, rebuilds = 0;
  size_t surface_inserted = 0, surface_removed = 0;
  size_t band_inserted = 0, band_removed = 0;
  size_t projection_failed = 0;   ///< copies dropped by regenerate-mode projections
  size_t unconnected_total = 0;   ///< summed over rebuilds (see MarchReport)
  size_t isolated_total = 0;
  MarchReport last_march;
  SurfaceResampleReport last_surface;
  BandResampleReport last_band;
};

template <int D>
class Advector {
 public:
  /// Starts from a level set with (approximate) distance values: P is made
  /// by projection (sec. 3.2), resampled (samples it inserts are projected
  /// onto the initial field too) and the field rebuilt once.
  Advector(const LevelSet<D>& initial, VelocityFieldPtr<D> field, const AdvectionParams& params, double t0 = 0.0);

  /// One step of length dt (> 0, finite) from time(); resamples P and
  /// rebuilds the field when due.
  void step(double dt);
  /// Steps of at most max_dt until time() == t (t >= time()).
  void advance_to(double t, double max_dt);
  /// Resample the volume points and march now (regenerate mode: and
  /// re-project P).
  void rebuild();

  double time() const { return time_; }
  const SurfaceSamples<D>& surface() const { return P_; }
  /// The volume points and their current values (marched at the last
  /// rebuild, carried since).
  const PointCloud<D>& points() const { return cloud_; }
  /// Whether the field was rebuilt since the last step.
  bool fresh() const { return since_rebuild_ == 0; }
  /// The current level set: rebuilds the field if a step came since the last
  /// rebuild, then sorts and fits the points (O(n) fits).
  LevelSet<D> level_set();
  const AdvectionParams& params() const { return params_; }
  const AdvectionStats& stats() const { return stats_; }
  float radius() const { return R_; }

 private:
  void march();
  void resample_surface_now();
  LevelSet<D> fit() const;

  VelocityFieldPtr<D> field_;
  AdvectionParams params_;
  float h_ = 0, R_ = 0, b_ = 0, s_ = 0;
  double time_ = 0.0;
  size_t since_rebuild_ = 0, since_surface_ = 0;
  PointCloud<D> cloud_;
  SurfaceSamples<D> P_;
  AdvectionStats stats_;
};

/// A level set rebuilt from surface samples alone, at any spacing h: volume
/// points in every lattice cell of the band of half-width `band` (0: 3R)
/// about P (resample_band on an empty cloud), distances marched from P, fits
/// with kernel radius R = `radius` (0: 2h). In carry mode this reconstructs
/// the advected interface at a resolution other than the run's, e.g. finer
/// to resolve sheets thinner than the run's spacing.
template <int D>
LevelSet<D> level_set_from_surface(const SurfaceSamples<D>& P, float spacing, float radius = 0.0f, float band = 0.0f,
                                   const FitParams& fit = {}, uint64_t seed = 1);

extern template LevelSet<2> level_set_from_surface(const SurfaceSamples<2>&, float, float, float, const FitParams&,
                                                   uint64_t);
extern template LevelSet<3> level_set_from_surface(const SurfaceSamples<3>&, float, float, float, const FitParams&,
                                                   uint64_t);
extern template class Advector<2>;
extern template class Advector<3>;

}  // namespace pbls
