/// @file volume.h
/// @brief The volume (area in 2D) enclosed by a level set's zero set.
///
/// Quadrature: V = sum over the cells c of a lattice of spacing h_v of
///   h_v^D H(-d(x_c) / eps),   d = phi / |grad phi|,   eps = smoothing * h_v,
/// with the smoothed Heaviside H(q) = integral of the kernel
///   delta(q) = 945/512 (1 - 11/3 q^2)(1 - q^2)^3   on [-1, 1],
/// normalised (int delta = 1) and with a vanishing second moment
/// (int q^2 delta = 0). Why the second moment: with an exact distance d and
/// A(s) the area of the level set phi = s, the smoothing changes the volume
/// by int (H(-s/eps) - step(-s)) A(s) ds; H - step is odd, so the even part
/// of A drops out and the odd part A'(0) s + ... leaves
///   -1/2 eps^2 A'(0) int q^2 delta(q) dq + O(eps^4),
/// an O(eps^2) bias proportional to the total curvature unless the second
/// moment is zero (a plain smoothstep overestimates a sphere of radius r by
/// about 0.3 (eps/r)^2 relative). With it the smoothing error is O(eps^4).
/// delta is C2 at +-1, so H is C3 and, spread over 2 eps, its lattice sum
/// converges to the integral quickly (Poisson summation).
/// d = phi / |grad phi| makes the smoothing width a distance even where the
/// advected phi is not one (the first-order distance to the zero set).
///
/// Cells are processed in blocks of 8^D; a block is decided without
/// evaluating its cells when no point's fit can change sign in it: every
/// point whose support meets the block has a quadratic S_j bounded on that
/// support by a_j -+ (|g_j| r + |H_j|_F r^2 / 2), r the largest distance from
/// x_j to the block within its radius. All bounds above zero: outside; all
/// below: inside. Blocks no point reaches: those connected through such
/// blocks to the boundary of the domain are outside (that region surrounds
/// everything the points describe); an enclosed one, such as the empty core
/// of a narrow-band sample, takes the sign of the nearest point's linear
/// extrapolation a_j + g_j . (x - x_j) at its centre. (The nearest-point
/// rule alone fails next to an under-resolved tip, where the nearest points
/// can be inside points: the single vortex at t = 4 gained 1.4% of its area
/// that way.) Single cells of an evaluated block that no support reaches
/// use the nearest-point rule. Nothing outside the level set's bounds grown
/// by the largest kernel radius is counted.
///
/// The result carries its own error indicator: the same sum with twice the
/// cell size. The tests measure the error against exact volumes.
#pragma once

#include "pbls/core/level_set.h"
#include "pbls/core/shapes.h"

namespace pbls {

struct VolumeParams {
  float cell = 0.0f;       ///< quadrature spacing h_v; 0: a quarter of the level set's radius
  float smoothing = 2.0f;  ///< eps / h_v
  bool coarse = true;      ///< also evaluate at 2 h_v (the error indicator)
  /// Every region no point's support reaches is outside, enclosed or not:
  /// right for a level set whose points sample all of its inside, such as a
  /// fluid surface (a particle every h inside the water, kernel radius 2 h),
  /// where an enclosed unsupported region is air or an obstacle wrapped by
  /// the water. Off: the rule above (a narrow band's empty core is inside).
  bool unsupported_outside = false;
};

struct VolumeEstimate {
  double volume = 0.0;
  double coarse_volume = 0.0;  ///< at twice the cell size (0 if not asked)
  double cell = 0.0;
  size_t evaluations = 0;      ///< Dolbow (or sdf) evaluations at the fine spacing
  size_t mixed_blocks = 0, decided_blocks = 0;
  size_t exterior_blocks = 0;  ///< empty blocks connected to the domain boundary (outside)
  /// |volume - coarse_volume|: how much the quadrature itself still moves.
  double indicator() const { return std::abs(volume - coarse_volume); }
};

template <int D>
VolumeEstimate measure_volume(const LevelSet<D>& ls, const VolumeParams& params = {});

/// The same quadrature on an analytic shape's sdf (to test the quadrature
/// alone), over the shape's bounds grown by 4 eps. params.cell must be set.
template <int D>
VolumeEstimate measure_volume(const Shape<D>& shape, const VolumeParams& params);

extern template VolumeEstimate measure_volume(const LevelSet<2>&, const VolumeParams&);
extern template VolumeEstimate measure_volume(const LevelSet<3>&, const VolumeParams&);
extern template VolumeEstimate measure_volume(const Shape<2>&, const VolumeParams&);
extern template VolumeEstimate measure_volume(const Shape<3>&, const VolumeParams&);

}  // namespace pbls
