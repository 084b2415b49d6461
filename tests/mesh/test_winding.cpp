// Generalised winding numbers: exact on closed meshes, 1/2 on a hole's plane,
// and the hierarchical evaluation against the brute-force sum.
#include "mesh_test_util.h"
#include "test_skip.h"

#include "pbls/mesh/generate.h"
#include "pbls/base/rng.h"
#include "pbls/mesh/winding.h"

#include <doctest/doctest.h>

using namespace pbls;

TEST_CASE("winding: a closed mesh gives 1 inside and 0 outside") {
  const TriangleMesh torus = make_torus_mesh(Vec3d::Zero(), 1.0, 0.4, 48, 24);
  const TriangleMesh box = make_box_mesh(Vec3d(-1, -1, -1), Vec3d(1, 1, 1), 3);
  const TriangleBvh tb(torus), bb(box);
  const FastWinding ft(tb), fb(bb);
  struct Probe {
    const TriangleMesh* mesh;
    const FastWinding* fast;
    Vec3d q;
    double expected;
  };
  const Probe probes[] = {
      {&torus, &ft, {1, 0, 0}, 1.0},      {&torus, &ft, {0, -1.2, 0.1}, 1.0}, {&torus, &ft, {0, 0, 0}, 0.0},
      {&torus, &ft, {0, 0, 0.5}, 0.0},    {&torus, &ft, {3, 2, 1}, 0.0},      {&torus, &ft, {1.0, 0, 0.38}, 1.0},
      {&box, &fb, {0, 0, 0}, 1.0},        {&box, &fb, {0.99, -0.99, 0.99}, 1.0}, {&box, &fb, {1.01, 0, 0}, 0.0},
      {&box, &fb, {50, -20, 3}, 0.0},
  };
  for (const Probe& p : probes) {
    // Exact up to round-off: each closed surface sums to 4 pi or 0.
    CHECK(winding_number_brute_force(*p.mesh, p.q) == doctest::Approx(p.expected).epsilon(1e-9));
    // Default order 2, beta = 1.5: about 2e-2 at worst (winding.h).
    CHECK(std::abs((*p.fast)(p.q) - p.expected) < 5e-2);
  }
}

TEST_CASE("winding: about 1/2 on the plane of a hole") {
  // The 5 closed sides subtend a half sphere from any point of the top plane
  // inside the hole; the remaining top faces lie in that plane and add 0.
  const TriangleMesh m = make_box_with_hole(Vec3d(0, 0, 0), Vec3d(1, 1, 1), 8, 0.25 + 1e-9);
  const TriangleBvh bvh(m);
  const FastWinding fast(bvh);
  for (const Vec3d& q : {Vec3d(0.5, 0.5, 1.0), Vec3d(0.4, 0.6, 1.0), Vec3d(0.3, 0.3, 1.0)}) {
    CHECK(winding_number_brute_force(m, q) == doctest::Approx(0.5).epsilon(1e-9));
    CHECK(std::abs(fast(q) - 0.5) < 2e-2);
  }
  // Across the hole the value passes 1/2 smoothly, from about 1 below to 0 above.
  CHECK(winding_number_brute_force(m, Vec3d(0.5, 0.5, 0.9)) > 0.5);
  CHECK(winding_number_brute_force(m, Vec3d(0.5, 0.5, 1.1)) < 0.5);
}

TEST_CASE("winding: the hierarchical sum agrees with brute force, better with each order") {
  const TriangleMesh m = make_torus_mesh(Vec3d(0.1, 0.2, -0.3), 1.0, 0.35, 96, 32);
  const TriangleBvh bvh(m);
  const BoxD box = m.bounds();
  Rng rng(11);
  std::vector<Vec3d> q;
  for (int i = 0; i < 400; ++i) {
    Vec3d p;
    for (int k = 0; k < 3; ++k) p[k] = box.min()[k] + box.sizes()[k] * (1.4 * rng.uniform_double() - 0.2);
    q.push_back(p);
  }
  std::vector<double> exact(q.size());
  for (size_t i = 0; i < q.size(); ++i) exact[i] = winding_number_brute_force(m, q[i]);
  double worst[3] = {0, 0, 0};
  for (int order = 0; order <= 2; ++order) {
    const FastWinding fw(bvh, {order, 2.0});
    for (size_t i = 0; i < q.size(); ++i) worst[order] = std::max(worst[order], std::abs(fw(q[i]) - exact[i]));
  }
  // Barill et al. 2018: per-node error ~ beta^-(order + 2). Measured here
  // (largest over the queries) 7.3e-2, 3.2e-2 and 6.1e-3; the bounds leave a
  // factor of about 2.
  MESSAGE("largest errors, orders 0, 1, 2: " << worst[0] << ", " << worst[1] << ", " << worst[2]);
  CHECK(worst[0] < 0.2);
  CHECK(worst[1] < 0.06);
  CHECK(worst[2] < 0.012);
  CHECK(worst[2] < worst[1]);
  CHECK(worst[1] < worst[0]);
  // With beta = infinity every node is opened: the brute-force sum again.
  const FastWinding all(bvh, {2, std::numeric_limits<double>::infinity()});
  for (size_t i = 0; i < q.size(); i += 10) CHECK(all(q[i]) == doctest::Approx(exact[i]).epsilon(1e-9));
}

namespace {

void check_fast_sign(const TriangleMesh& m) {
  const TriangleBvh bvh(m);
  const FastWinding fast(bvh);
  const BoxD box = m.bounds();
  Rng rng(5);
  int compared = 0, differ = 0;
  double worst = 0.0;
  for (int i = 0; i < 500; ++i) {
    Vec3d p;
    for (int k = 0; k < 3; ++k) p[k] = box.min()[k] + box.sizes()[k] * rng.uniform_double();
    const double e = winding_number_brute_force(m, p), f = fast(p);
    worst = std::max(worst, std::abs(e - f));
    if (std::abs(e - 0.5) < 0.05) continue;  // on a hole's surface either sign is right
    ++compared;
    differ += (e > 0.5) != (f > 0.5);
  }
  CHECK(compared > 400);
  CHECK(differ == 0);
  CHECK(worst < 0.05);  // default beta = 1.5: 1.4e-2 measured
}

}  // namespace

TEST_CASE("winding: fast and brute force agree in sign on an open CGAL mesh") {
  const auto path = mesh_test::cgal_mesh("elephant-with-holes.off");
  PBLS_REQUIRE_INPUT(path, mesh_test::missing_cgal_mesh("elephant-with-holes.off"));
  check_fast_sign(load_mesh(*path));
}

TEST_CASE("winding: fast and brute force agree in sign on a generated box with a hole") {
  check_fast_sign(make_box_with_hole(Vec3d(0, 0, 0), Vec3d(1, 1, 1), 10, 0.2));
}
