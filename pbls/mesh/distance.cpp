#include "pbls/mesh/distance.h"

#include "pbls/mesh/repair.h"

#include <algorithm>
#include <cmath>

namespace pbls {

const char* to_string(SignMethod m) {
  switch (m) {
    case SignMethod::Winding: return "winding";
    case SignMethod::PseudoNormal: return "pseudonormal";
  }
  return "?";
}

MeshDistance::MeshDistance(const TriangleMesh& mesh, const WindingParams& winding)
    : mesh_(mesh), bvh_(mesh), winding_(bvh_, winding) {
  const size_t nf = mesh.faces.size();
  face_normal_.resize(nf);
  vertex_normal_.assign(mesh.vertices.size(), Vec3d::Zero());
  edge_normal_.resize(3 * nf);
  for (size_t f = 0; f < nf; ++f) {
    const Vec3d a = mesh.area_vector(f);
    const double len = a.norm();
    face_normal_[f] = len > 0.0 ? Vec3d(a / len) : Vec3d::Zero();
    // Angle-weighted vertex pseudo-normal (Baerentzen and Aanaes 2005, eq. 3).
    for (int k = 0; k < 3; ++k) {
      const Vec3d e1 = mesh.corner(f, (k + 1) % 3) - mesh.corner(f, k);
      const Vec3d e2 = mesh.corner(f, (k + 2) % 3) - mesh.corner(f, k);
      const double angle = std::atan2(e1.cross(e2).norm(), e1.dot(e2));
      vertex_normal_[mesh.faces[f][size_t(k)]] += angle * face_normal_[f];
    }
  }
  for (Vec3d& n : vertex_normal_) {
    const double len = n.norm();
    if (len > 0.0) n /= len;
  }
  // Net traversal count of every undirected edge (+1 from the lower vertex
  // index to the higher, -1 back): all zero for a closed 2-cycle.
  std::vector<std::pair<uint64_t, int>> uses;
  uses.reserve(3 * nf);
  for (const Face& t : mesh.faces)
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = t[size_t(k)], b = t[size_t((k + 1) % 3)];
      uses.push_back({(uint64_t(std::min(a, b)) << 32) | std::max(a, b), a < b ? 1 : -1});
    }
  std::sort(uses.begin(), uses.end());
  integer_winding_ = true;
  for (size_t i = 0; i < uses.size() && integer_winding_;) {
    int net = 0;
    size_t j = i;
    for (; j < uses.size() && uses[j].first == uses[i].first; ++j) net += uses[j].second;
    integer_winding_ = net == 0;
    i = j;
  }
  const FaceAdjacency adj = face_adjacency(mesh);
  for (size_t f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) {
      const int32_t g = adj.neighbor[f][size_t(k)];
      edge_normal_[3 * f + size_t(k)] = face_normal_[f] + (g >= 0 ? face_normal_[size_t(g)] : face_normal_[f]);
    }
}

bool MeshDistance::inside_by_pseudo_normal(const Vec3d& q, const TriangleBvh::Closest& c) const {
  const Face& t = mesh_.faces[c.face];
  Vec3d n = face_normal_[c.face];
  switch (c.feature) {
    case TriangleFeature::Interior: break;
    case TriangleFeature::Vertex0: n = vertex_normal_[t[0]]; break;
    case TriangleFeature::Vertex1: n = vertex_normal_[t[1]]; break;
    case TriangleFeature::Vertex2: n = vertex_normal_[t[2]]; break;
    case TriangleFeature::Edge0: n = edge_normal(c.face, 0); break;
    case TriangleFeature::Edge1: n = edge_normal(c.face, 1); break;
    case TriangleFeature::Edge2: n = edge_normal(c.face, 2); break;
  }
  return (q - c.point).dot(n) < 0.0;
}

double MeshDistance::signed_distance(const Vec3d& q, SignMethod method) const {
  const TriangleBvh::Closest c = bvh_.closest(q);
  const double d = c.distance();
  if (d == 0.0) return 0.0;
  const bool inside = method == SignMethod::Winding ? winding_(q) > 0.5 : inside_by_pseudo_normal(q, c);
  return inside ? -d : d;
}

}  // namespace pbls
