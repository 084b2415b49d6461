/// @file repair.h
/// @brief Checking and repairing a triangle mesh before conversion: degenerate
/// and duplicate faces, orientation, holes and non-manifold edges.
///
/// The conversion decides inside and outside with generalised winding numbers
/// (winding.h), which need outward-facing triangles but not a closed or
/// manifold mesh. Repair therefore fixes orientation and only counts what it
/// cannot fix:
///  1. faces with repeated corners or zero area (twice the area below
///     degenerate_tolerance times the longest edge squared) are dropped;
///     so is the second copy of a face listed twice with the same orientation;
///  2. faces are grouped into patches connected through manifold edges (two
///     faces). Within a patch, two faces agree when they traverse their common
///     edge in opposite directions; a breadth-first walk from the patch's first
///     face flips the faces that disagree (or, if they are the majority, the
///     others), so a patch with a few flipped faces gets exactly those back;
///  3. each patch is turned to face outward: its signed volume
///     sum det(v0 - o, v1 - o, v2 - o) / 6 about its box centre o must be
///     positive (exact for closed patches, whatever o; for a patch with small
///     holes o barely matters);
///  4. nesting, by the even-odd rule: a closed patch lying wholly inside an odd
///     number of other closed patches (winding number about 1 of each at
///     sample vertices) bounds a cavity and is turned to face inward, so a
///     hollow shell stays hollow. A patch only partly inside another (two
///     overlapping parts of a CAD assembly) is left outward: their union is
///     solid, which winding numbers give.
/// Boundary edges (holes) and non-manifold edges are counted and left; a
/// non-orientable patch is reported and left as it is.
#pragma once

#include "pbls/mesh/mesh.h"

namespace pbls {

struct RepairParams {
  double degenerate_tolerance = 1e-12;
  int nesting_samples = 8;  ///< vertices of a patch tested for being inside another
};

/// Repairs `mesh` in place and fills the repair counts of `report`. Throws
/// pbls::Error ("SOURCE: no faces left after dropping N degenerate faces")
/// when nothing remains.
void repair_mesh(TriangleMesh& mesh, MeshReport& report, const RepairParams& params = {});

/// Face adjacency through edges. neighbor[f][k] is the face across edge k of
/// face f (from corner k to corner k + 1), kBoundary for an edge of one face,
/// kNonManifold for an edge shared by three or more.
struct FaceAdjacency {
  static constexpr int32_t kBoundary = -1;
  static constexpr int32_t kNonManifold = -2;
  std::vector<std::array<int32_t, 3>> neighbor;
  size_t boundary_edges = 0;
  size_t non_manifold_edges = 0;
  size_t manifold_edges = 0;
  /// Manifold edges whose two faces traverse them in the same direction.
  size_t inconsistent_edges = 0;
};

FaceAdjacency face_adjacency(const TriangleMesh& mesh);

/// Exact generalised winding number of a subset of faces at q (brute force).
double winding_number_of_faces(const TriangleMesh& mesh, const std::vector<uint32_t>& faces, const Vec3d& q);

}  // namespace pbls
