// Accuracy of converted level sets against their source meshes: the largest
// distance from the zero set (points projected onto phi = 0 along Dolbow
// gradients) to the mesh, and from the mesh to the zero set, in units of the
// coarse spacing H (mesh_accuracy.h).
//
// Tolerances, and why. A quadratic MLS fit of a smooth signed distance field
// is off by O(R^3 kappa^2), which at R = 2 H on these meshes measured 0.02 to
// 0.07 H; at a sharp edge the fit rounds the corner by a fraction of the
// finest kernel radius (R = H there, one refinement level), measured up to
// 0.06 H on fandisk. Bounds are about 2.5 times the largest measured value,
// so that a change of jitter or seed passes and a real regression (a wrong
// sign, a missing sample layer, a coarse kernel reaching across an edge:
// errors of 0.3 H and up) fails. On open meshes the points within half a
// spacing of a hole's rim, or on the surface that closes the hole, are left
// out (mesh_accuracy.h); the rest must meet the same bounds as closed meshes
// except near the rims' blending zone, where 0.4 H is allowed.
#include "mesh_test_util.h"
#include "test_skip.h"

#include "pbls/mesh/accuracy.h"
#include "pbls/mesh/convert.h"
#include "pbls/mesh/generate.h"

#include <doctest/doctest.h>

using namespace pbls;

namespace {

struct Expect {
  double zero_to_mesh;  // largest zero set to mesh distance / H
  double mesh_to_zero;  // largest mesh to zero set distance / H
};

void check_accuracy(const std::string& name, TriangleMesh mesh, double diag_fraction, const Expect& bound) {
  MeshReport rep;
  rep.source = name;
  repair_mesh(mesh, rep);
  MeshConvertParams p;
  p.spacing = mesh.bounds().sizes().norm() * diag_fraction;
  const MeshConversion conv = convert_mesh(mesh, p, rep);
  const LevelSet<3> ls(conv.cloud, conv.level_set_params);
  const MeshDistance md(mesh);
  ZeroSetParams zp;
  zp.seeds = 6000;
  zp.mesh_samples = 6000;
  const ZeroSetReport r = measure_zero_set(ls, md, conv.stats.spacing, zp);
  MESSAGE(name << ": " << conv.stats.points << " points, H " << conv.stats.spacing << "; zero set to mesh max "
               << r.max << " H (p99 " << r.p99 << ", mean " << r.mean << "), mesh to zero set max " << r.mesh_max
               << " H; " << r.converged << " of " << r.seeds << " projections converged, " << r.at_holes
               << " left out at holes");
  CHECK(r.converged >= r.seeds * 99 / 100);
  CHECK(r.converged - r.at_holes > r.seeds / 2);
  CHECK(r.unsupported == 0);
  CHECK(r.max < bound.zero_to_mesh);
  CHECK(r.mesh_max < bound.mesh_to_zero);
}

// A CGAL mesh; skipped when it was not fetched (a failure under CI). The
// generated cases above cover the same kinds of surface on every machine.
void check_cgal(const std::string& file, double fraction, const Expect& bound) {
  const auto path = mesh_test::cgal_mesh(file);
  PBLS_REQUIRE_INPUT(path, mesh_test::missing_cgal_mesh(file));
  check_accuracy(file, read_mesh(*path), fraction, bound);
}

TriangleMesh torus() { return make_torus_mesh(Vec3d(0.1, 0.2, 0.3), 1.0, 0.35, 64, 32); }
TriangleMesh box() { return make_box_mesh(Vec3d(-0.5, -0.3, -0.2), Vec3d(0.5, 0.3, 0.2), 3); }
TriangleMesh holed_box() { return make_box_with_hole(Vec3d(0, 0, 0), Vec3d(1, 1, 1), 10, 0.25); }

}  // namespace

TEST_CASE("accuracy: generated sphere (smooth, closed)") {
  check_accuracy("sphere", make_sphere_mesh(Vec3d::Zero(), 1.0, 24), 1.0 / 60, {0.15, 0.15});
}

TEST_CASE("accuracy: generated torus (smooth, closed)") { check_accuracy("torus", torus(), 1.0 / 60, {0.15, 0.15}); }

TEST_CASE("accuracy: generated box (sharp edges and corners)") {
  check_accuracy("box", box(), 1.0 / 60, {0.15, 0.15});
}

TEST_CASE("accuracy: generated box with a hole (open)") {
  check_accuracy("box with a hole", holed_box(), 1.0 / 60, {0.15, 0.4});
}

TEST_CASE("accuracy: fandisk.off (CAD part, sharp edges)") { check_cgal("fandisk.off", 1.0 / 60, {0.15, 0.15}); }

TEST_CASE("accuracy: knot1.off (smooth, closed)") { check_cgal("knot1.off", 1.0 / 60, {0.15, 0.15}); }

TEST_CASE("accuracy: elephant.off (closed, thin trunk and tail)") {
  check_cgal("elephant.off", 1.0 / 60, {0.2, 0.2});
}

TEST_CASE("accuracy: elephant-with-holes.off (open: 1353 boundary edges)") {
  check_cgal("elephant-with-holes.off", 1.0 / 60, {0.25, 0.4});
}

TEST_CASE("accuracy: mech-holes-shark.off (open CAD part)") {
  check_cgal("mech-holes-shark.off", 1.0 / 60, {0.15, 0.4});
}
