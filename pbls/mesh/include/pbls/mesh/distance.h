/// @file distance.h
/// @brief Signed distance to a triangle mesh: the exact unsigned distance from
/// the BVH's closest point, and a sign from one of two inside tests.
///
///  - Winding (the default): inside where the fast generalised winding number
///    exceeds 1/2 (winding.h). It needs only outward-facing triangles: holes,
///    non-manifold edges, self-intersections and overlapping parts all get the
///    answer a ray-parity or flood-fill test would give for the intended solid,
///    and on a closed mesh it is exactly 0 or 1 away from the surface. The
///    sign is a property of the point, not of its closest feature, so the
///    sharp-edge failure of thesis sec. 5.1 (fig. 5.2: an offset sample pushed
///    across the other face of an edge) cannot happen.
///  - PseudoNormal (Baerentzen and Aanaes 2005): the sign of (q - c) . n where
///    c is the closest point and n the angle-weighted pseudo-normal of the
///    feature c lies on (face normal, sum of the two face normals of an edge,
///    angle-weighted vertex normal). Exact and O(1) after the closest point,
///    but only for closed, manifold, non-self-intersecting meshes; near a hole
///    or where two parts overlap it is wrong. Kept as an independent oracle for
///    tests and for comparison in the benchmark.
#pragma once

#include "pbls/mesh/bvh.h"
#include "pbls/mesh/winding.h"

namespace pbls {

enum class SignMethod { Winding, PseudoNormal };
const char* to_string(SignMethod m);

class MeshDistance {
 public:
  /// Builds the BVH, the winding-number moments and the pseudo-normals. Keeps
  /// a reference to `mesh`, which must outlive this object.
  explicit MeshDistance(const TriangleMesh& mesh, const WindingParams& winding = {});

  MeshDistance(const MeshDistance&) = delete;
  MeshDistance& operator=(const MeshDistance&) = delete;

  TriangleBvh::Closest closest(const Vec3d& q) const { return bvh_.closest(q); }
  /// With an upper bound on the squared distance (TriangleBvh::closest).
  TriangleBvh::Closest closest(const Vec3d& q, double max_dist2) const { return bvh_.closest(q, max_dist2); }
  double winding_number(const Vec3d& q) const { return winding_(q); }
  /// Inside by the pseudo-normal of the closest feature (closed meshes only).
  bool inside_by_pseudo_normal(const Vec3d& q, const TriangleBvh::Closest& c) const;
  /// Signed distance, negative inside.
  double signed_distance(const Vec3d& q, SignMethod method = SignMethod::Winding) const;

  /// True when every edge is traversed as often in one direction as in the
  /// other (closed, consistently oriented, manifold or not): the winding
  /// number is then an integer off the surface, constant in any region the
  /// surface does not cross, so two points whose segment stays inside one's
  /// empty ball (radius: its distance to the mesh) have the same sign.
  bool integer_winding() const { return integer_winding_; }

  const TriangleMesh& mesh() const { return mesh_; }
  const TriangleBvh& bvh() const { return bvh_; }
  const FastWinding& winding() const { return winding_; }
  /// Unit normal of face f, angle-weighted pseudo-normal of vertex v, and the
  /// (unnormalised) pseudo-normal of edge k of face f.
  const Vec3d& face_normal(size_t f) const { return face_normal_[f]; }
  const Vec3d& vertex_normal(size_t v) const { return vertex_normal_[v]; }
  const Vec3d& edge_normal(size_t f, int k) const { return edge_normal_[3 * f + size_t(k)]; }

 private:
  const TriangleMesh& mesh_;
  TriangleBvh bvh_;
  FastWinding winding_;
  std::vector<Vec3d> face_normal_, vertex_normal_, edge_normal_;
  bool integer_winding_ = false;
};

}  // namespace pbls
