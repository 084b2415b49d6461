// Repair of what real meshes get wrong: each case gives the stated repair or
// the stated count, and the inside test still holds afterwards.
#include "mesh_test_util.h"

#include "pbls/base/error.h"
#include "pbls/mesh/generate.h"
#include "pbls/mesh/repair.h"
#include "pbls/mesh/winding.h"

#include <doctest/doctest.h>

#include <cmath>
#include <numbers>

using namespace pbls;

namespace {

MeshReport repaired(TriangleMesh& m) {
  MeshReport rep;
  rep.source = "test mesh";
  repair_mesh(m, rep);
  return rep;
}

double six_volume(const TriangleMesh& m) {
  double v = 0.0;
  for (size_t f = 0; f < m.num_faces(); ++f) v += m.corner(f, 0).dot(m.corner(f, 1).cross(m.corner(f, 2)));
  return v;
}

}  // namespace

TEST_CASE("repair: degenerate faces are dropped and counted") {
  TriangleMesh m = make_box_mesh(Vec3d(0, 0, 0), Vec3d(1, 1, 1), 2);
  const size_t faces = m.num_faces();
  m.faces.push_back({0, 0, 1});  // repeated corner
  // Three collinear vertices along the x axis at y = z = 0, all on the box.
  uint32_t a = UINT32_MAX, b = UINT32_MAX, c = UINT32_MAX;
  for (uint32_t v = 0; v < m.num_vertices(); ++v) {
    const Vec3d& p = m.vertices[v];
    if (p.y() == 0 && p.z() == 0) (p.x() == 0 ? a : p.x() == 0.5 ? b : c) = v;
  }
  REQUIRE(c != UINT32_MAX);
  m.faces.push_back({a, b, c});  // zero area
  const MeshReport rep = repaired(m);
  CHECK(rep.degenerate_faces == 2);
  CHECK(m.num_faces() == faces);
  CHECK(rep.closed());
  CHECK(winding_number_brute_force(m, Vec3d(0.5, 0.5, 0.5)) == doctest::Approx(1.0));
}

TEST_CASE("repair: flipped faces are re-oriented to agree with their neighbours") {
  TriangleMesh m = make_box_mesh(Vec3d(-1, -1, -1), Vec3d(1, 1, 1), 4);
  const TriangleMesh original = m;
  const size_t flipped[] = {0, 7, 30, 31, 95};
  for (size_t f : flipped) std::swap(m.faces[f][1], m.faces[f][2]);
  CHECK(face_adjacency(m).inconsistent_edges > 0);
  const MeshReport rep = repaired(m);
  CHECK(rep.faces_reoriented == std::size(flipped));
  CHECK(rep.patches_inverted == 0);
  CHECK(face_adjacency(m).inconsistent_edges == 0);
  CHECK(m.faces == original.faces);
  CHECK(winding_number_brute_force(m, Vec3d(0.1, -0.2, 0.3)) == doctest::Approx(1.0));
}

TEST_CASE("repair: an inside-out mesh is turned outward by its signed volume") {
  TriangleMesh m = make_torus_mesh(Vec3d(1, 2, 3), 1.0, 0.3, 24, 12);
  for (Face& f : m.faces) std::swap(f[1], f[2]);
  CHECK(winding_number_brute_force(m, Vec3d(2, 2, 3)) == doctest::Approx(-1.0));
  const MeshReport rep = repaired(m);
  CHECK(rep.patches_inverted == 1);
  CHECK(rep.faces_reoriented == 0);
  CHECK(six_volume(m) > 0.0);
  CHECK(winding_number_brute_force(m, Vec3d(2, 2, 3)) == doctest::Approx(1.0));
}

TEST_CASE("repair: a hole is counted, not closed, and winding numbers still see the inside") {
  // 6 x 6 grid per side; the hole removes the 2 x 2 centre quads of the top.
  TriangleMesh m = make_box_with_hole(Vec3d(0, 0, 0), Vec3d(1, 1, 1), 6, 1.0 / 6.0 + 1e-9);
  const MeshReport rep = repaired(m);
  CHECK(rep.boundary_edges == 8);
  CHECK_FALSE(rep.closed());
  CHECK(rep.patches_inverted == 0);
  CHECK(winding_number_brute_force(m, Vec3d(0.5, 0.5, 0.3)) > 0.9);
  CHECK(winding_number_brute_force(m, Vec3d(0.5, 0.5, 1.5)) < 0.1);
  bool noted = false;
  for (const auto& n : rep.notes()) noted = noted || n.find("8 boundary edges") == 0;
  CHECK(noted);
}

TEST_CASE("repair: a non-manifold edge is reported") {
  TriangleMesh m = make_box_mesh(Vec3d(0, 0, 0), Vec3d(1, 1, 1), 1);
  // A fin hanging from the box edge between vertices of face 0.
  const uint32_t a = m.faces[0][0], b = m.faces[0][1];
  m.vertices.push_back(0.5 * (m.vertices[a] + m.vertices[b]) + Vec3d(0.3, -0.7, 0.2));
  m.faces.push_back({a, b, uint32_t(m.num_vertices() - 1)});
  const MeshReport rep = repaired(m);
  CHECK(rep.non_manifold_edges == 1);
  CHECK(rep.boundary_edges == 2);
}

TEST_CASE("repair: a shell inside another is a cavity, overlapping parts stay solid") {
  TriangleMesh nested = make_sphere_mesh(Vec3d(0, 0, 0), 1.0, 6);
  const TriangleMesh inner = make_sphere_mesh(Vec3d(0.1, 0, 0), 0.5, 6);
  const uint32_t off = uint32_t(nested.num_vertices());
  nested.vertices.insert(nested.vertices.end(), inner.vertices.begin(), inner.vertices.end());
  for (Face f : inner.faces) nested.faces.push_back({f[0] + off, f[1] + off, f[2] + off});
  MeshReport rep = repaired(nested);
  CHECK(rep.patches == 2);
  CHECK(rep.cavities == 1);
  CHECK(winding_number_brute_force(nested, Vec3d(0.1, 0, 0)) == doctest::Approx(0.0).epsilon(1e-9));
  CHECK(winding_number_brute_force(nested, Vec3d(0, 0.8, 0)) == doctest::Approx(1.0));

  // This one's box lies inside the big sphere's box, but the sphere pokes out.
  TriangleMesh overlap = make_sphere_mesh(Vec3d(0, 0, 0), 1.0, 6);
  const TriangleMesh other = make_sphere_mesh(Vec3d(0.6, 0.6, 0.6), 0.3, 6);
  const uint32_t off2 = uint32_t(overlap.num_vertices());
  overlap.vertices.insert(overlap.vertices.end(), other.vertices.begin(), other.vertices.end());
  for (Face f : other.faces) overlap.faces.push_back({f[0] + off2, f[1] + off2, f[2] + off2});
  rep = repaired(overlap);
  CHECK(rep.cavities == 0);
  CHECK(winding_number_brute_force(overlap, Vec3d(0.49, 0.49, 0.49)) > 1.5);  // inside both
}

TEST_CASE("repair: a face listed twice is dropped once") {
  TriangleMesh m = make_box_mesh(Vec3d(0, 0, 0), Vec3d(1, 1, 1), 1);
  m.faces.push_back(m.faces[3]);
  m.faces.push_back({m.faces[5][1], m.faces[5][2], m.faces[5][0]});  // same face, rotated
  const MeshReport rep = repaired(m);
  CHECK(rep.duplicate_faces == 2);
  CHECK(m.num_faces() == 12);
  CHECK(rep.closed());
}

TEST_CASE("repair: a Moebius strip is reported as non-orientable") {
  TriangleMesh m;
  const int n = 24;
  for (int i = 0; i < n; ++i) {
    const double t = 2.0 * std::numbers::pi * i / n;
    for (int s = -1; s <= 1; s += 2) {
      const double r = 1.0 + 0.25 * s * std::cos(t / 2);
      m.vertices.push_back(Vec3d(r * std::cos(t), r * std::sin(t), 0.25 * s * std::sin(t / 2)));
    }
  }
  for (int i = 0; i < n; ++i) {
    const uint32_t a = uint32_t(2 * i), b = a + 1;
    // The last quad joins the strip to its start with a half twist.
    const uint32_t c = i + 1 < n ? a + 2 : 1, d = i + 1 < n ? a + 3 : 0;
    m.faces.push_back({a, b, d});
    m.faces.push_back({a, d, c});
  }
  const MeshReport rep = repaired(m);
  CHECK(rep.non_orientable_patches == 1);
}

TEST_CASE("repair: nothing left after dropping degenerate faces is an error") {
  TriangleMesh m;
  m.vertices = {Vec3d(0, 0, 0), Vec3d(1, 0, 0), Vec3d(2, 0, 0)};
  m.faces = {{0, 1, 2}};
  MeshReport rep;
  rep.source = "flat.off";
  CHECK_THROWS_WITH_AS(repair_mesh(m, rep), "flat.off: no faces left after dropping 1 degenerate faces", Error);
}
