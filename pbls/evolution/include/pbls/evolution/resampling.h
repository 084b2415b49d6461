/// @file resampling.h
/// @brief Keeping the point density of an advected level set (our design;
/// the thesis, sec. 4.1, leaves it open).
///
/// A flow stretches the interface in some places and compresses it in
/// others. Two sets are resampled, both against the surface samples P:
///
/// Surface samples P (resample_surface), target spacing s:
///  - removal: a sample with a same-side sample (normals at less than 90
///    degrees) closer than remove_factor * s that has priority over it is
///    dropped. Priority: older generation first, then lower index. Samples
///    carried exactly by the flow are therefore the last to go.
///  - insertion: where two same-side samples p, q (normals within 60
///    degrees) at distance d > insert_factor * s have an empty diametral ball
///    (no sample within 0.95 d / 2 of their midpoint: a long Gabriel edge,
///    i.e. a hole), a sample is added at the Hermite midpoint
///      m = (p + q)/2 - 1/4 [((m0 - p) . n_p) n_p + ((m0 - q) . n_q) n_q],
///    m0 = (p + q)/2, with normal (n_p + n_q)/|n_p + n_q|. This is the mean
///    of the chord midpoint and its Phong projection (Boubekeur and Alexa
///    2008) onto the two tangent planes; on a circle of radius r it is
///    exact to O(r theta^4) for the half angle theta, where the chord
///    midpoint is off by r theta^2 / 2. A midpoint within remove_factor * s
///    of a sample or of an earlier accepted midpoint is skipped (else the
///    next removal would take it out again). A few passes fill larger holes.
///  What it conserves: every existing sample's position and normal, bit for
///  bit (no smoothing, no projection); the surface they sample, up to the
///  Hermite interpolation error at inserted samples, O(s^4 kappa^3) (tests:
///  1e-7 on a circle where the chord midpoint is 6.5e-5 off). It does not
///  conserve the number of samples, nor exactly the area they represent, and
///  an inserted sample's error is carried with it: where a flow compresses
///  the surface normal to itself and then reverses, that error grows with
///  the reverse stretch (Enright's test, h = 0.01: carried samples 3e-4 off
///  the sphere at t = 3, against 7e-6 for RK4 at dt = 0.01 without
///  resampling).
///
/// Volume points (resample_band), target spacing h, band half-width b: a
/// global lattice of cells of size h; the band is the set of cells met by
/// the segments p + t n, |t| <= b, through every surface sample. A band cell
/// with no point receives one at its jittered centre (jitter from a stream
/// keyed by the cell, so the result is the same for any thread count); a
/// cell with more than max_per_cell points keeps the first max_per_cell (in
/// cloud order); points in no band cell are dropped. It conserves nothing of
/// the values: the caller marches new distances from P. It keeps one to
/// max_per_cell points per h^3 cell of the band.
#pragma once

#include "pbls/evolution/surface_samples.h"

namespace pbls {

struct SurfaceResampleParams {
  float spacing = 0.0f;        ///< target sample spacing s (> 0)
  float insert_factor = 1.5f;  ///< holes: Gabriel edges longer than this times s
  float remove_factor = 0.5f;  ///< clumps: same-side samples closer than this times s
  int passes = 3;              ///< insertion passes
};

struct SurfaceResampleReport {
  size_t before = 0, inserted = 0, removed = 0, after = 0;
};

/// Resamples P in place; inserted samples get `generation`.
template <int D>
SurfaceResampleReport resample_surface(SurfaceSamples<D>& P, const SurfaceResampleParams& params,
                                       uint32_t generation);

struct BandResampleParams {
  float spacing = 0.0f;  ///< lattice cell size h (> 0)
  float band = 0.0f;     ///< band half-width b (> 0)
  int max_per_cell = 2;
  uint64_t seed = 1;
};

struct BandResampleReport {
  size_t before = 0, inserted = 0, removed_far = 0, removed_clumped = 0, after = 0, band_cells = 0;
};

/// Resamples the volume points of `cloud` in place against P. Inserted
/// points get value 0 (to be marched), the default radius if the cloud has
/// per-point radii (`radius`), and zero velocity if it carries velocities.
template <int D>
BandResampleReport resample_band(PointCloud<D>& cloud, const SurfaceSamples<D>& P, const BandResampleParams& params,
                                 float radius);

extern template SurfaceResampleReport resample_surface(SurfaceSamples<2>&, const SurfaceResampleParams&, uint32_t);
extern template SurfaceResampleReport resample_surface(SurfaceSamples<3>&, const SurfaceResampleParams&, uint32_t);
extern template BandResampleReport resample_band(PointCloud<2>&, const SurfaceSamples<2>&, const BandResampleParams&,
                                                 float);
extern template BandResampleReport resample_band(PointCloud<3>&, const SurfaceSamples<3>&, const BandResampleParams&,
                                                 float);

}  // namespace pbls
