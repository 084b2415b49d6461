// The triangle BVH's closest point against brute force, and the Voronoi
// regions of the point-triangle test.
#include "mesh_test_util.h"
#include "test_skip.h"

#include "pbls/mesh/bvh.h"
#include "pbls/mesh/generate.h"
#include "pbls/base/rng.h"

#include <doctest/doctest.h>

using namespace pbls;

namespace {

// Nearest point over every face, with the same point-triangle routine, so the
// squared distances must agree exactly.
double brute_force_dist2(const TriangleMesh& m, const Vec3d& q) {
  double best = std::numeric_limits<double>::infinity();
  for (size_t f = 0; f < m.num_faces(); ++f) {
    const TrianglePoint tp = closest_point_on_triangle(q, m.corner(f, 0), m.corner(f, 1), m.corner(f, 2));
    best = std::min(best, (tp.point - q).squaredNorm());
  }
  return best;
}

void check_against_brute_force(const TriangleMesh& m, int queries, uint64_t seed) {
  const TriangleBvh bvh(m);
  const BoxD box = m.bounds();
  Rng rng(seed);
  int mismatches = 0;
  for (int i = 0; i < queries; ++i) {
    Vec3d q;
    if (i % 2 == 0) {  // anywhere in the box grown by half its size
      for (int k = 0; k < 3; ++k)
        q[k] = box.min()[k] + box.sizes()[k] * (2.0 * rng.uniform_double() - 0.5);
    } else {  // near the surface: a vertex moved by up to 2% of the box
      q = m.vertices[rng.next_u32() % m.num_vertices()];
      for (int k = 0; k < 3; ++k) q[k] += 0.02 * box.sizes().norm() * (rng.uniform_double() - 0.5);
    }
    const TriangleBvh::Closest c = bvh.closest(q);
    const double brute = brute_force_dist2(m, q);
    if (c.dist2 != brute) ++mismatches;
    // The reported point and face are consistent with the distance.
    CHECK((c.point - q).squaredNorm() == doctest::Approx(c.dist2).epsilon(1e-12));
    const TrianglePoint tp = closest_point_on_triangle(q, m.corner(c.face, 0), m.corner(c.face, 1), m.corner(c.face, 2));
    CHECK((tp.point - q).squaredNorm() == c.dist2);
  }
  CHECK(mismatches == 0);
}

}  // namespace

TEST_CASE("BVH: closest point equals brute force on random queries (generated meshes)") {
  check_against_brute_force(make_torus_mesh(Vec3d(0.2, -0.1, 0.3), 1.0, 0.3, 40, 16), 1000, 1);
  check_against_brute_force(make_box_mesh(Vec3d(-1, -2, -3), Vec3d(1, 2, 3), 5), 1000, 2);
  check_against_brute_force(make_sphere_mesh(Vec3d::Zero(), 1.0, 20), 500, 3);
}

TEST_CASE("BVH: closest point equals brute force on a CGAL mesh") {
  const auto path = mesh_test::cgal_mesh("elephant.off");
  PBLS_REQUIRE_INPUT(path, mesh_test::missing_cgal_mesh("elephant.off"));
  check_against_brute_force(load_mesh(*path), 500, 3);
}

TEST_CASE("BVH: the point-triangle test names the feature of every Voronoi region") {
  const Vec3d a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
  struct Case {
    Vec3d q, point;
    TriangleFeature feature;
  };
  const Case cases[] = {
      {{0.2, 0.2, 1.0}, {0.2, 0.2, 0.0}, TriangleFeature::Interior},
      {{-1, -1, 0.5}, a, TriangleFeature::Vertex0},
      {{2, -0.5, 0}, b, TriangleFeature::Vertex1},
      {{-0.5, 2, -1}, c, TriangleFeature::Vertex2},
      {{0.5, -1, 0.3}, {0.5, 0, 0}, TriangleFeature::Edge0},
      {{1, 1, 0}, {0.5, 0.5, 0}, TriangleFeature::Edge1},
      {{-2, 0.25, 0}, {0, 0.25, 0}, TriangleFeature::Edge2},
  };
  for (const Case& k : cases) {
    const TrianglePoint tp = closest_point_on_triangle(k.q, a, b, c);
    CHECK(tp.feature == k.feature);
    CHECK((tp.point - k.point).norm() < 1e-15);
  }
  // A triangle with no area has no interior: the nearest of its edges.
  const TrianglePoint flat = closest_point_on_triangle(Vec3d(0.5, 1, 0), a, b, Vec3d(2, 0, 0));
  CHECK(flat.point.allFinite());
  CHECK((flat.point - Vec3d(0.5, 0, 0)).norm() < 1e-15);
}

TEST_CASE("BVH: the tree is balanced and holds every triangle once") {
  const TriangleMesh m = make_torus_mesh(Vec3d::Zero(), 1.0, 0.3, 64, 32);  // 4096 triangles
  const TriangleBvh bvh(m, 4);
  CHECK(bvh.depth() == 10);  // ceil(log2(4096 / 4))
  std::vector<int> seen(m.num_faces(), 0);
  for (size_t t = 0; t < bvh.num_triangles(); ++t) ++seen[bvh.face(t)];
  CHECK(std::all_of(seen.begin(), seen.end(), [](int s) { return s == 1; }));
  for (const auto& n : bvh.nodes())
    for (uint32_t t = n.begin; t < n.end; ++t)
      for (const Vec3d& v : {bvh.a(t), bvh.b(t), bvh.c(t)})
        CHECK(((v.array() >= n.lo.array()).all() && (v.array() <= n.hi.array()).all()));
}
