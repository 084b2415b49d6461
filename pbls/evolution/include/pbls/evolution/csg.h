/// @file csg.h
/// @brief Boolean operations on two point-based level sets (thesis sec. 4.2).
///
/// The result's points are the union of both point sets. Each point takes
///   union:        min(own, other)
///   intersection: max(own, other)
///   difference:   a minus b, max(a, -b)
/// of its own value and the other set's estimate at its position: the
/// Dolbow interpolant (eq. 2.9) where the other set's support reaches.
/// Where it does not (a narrow-band sample has no points deep inside or far
/// outside), the other set's value is extrapolated from its nearest point's
/// fit to first order, a_j + g_j . (x - x_j): its sign says whether the
/// point is inside the other shape (right for the empty core of a band
/// sample, as long as the nearest point's gradient points away from the
/// core), and its magnitude is a first-order distance that re-marching then
/// replaces. Such points are counted.
///
/// min and max of two distances are exact outside a union and inside an
/// intersection, and only bounds elsewhere (at the crease, and inside a
/// union); re-marching (marching.h, on by default) makes the result a
/// distance again. The crease is rounded at the scale of the kernel radius,
/// as the thesis notes (fig. 4.2).
///
/// Kernel radii: each point keeps its own set's radius (per-point radii are
/// stored when the two sets' radii differ); the result's default radius is
/// the larger one.
#pragma once

#include "pbls/evolution/marching.h"
#include "pbls/core/shapes.h"

namespace pbls {

struct CsgParams {
  bool remarch = true;
  /// Trimming (needs remarch): a point that lay within keep_band of its own
  /// set's surface (|own value| <= keep_band) but ends farther than
  /// keep_band from the result's surface is dropped, e.g. a band point of a
  /// buried deep inside b by a union. Points that were already farther
  /// than keep_band in their own set (a volume fill) are kept, so each
  /// operand's fill survives. Without trimming, repeated operations
  /// accumulate every operand's band (the point count, and the cost of
  /// tracing and of every later step, only grows). The zero set is not
  /// changed: the points dropped are more than keep_band >= R from it, out
  /// of reach of every kernel that touches it. 0: keep every point.
  float keep_band = 0.0f;
  ProjectionParams projection;
};

struct CsgReport {
  size_t points_a = 0, points_b = 0;
  size_t a_outside_b = 0;  ///< points of a that b's support does not reach (extrapolated)
  size_t b_outside_a = 0;
  bool remarched = false;
  size_t trimmed = 0;  ///< points dropped by keep_band
  RedistanceReport redistance;
};

/// pbls::Error if either set is empty.
template <int D>
LevelSet<D> csg(const LevelSet<D>& a, const LevelSet<D>& b, CsgOp op, const CsgParams& params = {},
                CsgReport* report = nullptr);

/// The other set's value at x as described above; *extrapolated (if given)
/// says whether its support missed x.
template <int D>
float value_or_extrapolate(const LevelSet<D>& ls, const Vec<D>& x, bool* extrapolated = nullptr);

extern template LevelSet<2> csg(const LevelSet<2>&, const LevelSet<2>&, CsgOp, const CsgParams&, CsgReport*);
extern template LevelSet<3> csg(const LevelSet<3>&, const LevelSet<3>&, CsgOp, const CsgParams&, CsgReport*);
extern template float value_or_extrapolate(const LevelSet<2>&, const Vec<2>&, bool*);
extern template float value_or_extrapolate(const LevelSet<3>&, const Vec<3>&, bool*);

}  // namespace pbls
