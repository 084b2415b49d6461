#include "pbls/mesh/sampling.h"

#include "pbls/base/error.h"
#include "pbls/base/rng.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <unordered_map>

namespace pbls {

const char* to_string(SampleKind k) {
  switch (k) {
    case SampleKind::Vertex: return "vertex";
    case SampleKind::Edge: return "edge";
    case SampleKind::FaceInterior: return "face";
    case SampleKind::Offset: return "offset";
    case SampleKind::Band: return "band";
  }
  return "?";
}

void MeshSamples::append(const MeshSamples& o) {
  pos.insert(pos.end(), o.pos.begin(), o.pos.end());
  spacing.insert(spacing.end(), o.spacing.begin(), o.spacing.end());
  kind.insert(kind.end(), o.kind.begin(), o.kind.end());
}

size_t MeshSamples::count(SampleKind k) const { return size_t(std::count(kind.begin(), kind.end(), k)); }

namespace {

// Runs f(begin, end, out) over fixed chunks of [0, n) in parallel and joins
// the outputs in chunk order: the result does not depend on the scheduling.
template <class F>
MeshSamples parallel_chunks(size_t n, size_t chunk, F&& f) {
  const size_t nchunks = (n + chunk - 1) / chunk;
  std::vector<MeshSamples> parts(nchunks);
  tbb::parallel_for(size_t(0), nchunks, [&](size_t c) { f(c * chunk, std::min(n, (c + 1) * chunk), parts[c]); });
  MeshSamples out;
  size_t total = 0;
  for (const auto& p : parts) total += p.size();
  out.pos.reserve(total);
  out.spacing.reserve(total);
  out.kind.reserve(total);
  for (const auto& p : parts) out.append(p);
  return out;
}

// Spacing of the lattice level that h asks for.
double snapped_spacing(const SizingField& sizing, double h) {
  return level_spacing(sizing, sizing.level_of(h));
}

// Adds the sample and its two offsets along the unit normal n.
void add_with_offsets(MeshSamples& out, const Vec3d& p, const Vec3d& n, double s, SampleKind kind,
                      const MeshSamplingParams& params) {
  out.push_back(p.cast<float>(), float(s), kind);
  if (params.offset > 0.0 && n.squaredNorm() > 0.0) {
    const double d = params.offset * s;
    out.push_back((p + d * n).cast<float>(), float(s), SampleKind::Offset);
    out.push_back((p - d * n).cast<float>(), float(s), SampleKind::Offset);
  }
}

struct UniqueEdge {
  uint32_t lo, hi, face;
  uint8_t k;
};

}  // namespace

MeshSamples sample_surface(const TriangleMesh& mesh, const FaceAdjacency& adj, const SizingField& sizing,
                           const MeshSamplingParams& params) {
  const size_t nf = mesh.faces.size(), nv = mesh.vertices.size();
  const double H = sizing.coarse();
  std::vector<Vec3d> fn(nf), vn(nv, Vec3d::Zero());
  for (size_t f = 0; f < nf; ++f) {
    const Vec3d a = mesh.area_vector(f);
    fn[f] = a.norm() > 0.0 ? Vec3d(a.normalized()) : Vec3d::Zero();
    for (int k = 0; k < 3; ++k) {
      const Vec3d e1 = mesh.corner(f, (k + 1) % 3) - mesh.corner(f, k);
      const Vec3d e2 = mesh.corner(f, (k + 2) % 3) - mesh.corner(f, k);
      vn[mesh.faces[f][size_t(k)]] += std::atan2(e1.cross(e2).norm(), e1.dot(e2)) * fn[f];
    }
  }
  for (Vec3d& n : vn)
    if (n.norm() > 0.0) n.normalize();

  // Vertices, thinned in index order (sequential: the outcome of a greedy
  // thinning depends on the order, which must not depend on threads).
  MeshSamples out;
  {
    const double cell = 0.5 * H;  // largest thinning radius
    std::unordered_map<uint64_t, std::vector<uint32_t>> grid;
    auto key = [&](const Vec3d& p, int dx, int dy, int dz) {
      const int64_t x = int64_t(std::floor(p.x() / cell)) + dx, y = int64_t(std::floor(p.y() / cell)) + dy,
                    z = int64_t(std::floor(p.z() / cell)) + dz;
      return splitmix64(uint64_t(x) * 0x9e3779b97f4a7c15ull ^ splitmix64(uint64_t(y) ^ splitmix64(uint64_t(z))));
    };
    std::vector<char> used(nv, 0);
    for (const Face& t : mesh.faces)
      for (uint32_t v : t) used[v] = 1;
    std::vector<double> spacing(nv);
    tbb::parallel_for(size_t(0), nv, [&](size_t v) { spacing[v] = snapped_spacing(sizing, sizing(mesh.vertices[v])); });
    for (uint32_t v = 0; v < nv; ++v) {
      if (!used[v]) continue;
      const Vec3d& p = mesh.vertices[v];
      const double s = spacing[v];
      if (params.thin_vertices) {
        const double r2 = 0.25 * s * s;
        bool near = false;
        for (int dz = -1; dz <= 1 && !near; ++dz)
          for (int dy = -1; dy <= 1 && !near; ++dy)
            for (int dx = -1; dx <= 1 && !near; ++dx) {
              const auto it = grid.find(key(p, dx, dy, dz));
              if (it == grid.end()) continue;
              for (uint32_t u : it->second)
                if ((mesh.vertices[u] - p).squaredNorm() < r2) {
                  near = true;
                  break;
                }
            }
        if (near) continue;
        grid[key(p, 0, 0, 0)].push_back(v);
      }
      add_with_offsets(out, p, vn[v], s, SampleKind::Vertex, params);
    }
  }

  // Edges, each once.
  std::vector<UniqueEdge> edges;
  edges.reserve(3 * nf);
  for (size_t f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = mesh.faces[f][size_t(k)], b = mesh.faces[f][size_t((k + 1) % 3)];
      edges.push_back({std::min(a, b), std::max(a, b), uint32_t(f), uint8_t(k)});
    }
  std::sort(edges.begin(), edges.end(), [](const UniqueEdge& x, const UniqueEdge& y) {
    return x.lo != y.lo ? x.lo < y.lo : (x.hi != y.hi ? x.hi < y.hi : x.face < y.face);
  });
  edges.erase(std::unique(edges.begin(), edges.end(),
                          [](const UniqueEdge& x, const UniqueEdge& y) { return x.lo == y.lo && x.hi == y.hi; }),
              edges.end());
  const double hmin = sizing.finest();
  out.append(parallel_chunks(edges.size(), 2048, [&](size_t b, size_t e, MeshSamples& part) {
    std::vector<double> cum;
    for (size_t i = b; i < e; ++i) {
      const UniqueEdge& ed = edges[i];
      const Vec3d& pa = mesh.vertices[ed.lo];
      const Vec3d& pb = mesh.vertices[ed.hi];
      const double len = (pb - pa).norm();
      if (!(len > 0.0)) continue;
      const int32_t g2 = adj.neighbor[ed.face][ed.k];
      Vec3d n = fn[ed.face] + (g2 >= 0 ? fn[size_t(g2)] : fn[ed.face]);
      if (n.norm() > 0.0) n.normalize();
      // cum[j]: integral of 1/h from pa over the first j of m pieces.
      const int m = sizing.uniform() ? 1 : std::clamp(int(std::ceil(len / (0.5 * hmin))), 1, 4096);
      cum.assign(size_t(m) + 1, 0.0);
      for (int j = 0; j < m; ++j)
        cum[size_t(j) + 1] = cum[size_t(j)] + (len / m) / sizing(pa + (pb - pa) * ((j + 0.5) / m));
      const int pieces = std::max(1, int(std::ceil(cum[size_t(m)] - 1e-9)));
      int j = 0;
      for (int q = 1; q < pieces; ++q) {
        const double target = cum[size_t(m)] * q / pieces;
        while (j + 1 < m && cum[size_t(j) + 1] < target) ++j;
        const double piece = cum[size_t(j) + 1] - cum[size_t(j)];
        const double t = (j + (piece > 0.0 ? (target - cum[size_t(j)]) / piece : 0.0)) / m;
        const Vec3d p = pa + (pb - pa) * t;
        add_with_offsets(part, p, n, snapped_spacing(sizing, sizing(p)), SampleKind::Edge, params);
      }
    }
  }));

  // Face interiors: a quadtree per face in the plane of the face.
  out.append(parallel_chunks(nf, 256, [&](size_t b, size_t e, MeshSamples& part) {
    for (size_t f = b; f < e; ++f) {
      if (fn[f].squaredNorm() == 0.0) continue;
      int k0 = 0;
      double best = -1.0;
      for (int k = 0; k < 3; ++k) {
        const double l = (mesh.corner(f, (k + 1) % 3) - mesh.corner(f, k)).norm();
        if (l > best) best = l, k0 = k;
      }
      const Vec3d p0 = mesh.corner(f, k0), p1 = mesh.corner(f, (k0 + 1) % 3), p2 = mesh.corner(f, (k0 + 2) % 3);
      const Vec3d u = (p1 - p0).normalized(), v = fn[f].cross(u);
      // Corners in the face's frame; the apex projects inside [0, L] because
      // the base is the longest edge.
      const Eigen::Vector2d q[3] = {{0.0, 0.0}, {(p1 - p0).norm(), 0.0}, {(p2 - p0).dot(u), (p2 - p0).dot(v)}};
      auto edge_distance = [&](const Eigen::Vector2d& x, int i) {
        const Eigen::Vector2d d = q[(i + 1) % 3] - q[i];
        const Eigen::Vector2d r = x - q[i];
        return (d.x() * r.y() - d.y() * r.x()) / d.norm();
      };
      auto min_edge_distance = [&](const Eigen::Vector2d& x) {
        return std::min({edge_distance(x, 0), edge_distance(x, 1), edge_distance(x, 2)});
      };
      const int ni = int(std::ceil(q[1].x() / H)), nj = int(std::ceil(q[2].y() / H));
      auto visit = [&](auto&& self, double x0, double y0, double s, int level) -> void {
        const Eigen::Vector2d c(x0 + 0.5 * s, y0 + 0.5 * s);
        const double half_diag = s * 0.7071067811865476;
        const double inside = min_edge_distance(c);
        if (inside < -half_diag) return;
        const Vec3d c3 = p0 + c.x() * u + c.y() * v;
        BoxD cell_box;
        for (int corner = 0; corner < 4; ++corner)
          cell_box.extend(p0 + (x0 + s * (corner & 1)) * u + (y0 + s * (corner >> 1)) * v);
        if (sizing.needs_finer(cell_box.min(), cell_box.max(), level)) {
          const double t = 0.5 * s;
          self(self, x0, y0, t, level + 1);
          self(self, x0 + t, y0, t, level + 1);
          self(self, x0, y0 + t, t, level + 1);
          self(self, x0 + t, y0 + t, t, level + 1);
          return;
        }
        if (inside >= 0.35 * s) add_with_offsets(part, c3, fn[f], s, SampleKind::FaceInterior, params);
      };
      for (int j = 0; j < nj; ++j)
        for (int i = 0; i < ni; ++i) visit(visit, i * H, j * H, H, 0);
    }
  }));
  return out;
}

MeshSamples band_candidates(const TriangleMesh& mesh, const TriangleBvh& bvh, const SizingField& sizing,
                            const MeshSamplingParams& params) {
  const double H = sizing.coarse();
  const double W = params.band * H;
  if (!(params.band > 0.0) || !std::isfinite(params.band)) throw Error("mesh band fill: band must be positive");
  if (!(params.jitter >= 0.0 && params.jitter <= 1.0)) throw Error("mesh band fill: jitter must be in [0, 1]");
  const BoxD box = mesh.bounds();
  const Vec3d origin = box.min() - Vec3d::Constant(W);
  const Vec3d extent = box.sizes() + Vec3d::Constant(2.0 * W);
  Eigen::Matrix<int64_t, 3, 1> n;
  double cells = 1.0;
  for (int k = 0; k < 3; ++k) {
    n[k] = std::max<int64_t>(1, int64_t(std::ceil(extent[k] / H)));
    cells *= double(n[k]);
  }
  if (cells > double(int64_t(1) << 40)) {
    std::ostringstream os;
    os << "mesh band fill: " << cells << " lattice cells at spacing " << H << " is too many";
    throw Error(os.str());
  }
  constexpr int B = 4;
  const Eigen::Matrix<int64_t, 3, 1> nb = (n.array() + (B - 1)) / B;
  const size_t nblocks = size_t(nb[0] * nb[1] * nb[2]);
  const double block_reach = std::sqrt(3.0) * 0.5 * B * H, cell_reach = std::sqrt(3.0) * 0.5 * H;
  const double jitter = params.jitter;
  const uint64_t seed = params.seed;

  return parallel_chunks(nblocks, 64, [&](size_t b0, size_t b1, MeshSamples& part) {
    for (size_t bl = b0; bl < b1; ++bl) {
      const int64_t bx = int64_t(bl) % nb[0], by = (int64_t(bl) / nb[0]) % nb[1], bz = int64_t(bl) / (nb[0] * nb[1]);
      const Vec3d bc = origin + H * Vec3d(double(bx * B) + 0.5 * B, double(by * B) + 0.5 * B, double(bz * B) + 0.5 * B);
      double db = 0.0;
      if (!params.volume) {
        db = std::sqrt(bvh.closest(bc).dist2);
        if (db - block_reach >= W) continue;
      }
      for (int cz = 0; cz < B; ++cz)
        for (int cy = 0; cy < B; ++cy)
          for (int cx = 0; cx < B; ++cx) {
            const int64_t i = bx * B + cx, j = by * B + cy, k = bz * B + cz;
            if (i >= n[0] || j >= n[1] || k >= n[2]) continue;
            const Vec3d cc = origin + H * Vec3d(double(i) + 0.5, double(j) + 0.5, double(k) + 0.5);
            // 1-Lipschitz: no point of this cell can be within W of the mesh.
            if (!params.volume && db - (cc - bc).norm() - cell_reach >= W) continue;
            auto visit = [&](auto&& self, int64_t ci, int64_t cj, int64_t ck, int level) -> void {
              const double s = H / double(int64_t(1) << level);
              const Vec3d lo = origin + s * Vec3d(double(ci), double(cj), double(ck));
              if (sizing.needs_finer(lo, lo + Vec3d::Constant(s), level)) {
                for (int c = 0; c < 8; ++c)
                  self(self, 2 * ci + (c & 1), 2 * cj + ((c >> 1) & 1), 2 * ck + (c >> 2), level + 1);
                return;
              }
              uint64_t key = splitmix64(seed ^ (uint64_t(level) << 58));
              key = splitmix64(key ^ uint64_t(ci));
              key = splitmix64(key ^ uint64_t(cj));
              key = splitmix64(key ^ uint64_t(ck));
              Rng rng(key, 0x6d657368ull);
              Vec3d p;
              for (int a = 0; a < 3; ++a) p[a] = lo[a] + s * (0.5 + jitter * (double(rng.uniform()) - 0.5));
              part.push_back(p.cast<float>(), float(s), SampleKind::Band);
            };
            visit(visit, i, j, k, 0);
          }
    }
  });
}

}  // namespace pbls
