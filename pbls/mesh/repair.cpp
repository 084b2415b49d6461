#include "pbls/mesh/repair.h"

#include "pbls/base/error.h"
#include "pbls/mesh/winding.h"

#include <algorithm>
#include <numbers>
#include <numeric>

namespace pbls {

namespace {

struct EdgeUse {
  uint32_t lo, hi;  // vertex pair, lo < hi
  uint32_t face;
  uint8_t k;        // edge k of the face runs from corner k to corner k + 1
  bool operator<(const EdgeUse& o) const {
    if (lo != o.lo) return lo < o.lo;
    if (hi != o.hi) return hi < o.hi;
    if (face != o.face) return face < o.face;
    return k < o.k;
  }
};

// True when faces f and g traverse their common edge in the same direction,
// i.e. one of them is flipped relative to the other.
bool same_direction(const TriangleMesh& mesh, uint32_t f, int kf, uint32_t g, int kg) {
  return mesh.faces[f][size_t(kf)] == mesh.faces[g][size_t(kg)];
}

void flip(Face& f) { std::swap(f[1], f[2]); }

}  // namespace

FaceAdjacency face_adjacency(const TriangleMesh& mesh) {
  const size_t n = mesh.faces.size();
  std::vector<EdgeUse> uses;
  uses.reserve(3 * n);
  for (size_t f = 0; f < n; ++f)
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = mesh.faces[f][size_t(k)], b = mesh.faces[f][size_t((k + 1) % 3)];
      uses.push_back({std::min(a, b), std::max(a, b), uint32_t(f), uint8_t(k)});
    }
  std::sort(uses.begin(), uses.end());
  FaceAdjacency adj;
  adj.neighbor.assign(n, {FaceAdjacency::kBoundary, FaceAdjacency::kBoundary, FaceAdjacency::kBoundary});
  for (size_t i = 0; i < uses.size();) {
    size_t j = i + 1;
    while (j < uses.size() && uses[j].lo == uses[i].lo && uses[j].hi == uses[i].hi) ++j;
    const size_t count = j - i;
    if (count == 1) {
      ++adj.boundary_edges;
    } else if (count == 2) {
      const EdgeUse& e = uses[i];
      const EdgeUse& g = uses[i + 1];
      adj.neighbor[e.face][e.k] = int32_t(g.face);
      adj.neighbor[g.face][g.k] = int32_t(e.face);
      ++adj.manifold_edges;
      if (same_direction(mesh, e.face, e.k, g.face, g.k)) ++adj.inconsistent_edges;
    } else {
      ++adj.non_manifold_edges;
      for (size_t m = i; m < j; ++m) adj.neighbor[uses[m].face][uses[m].k] = FaceAdjacency::kNonManifold;
    }
    i = j;
  }
  return adj;
}

double winding_number_of_faces(const TriangleMesh& mesh, const std::vector<uint32_t>& faces, const Vec3d& q) {
  double sum = 0.0;
  for (uint32_t f : faces) sum += triangle_solid_angle(mesh.corner(f, 0) - q, mesh.corner(f, 1) - q, mesh.corner(f, 2) - q);
  return sum / (4.0 * std::numbers::pi);
}

void repair_mesh(TriangleMesh& mesh, MeshReport& report, const RepairParams& params) {
  const std::string& what = report.source.empty() ? std::string("mesh") : report.source;

  // 1a. Degenerate faces: repeated corners, or zero area up to rounding.
  {
    std::vector<Face> kept;
    kept.reserve(mesh.faces.size());
    for (size_t f = 0; f < mesh.faces.size(); ++f) {
      const Face& t = mesh.faces[f];
      if (t[0] == t[1] || t[1] == t[2] || t[2] == t[0]) {
        ++report.degenerate_faces;
        continue;
      }
      const Vec3d& a = mesh.vertices[t[0]];
      const Vec3d& b = mesh.vertices[t[1]];
      const Vec3d& c = mesh.vertices[t[2]];
      const double longest2 = std::max({(b - a).squaredNorm(), (c - b).squaredNorm(), (a - c).squaredNorm()});
      if (!((b - a).cross(c - a).norm() > params.degenerate_tolerance * longest2)) {
        ++report.degenerate_faces;
        continue;
      }
      kept.push_back(t);
    }
    mesh.faces.swap(kept);
  }
  // 1b. Second copies of a face with the same orientation: rotate each face so
  // that its smallest index comes first; equal rotated triples are copies.
  {
    std::vector<std::pair<Face, uint32_t>> key(mesh.faces.size());
    for (size_t f = 0; f < mesh.faces.size(); ++f) {
      Face t = mesh.faces[f];
      while (t[0] != std::min({t[0], t[1], t[2]})) t = {t[1], t[2], t[0]};
      key[f] = {t, uint32_t(f)};
    }
    std::sort(key.begin(), key.end());
    std::vector<char> drop(mesh.faces.size(), 0);
    for (size_t i = 1; i < key.size(); ++i)
      if (key[i].first == key[i - 1].first) {
        drop[key[i].second] = 1;
        ++report.duplicate_faces;
      }
    if (report.duplicate_faces) {
      std::vector<Face> kept;
      for (size_t f = 0; f < mesh.faces.size(); ++f)
        if (!drop[f]) kept.push_back(mesh.faces[f]);
      mesh.faces.swap(kept);
    }
  }
  if (mesh.faces.empty())
    throw Error(what + ": no faces left after dropping " + std::to_string(report.degenerate_faces) +
                " degenerate faces");

  // 1c. Vertices no face uses (some left over by the drops above) are
  // removed; the others keep their order, so indices in messages still
  // match the input where the reader kept it.
  {
    std::vector<uint32_t> remap(mesh.vertices.size(), UINT32_MAX);
    for (const Face& t : mesh.faces)
      for (uint32_t v : t) remap[v] = 0;
    std::vector<Vec3d> kept;
    kept.reserve(mesh.vertices.size());
    for (size_t v = 0; v < remap.size(); ++v)
      if (remap[v] == 0) {
        remap[v] = uint32_t(kept.size());
        kept.push_back(mesh.vertices[v]);
      }
    for (Face& t : mesh.faces)
      for (uint32_t& v : t) v = remap[v];
    report.unreferenced_vertices += mesh.vertices.size() - kept.size();
    mesh.vertices.swap(kept);
  }

  // 2. Patches through manifold edges; orientation made consistent in each.
  const size_t n = mesh.faces.size();
  FaceAdjacency adj = face_adjacency(mesh);
  std::vector<uint32_t> patch(n, UINT32_MAX);
  std::vector<std::vector<uint32_t>> patch_faces;
  std::vector<char> flipped(n, 0);
  std::vector<uint32_t> queue;
  for (uint32_t seed = 0; seed < n; ++seed) {
    if (patch[seed] != UINT32_MAX) continue;
    const uint32_t id = uint32_t(patch_faces.size());
    patch_faces.emplace_back();
    std::vector<uint32_t>& members = patch_faces.back();
    bool orientable = true;
    queue.assign(1, seed);
    patch[seed] = id;
    for (size_t qi = 0; qi < queue.size(); ++qi) {
      const uint32_t f = queue[qi];
      members.push_back(f);
      for (int k = 0; k < 3; ++k) {
        const int32_t g = adj.neighbor[f][size_t(k)];
        if (g < 0) continue;
        int kg = 0;
        while (adj.neighbor[size_t(g)][size_t(kg)] != int32_t(f)) ++kg;
        // g must be flipped relative to f exactly when they traverse the
        // edge the same way (in the original orientations).
        const char want = char(flipped[f] ^ char(same_direction(mesh, f, k, uint32_t(g), kg)));
        if (patch[size_t(g)] == UINT32_MAX) {
          patch[size_t(g)] = id;
          flipped[size_t(g)] = want;
          queue.push_back(uint32_t(g));
        } else if (flipped[size_t(g)] != want) {
          orientable = false;
        }
      }
    }
    if (!orientable) {
      ++report.non_orientable_patches;
      for (uint32_t f : members) flipped[f] = 0;
      continue;
    }
    // Flip the minority: both choices are consistent, and step 3 picks outward.
    size_t count = 0;
    for (uint32_t f : members) count += size_t(flipped[f]);
    if (2 * count > members.size())
      for (uint32_t f : members) flipped[f] = char(!flipped[f]);
    for (uint32_t f : members)
      if (flipped[f]) {
        flip(mesh.faces[f]);
        ++report.faces_reoriented;
      }
  }
  const size_t np = patch_faces.size();
  report.patches = np;
  for (auto& members : patch_faces) std::sort(members.begin(), members.end());

  // 3. Each patch faces outward: positive signed volume about its box centre.
  std::vector<BoxD> pbox(np);
  std::vector<char> closed(np, 1);
  for (size_t p = 0; p < np; ++p) {
    for (uint32_t f : patch_faces[p]) {
      for (int k = 0; k < 3; ++k) {
        pbox[p].extend(mesh.corner(f, k));
        if (adj.neighbor[f][size_t(k)] < 0) closed[p] = 0;
      }
    }
    const Vec3d o = pbox[p].center();
    double six_volume = 0.0;
    for (uint32_t f : patch_faces[p])
      six_volume += (mesh.corner(f, 0) - o).dot((mesh.corner(f, 1) - o).cross(mesh.corner(f, 2) - o));
    // A flat or nearly flat open patch has no inside; leave it as it is.
    const double scale = pbox[p].sizes().norm();
    if (six_volume < -1e-9 * scale * scale * scale) {
      for (uint32_t f : patch_faces[p]) flip(mesh.faces[f]);
      ++report.patches_inverted;
    }
  }

  // 4. Cavities by the even-odd rule (header comment). A patch can only be
  // wholly inside another whose box holds its box.
  if (np > 1) {
    std::vector<char> cavity(np, 0);
    for (size_t p = 0; p < np; ++p) {
      if (!closed[p]) continue;
      const auto& members = patch_faces[p];
      const size_t samples = std::min(members.size(), size_t(std::max(1, params.nesting_samples)));
      std::vector<Vec3d> probe(samples);
      for (size_t s = 0; s < samples; ++s) probe[s] = mesh.corner(members[s * members.size() / samples], 0);
      std::vector<int> depth(samples, 0);
      for (size_t q = 0; q < np; ++q) {
        if (q == p || !closed[q] || !pbox[q].contains(pbox[p])) continue;
        for (size_t s = 0; s < samples; ++s)
          depth[s] += winding_number_of_faces(mesh, patch_faces[q], probe[s]) > 0.5 ? 1 : 0;
      }
      const bool all_same = std::all_of(depth.begin(), depth.end(), [&](int d) { return d == depth[0]; });
      if (all_same && depth[0] % 2 == 1) cavity[p] = 1;
    }
    for (size_t p = 0; p < np; ++p)
      if (cavity[p]) {
        for (uint32_t f : patch_faces[p]) flip(mesh.faces[f]);
        ++report.cavities;
      }
  }

  report.boundary_edges = adj.boundary_edges;
  report.non_manifold_edges = adj.non_manifold_edges;
  report.triangles = mesh.faces.size();
}

}  // namespace pbls
