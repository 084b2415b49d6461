#include "pbls/mesh/bvh.h"

#include "pbls/base/error.h"

#include <algorithm>
#include <numeric>

namespace pbls {

namespace {

// Closest point on segment [a, b]; t = 0 for a zero-length segment.
Vec3d closest_on_segment(const Vec3d& p, const Vec3d& a, const Vec3d& b) {
  const Vec3d ab = b - a;
  const double len2 = ab.squaredNorm();
  if (!(len2 > 0.0)) return a;
  const double t = std::clamp((p - a).dot(ab) / len2, 0.0, 1.0);
  return a + t * ab;
}

}  // namespace

TrianglePoint closest_point_on_triangle(const Vec3d& p, const Vec3d& a, const Vec3d& b, const Vec3d& c) {
  const Vec3d ab = b - a, ac = c - a, ap = p - a;
  // A triangle with (numerically) no area has no interior: take the nearest
  // of its edges. The bound is far below any triangle repair keeps.
  const double cross2 = ab.cross(ac).squaredNorm();
  const double scale2 = std::max({ab.squaredNorm(), ac.squaredNorm(), (c - b).squaredNorm()});
  if (!(cross2 > 1e-30 * scale2 * scale2)) {
    const Vec3d e[3] = {closest_on_segment(p, a, b), closest_on_segment(p, b, c), closest_on_segment(p, c, a)};
    int best = 0;
    for (int k = 1; k < 3; ++k)
      if ((e[k] - p).squaredNorm() < (e[best] - p).squaredNorm()) best = k;
    return {e[best], TriangleFeature(int(TriangleFeature::Edge0) + best)};
  }
  // Voronoi regions of the corners, then of the edges, else the interior
  // (Ericson 2005, sec. 5.1.5); d1..d6 are the projections of p - corner
  // onto the two edge vectors from a.
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0.0 && d2 <= 0.0) return {a, TriangleFeature::Vertex0};
  const Vec3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0.0 && d4 <= d3) return {b, TriangleFeature::Vertex1};
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) return {a + (d1 / (d1 - d3)) * ab, TriangleFeature::Edge0};
  const Vec3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0.0 && d5 <= d6) return {c, TriangleFeature::Vertex2};
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) return {a + (d2 / (d2 - d6)) * ac, TriangleFeature::Edge2};
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0)
    return {b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b), TriangleFeature::Edge1};
  const double inv = 1.0 / (va + vb + vc);
  return {a + ab * (vb * inv) + ac * (vc * inv), TriangleFeature::Interior};
}

TriangleBvh::TriangleBvh(const TriangleMesh& mesh, int leaf_size) {
  const size_t n = mesh.faces.size();
  if (n == 0) throw Error("triangle BVH: the mesh has no faces");
  if (n >= size_t(UINT32_MAX) / 2) throw Error("triangle BVH: too many faces");
  leaf_size = std::max(1, leaf_size);
  std::vector<Vec3d> centroid(n);
  for (size_t f = 0; f < n; ++f) centroid[f] = (mesh.corner(f, 0) + mesh.corner(f, 1) + mesh.corner(f, 2)) / 3.0;
  std::vector<uint32_t> order(n);
  std::iota(order.begin(), order.end(), 0u);
  nodes_.reserve(2 * n / size_t(leaf_size) + 2);

  // Recursion depth is the tree depth, ceil(log2(n / leaf_size)) by the
  // median split: at most 32.
  auto build = [&](auto&& self, uint32_t begin, uint32_t end, int depth) -> void {
    depth_ = std::max(depth_, depth);
    const uint32_t idx = uint32_t(nodes_.size());
    nodes_.emplace_back();
    BoxD box, cbox;
    for (uint32_t i = begin; i < end; ++i) {
      const uint32_t f = order[i];
      for (int k = 0; k < 3; ++k) box.extend(mesh.corner(f, k));
      cbox.extend(centroid[f]);
    }
    nodes_[idx].lo = box.min();
    nodes_[idx].hi = box.max();
    nodes_[idx].begin = begin;
    nodes_[idx].end = end;
    if (end - begin <= uint32_t(leaf_size)) return;
    int axis = 0;
    cbox.sizes().maxCoeff(&axis);
    const uint32_t mid = begin + (end - begin) / 2;
    // Ties in the centroid coordinate are broken by face index, so the split
    // (and the whole tree) is a function of the mesh alone.
    std::nth_element(order.begin() + begin, order.begin() + mid, order.begin() + end, [&](uint32_t x, uint32_t y) {
      const double cx = centroid[x][axis], cy = centroid[y][axis];
      return cx < cy || (cx == cy && x < y);
    });
    self(self, begin, mid, depth + 1);
    nodes_[idx].right = uint32_t(nodes_.size());
    self(self, mid, end, depth + 1);
  };
  build(build, 0, uint32_t(n), 0);

  face_ = order;
  tri_.resize(3 * n);
  for (size_t t = 0; t < n; ++t)
    for (int k = 0; k < 3; ++k) tri_[3 * t + size_t(k)] = mesh.corner(order[t], k);
}

TriangleBvh::Closest TriangleBvh::closest(const Vec3d& q, double max_dist2) const {
  Closest best;
  best.dist2 = max_dist2;
  struct Item {
    uint32_t node;
    double d2;
  };
  Item stack[2 * 64 + 2];  // each level adds one entry net; depth <= 64
  int sp = 0;
  stack[sp++] = {0, box_distance2(q, nodes_[0].lo, nodes_[0].hi)};
  while (sp > 0) {
    const Item it = stack[--sp];
    if (it.d2 >= best.dist2) continue;
    const Node& node = nodes_[it.node];
    if (node.leaf()) {
      for (uint32_t t = node.begin; t < node.end; ++t) {
        const TrianglePoint tp = closest_point_on_triangle(q, a(t), b(t), c(t));
        const double d2 = (tp.point - q).squaredNorm();
        if (d2 < best.dist2) {
          best.dist2 = d2;
          best.point = tp.point;
          best.face = face_[t];
          best.feature = tp.feature;
        }
      }
      continue;
    }
    const uint32_t l = it.node + 1, r = node.right;
    const double dl = box_distance2(q, nodes_[l].lo, nodes_[l].hi);
    const double dr = box_distance2(q, nodes_[r].lo, nodes_[r].hi);
    // Push the farther child first so the nearer one is searched first.
    if (dl <= dr) {
      if (dr < best.dist2) stack[sp++] = {r, dr};
      if (dl < best.dist2) stack[sp++] = {l, dl};
    } else {
      if (dl < best.dist2) stack[sp++] = {l, dl};
      if (dr < best.dist2) stack[sp++] = {r, dr};
    }
  }
  if (!(best.dist2 < max_dist2)) best = Closest{};
  return best;
}

}  // namespace pbls
