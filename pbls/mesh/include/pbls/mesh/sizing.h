/// @file sizing.h
/// @brief The local sample spacing h(x) of a mesh conversion (thesis sec. 2.3:
/// extra points, and smaller kernels, where more resolution is wanted).
///
/// A quadratic MLS fit of radius R smooths a sharp edge over a width of the
/// order of R and flattens curvature radii below a few R. The spacing is
/// therefore refined from the coarse spacing H down to H / 2^levels near
///  - feature edges: dihedral angle above sharp_angle, and (optionally) the
///    boundary edges of holes, where the inside test's jump lives;
///  - curved regions: at each vertex, the largest principal curvature kappa_v
///    of an osculating-quadric fit to the vertices within curvature_radius
///    (the finest kernel radius by default, so noise and tessellation below
///    the scale the level set can resolve average out), or, where a vertex
///    has too few neighbours for the fit (coarse meshes), the largest over its
///    smooth edges of theta_e / |c_f - c_g| (the turn of the normal across the
///    edge over the distance between the two face centroids); it asks for
///    h <= curvature_spacing / kappa_v.
/// Each such place is a source (p_i, h_i); the spacing anywhere is
///   h(x) = min(H, min_i (h_i + grading |x - p_i|)),
/// which is continuous and grading-Lipschitz, so the refined regions fade
/// out smoothly into space and along the surface, and neighbouring sample
/// regions differ by one level at most when grading <= 1.
/// Edge sources are points along the feature edges every h_min / 2; sources
/// are then merged to one per cell of size h_min / 2 (the smallest h wins),
/// so distances to features are over-estimated by at most about h_min / 2.
#pragma once

#include "pbls/mesh/repair.h"

#include <unordered_map>

namespace pbls {

/// Defaults chosen by the zero-set error (mesh_accuracy.h) at equal point
/// budgets (1e5 and 4e5 points) on fandisk, armadillo and bunny: one level of
/// refinement beat none by 1.1x to 2.4x in the largest error and two levels
/// by up to 1.5x (two levels coarsen the rest of the surface too much). The
/// grading keeps coarse kernels off the features: a point at distance D from
/// a feature has radius F (h_min + grading D), short of the feature once
/// D > F h_min / (1 - F grading), for all D beyond a few h_min when
/// grading = 1 / (2F) with the default F = 2.
struct SizingParams {
  double spacing = 0.0;            ///< coarse spacing H (> 0)
  int levels = 1;                  ///< finest spacing H / 2^levels; 0 is uniform
  double sharp_angle_deg = 30.0;   ///< dihedral angle (between face normals) of a feature edge
  bool refine_boundaries = true;   ///< treat boundary and non-manifold edges as features
  double curvature_spacing = 0.5;  ///< h <= this times the radius of curvature; 0 disables
  double curvature_radius = 0.0;   ///< scale of the curvature fit; 0: twice the finest spacing
  double grading = 0.25;           ///< growth of h per unit distance from a source
};

struct SizingStats {
  size_t feature_edges = 0;    ///< sharp (plus boundary and non-manifold, if refined)
  size_t curved_vertices = 0;  ///< vertices asking for h < H by curvature
  size_t sources = 0;
};

class SizingField {
 public:
  SizingField() = default;
  /// Throws pbls::Error for a non-positive spacing, levels outside [0, 8] or
  /// a grading outside (0, 4].
  SizingField(const TriangleMesh& mesh, const FaceAdjacency& adjacency, const SizingParams& params);

  /// h(x) in [finest(), coarse()].
  double operator()(const Vec3d& x) const;
  /// The smallest h over the box [lo, hi]: min(H, min_i h_i + grading *
  /// dist(p_i, box)), exact for the source set; what the sampling octrees
  /// test to decide whether a cell needs a finer level.
  double min_over_box(const Vec3d& lo, const Vec3d& hi) const;
  /// Whether the box needs a lattice finer than `level`: some h in it is
  /// below the spacing that level_of() rounds to level + 1. Stops at the
  /// first source that shows it.
  bool needs_finer(const Vec3d& lo, const Vec3d& hi, int level) const;
  /// No source: h is H everywhere.
  bool uniform() const { return cells_.empty(); }
  double coarse() const { return coarse_; }
  double finest() const { return finest_; }
  double grading() const { return params_.grading; }
  int levels() const { return params_.levels; }
  /// Level of a spacing: the smallest l with coarse / 2^l <= h, i.e. the
  /// finest lattice that h still allows, clamped to [0, levels].
  int level_of(double h) const;
  const SizingStats& stats() const { return stats_; }

 private:
  struct Source {
    Vec3d p;
    double h;
  };
  // Smallest h over the box, or as soon as it is found below stop_below.
  double scan_box(const Vec3d& lo, const Vec3d& hi, double stop_below) const;
  uint64_t cell_key(const Eigen::Vector3i& c) const;
  Eigen::Vector3i cell_of(const Vec3d& x) const;

  SizingParams params_;
  double coarse_ = 0.0, finest_ = 0.0;
  double cell_ = 1.0;  // hash cell: the largest reach of a source, (H - h_min) / grading
  Vec3d origin_ = Vec3d::Zero();
  struct Cell {
    uint32_t begin, end;  // range in sources_
    double hmin;          // smallest h of its sources
  };
  std::vector<Source> sources_;  // sorted by cell
  std::unordered_map<uint64_t, Cell> cells_;
  SizingStats stats_;
};

}  // namespace pbls
