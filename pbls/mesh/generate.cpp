#include "pbls/mesh/generate.h"

#include "pbls/base/error.h"

#include <cmath>
#include <map>
#include <numbers>

namespace pbls {

TriangleMesh make_box_mesh(const Vec3d& lo, const Vec3d& hi, int n) {
  if (n < 1) throw Error("box mesh: n must be at least 1");
  TriangleMesh m;
  // Vertices are keyed by their integer lattice coordinates, so the sides
  // share their rims exactly.
  std::map<std::array<int, 3>, uint32_t> index;
  auto vertex = [&](std::array<int, 3> c) {
    auto [it, inserted] = index.try_emplace(c, uint32_t(m.vertices.size()));
    if (inserted) {
      Vec3d p;
      for (int k = 0; k < 3; ++k) p[k] = lo[k] + (hi[k] - lo[k]) * double(c[size_t(k)]) / n;
      m.vertices.push_back(p);
    }
    return it->second;
  };
  // Side (axis a, at 0 or n): u and v axes chosen so that u x v points out.
  for (int a = 0; a < 3; ++a) {
    for (int side = 0; side < 2; ++side) {
      int u = (a + 1) % 3, v = (a + 2) % 3;
      if (side == 0) std::swap(u, v);
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
          auto at = [&](int di, int dj) {
            std::array<int, 3> c{};
            c[size_t(a)] = side * n;
            c[size_t(u)] = i + di;
            c[size_t(v)] = j + dj;
            return vertex(c);
          };
          const uint32_t p00 = at(0, 0), p10 = at(1, 0), p11 = at(1, 1), p01 = at(0, 1);
          m.faces.push_back({p00, p10, p11});
          m.faces.push_back({p00, p11, p01});
        }
    }
  }
  return m;
}

TriangleMesh make_torus_mesh(const Vec3d& center, double major, double minor, int nu, int nv,
                             MeshShading* normals) {
  if (nu < 3 || nv < 3) throw Error("torus mesh: need at least 3 segments each way");
  TriangleMesh m;
  std::vector<Vec3f> vertex_normals;
  for (int i = 0; i < nu; ++i) {
    const double t = 2.0 * std::numbers::pi * i / nu;
    for (int j = 0; j < nv; ++j) {
      const double s = 2.0 * std::numbers::pi * j / nv;
      const double q = major + minor * std::cos(s);
      m.vertices.push_back(center + Vec3d(q * std::cos(t), q * std::sin(t), minor * std::sin(s)));
      if (normals)
        vertex_normals.emplace_back(float(std::cos(t) * std::cos(s)), float(std::sin(t) * std::cos(s)),
                                    float(std::sin(s)));
    }
  }
  auto id = [&](int i, int j) { return uint32_t(((i + nu) % nu) * nv + (j + nv) % nv); };
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) {
      m.faces.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      m.faces.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  if (normals) {
    *normals = MeshShading{};
    for (const Face& f : m.faces)
      for (uint32_t v : f) normals->normals.push_back(vertex_normals[v]);
  }
  return m;
}

TriangleMesh make_sphere_mesh(const Vec3d& center, double radius, int n) {
  TriangleMesh m = make_box_mesh(Vec3d::Constant(-1.0), Vec3d::Constant(1.0), n);
  for (Vec3d& v : m.vertices) v = center + radius * v.normalized();
  return m;
}

TriangleMesh make_box_with_hole(const Vec3d& lo, const Vec3d& hi, int n, double hole) {
  TriangleMesh box = make_box_mesh(lo, hi, n);
  const Vec3d c = 0.5 * (lo + hi);
  TriangleMesh m;
  m.vertices = box.vertices;
  for (size_t f = 0; f < box.faces.size(); ++f) {
    const Vec3d g = (box.corner(f, 0) + box.corner(f, 1) + box.corner(f, 2)) / 3.0;
    const bool top = std::abs(box.corner(f, 0).z() - hi.z()) < 1e-12 && std::abs(box.corner(f, 1).z() - hi.z()) < 1e-12 &&
                     std::abs(box.corner(f, 2).z() - hi.z()) < 1e-12;
    if (top && std::abs(g.x() - c.x()) < hole && std::abs(g.y() - c.y()) < hole) continue;
    m.faces.push_back(box.faces[f]);
  }
  return m;
}

}  // namespace pbls
