/// @file bvh.h
/// @brief Bounding volume hierarchy over a mesh's triangles: exact closest
/// points, and the node structure that fast winding numbers (winding.h) sum over.
///
/// Build: top-down, each node split at the median centroid along the longest
/// axis of its centroids' box, down to leaves of at most `leaf_size`
/// triangles. Median splits give a balanced tree (depth log2(n / leaf_size)),
/// which the winding-number hierarchy wants; for closest-point queries on
/// meshes the surface-area heuristic gains little, since queries lie near the
/// surface and visit few leaves either way. Nodes are stored depth first: the
/// left child of node i is i + 1. Every node's triangles are one contiguous
/// range of the BVH's triangle order.
///
/// Closest point: depth-first, nearer child first, pruning a node whose box
/// is no nearer than the best triangle so far; the point on each triangle is
/// found by the Voronoi-region test of Ericson, "Real-Time Collision
/// Detection" (2005) sec. 5.1.5, which also names the feature (vertex, edge,
/// interior) the point lies on. Queries are read-only and thread safe; the
/// result does not depend on the thread that asks.
#pragma once

#include "pbls/mesh/mesh.h"

#include <limits>

namespace pbls {

/// Where on a triangle a closest point lies. Edge k runs from corner k to
/// corner k + 1 (mod 3).
enum class TriangleFeature : uint8_t { Interior, Vertex0, Vertex1, Vertex2, Edge0, Edge1, Edge2 };

struct TrianglePoint {
  Vec3d point;
  TriangleFeature feature = TriangleFeature::Interior;
};

/// Closest point to p on the triangle (a, b, c); degenerate triangles are
/// handled (the point is then on an edge or a vertex).
TrianglePoint closest_point_on_triangle(const Vec3d& p, const Vec3d& a, const Vec3d& b, const Vec3d& c);

class TriangleBvh {
 public:
  struct Node {
    Vec3d lo, hi;            ///< box of the node's triangles
    uint32_t begin = 0;      ///< triangle range [begin, end) in BVH order
    uint32_t end = 0;
    uint32_t right = 0;      ///< right child (left child is this + 1); 0 for a leaf
    bool leaf() const { return right == 0; }
  };

  struct Closest {
    double dist2 = std::numeric_limits<double>::infinity();
    Vec3d point = Vec3d::Zero();
    uint32_t face = 0;  ///< index in the mesh
    TriangleFeature feature = TriangleFeature::Interior;
    double distance() const { return std::sqrt(dist2); }
  };

  TriangleBvh() = default;
  /// Throws pbls::Error for an empty mesh. Keeps no reference to `mesh`.
  explicit TriangleBvh(const TriangleMesh& mesh, int leaf_size = 4);

  /// Closest point of the mesh to q. Among equally near triangles the first
  /// one met in traversal order wins, so the answer is deterministic.
  /// Triangles at max_dist2 or farther are not looked at: given an upper
  /// bound on the distance (a neighbour's distance plus the gap to it, say)
  /// the search prunes from the start; if nothing lies within it, dist2 is
  /// infinite. A bound never changes a result that lies within it.
  Closest closest(const Vec3d& q, double max_dist2 = std::numeric_limits<double>::infinity()) const;

  const std::vector<Node>& nodes() const { return nodes_; }
  size_t num_triangles() const { return face_.size(); }
  /// Mesh face of the t-th triangle in BVH order, and its corners.
  uint32_t face(size_t t) const { return face_[t]; }
  const Vec3d& a(size_t t) const { return tri_[3 * t]; }
  const Vec3d& b(size_t t) const { return tri_[3 * t + 1]; }
  const Vec3d& c(size_t t) const { return tri_[3 * t + 2]; }
  int depth() const { return depth_; }

 private:
  std::vector<Node> nodes_;
  std::vector<uint32_t> face_;
  std::vector<Vec3d> tri_;  // three corners per triangle, in BVH order
  int depth_ = 0;
};

/// Squared distance from q to the box [lo, hi] (0 inside).
inline double box_distance2(const Vec3d& q, const Vec3d& lo, const Vec3d& hi) {
  double d2 = 0.0;
  for (int k = 0; k < 3; ++k) {
    const double e = q[k] < lo[k] ? lo[k] - q[k] : (q[k] > hi[k] ? q[k] - hi[k] : 0.0);
    d2 += e * e;
  }
  return d2;
}

}  // namespace pbls
