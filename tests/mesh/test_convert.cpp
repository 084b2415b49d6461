// Mesh conversion (thesis ch. 5): the samples, their values and signs (the
// sharp-edge problem of sec. 5.1), adaptivity, determinism, budgets, caching.
#include "mesh_test_util.h"
#include "test_skip.h"

#include "pbls/base/error.h"
#include "pbls/mesh/accuracy.h"
#include "pbls/mesh/convert.h"
#include "pbls/mesh/generate.h"
#include "pbls/base/rng.h"

#include <doctest/doctest.h>
#include <tbb/task_arena.h>

#include <filesystem>

using namespace pbls;

namespace {

// A generated box, closed with sharp edges, as fandisk is.
TriangleMesh sharp_box() {
  TriangleMesh m = make_box_mesh(Vec3d(-0.4, -0.3, -0.2), Vec3d(0.4, 0.3, 0.2), 4);
  MeshReport rep;
  repair_mesh(m, rep);
  return m;
}

void check_sharp_edges(const std::string& name, const TriangleMesh& m);

}  // namespace

TEST_CASE("convert: every value is the true signed distance to the mesh") {
  const TriangleMesh m = make_torus_mesh(Vec3d::Zero(), 1.0, 0.4, 48, 24);
  MeshConvertParams p;
  p.spacing = 0.1;
  const MeshConversion conv = convert_mesh(m, p);
  REQUIRE(conv.stats.points > 1000);
  const TriangleBvh bvh(m);
  size_t checked = 0, inside = 0;
  for (size_t i = 0; i < conv.cloud.size(); i += 13) {
    const Vec3d x = conv.cloud.position(i).cast<double>();
    const double d = bvh.closest(x).distance();
    const float v = conv.cloud.value[i];
    if (d < 1e-6) {
      CHECK(std::abs(v) < 1e-6f);
      continue;
    }
    CHECK(std::abs(std::abs(double(v)) - d) <= 1e-6 * d);
    // Sign against the exact (brute-force) winding number.
    const bool in = winding_number_brute_force(m, x) > 0.5;
    CHECK((v < 0.0f) == in);
    ++checked;
    inside += in;
  }
  CHECK(checked > 500);
  CHECK(inside > 100);
}

TEST_CASE("convert: thesis ch. 5 samples: vertices and face points at 0, an offset to each side") {
  const TriangleMesh m = make_box_mesh(Vec3d(0, 0, 0), Vec3d(1, 1, 1), 2);
  MeshConvertParams p;
  p.spacing = 0.1;
  const MeshConversion conv = convert_mesh(m, p);
  const ConversionStats& st = conv.stats;
  CHECK(st.count(SampleKind::Vertex) == m.num_vertices());
  CHECK(st.count(SampleKind::Edge) > 0);
  CHECK(st.count(SampleKind::FaceInterior) > 0);
  const size_t surface = st.count(SampleKind::Vertex) + st.count(SampleKind::Edge) + st.count(SampleKind::FaceInterior);
  CHECK(st.count(SampleKind::Offset) == 2 * surface);
  // Surface samples come first, each followed by its outer and inner offset.
  const auto& v = conv.cloud.value;
  size_t outside_side = 0;
  for (size_t i = 0; i < 3 * surface; i += 3) {
    CHECK(v[i] == 0.0f);
    CHECK(v[i + 1] > 0.0f);
    CHECK(v[i + 2] < 0.0f);
    // Away from edges the offset is the distance: +- offset * local spacing.
    const float off = float(p.sampling.offset) * conv.cloud.radius[i] / float(p.radius_factor);
    outside_side += std::abs(v[i + 1] - off) < 1e-6f;
  }
  CHECK(outside_side > surface / 2);
}

TEST_CASE("sharp edges: no sample of fandisk has the wrong sign (oracles: pseudo-normals, exact winding)") {
  const auto path = mesh_test::cgal_mesh("fandisk.off");
  PBLS_REQUIRE_INPUT(path, mesh_test::missing_cgal_mesh("fandisk.off"));
  check_sharp_edges("fandisk.off", load_mesh(*path));
}

TEST_CASE("sharp edges: no sample of a generated box has the wrong sign (oracles: pseudo-normals, exact winding)") {
  check_sharp_edges("generated box", sharp_box());
}

namespace {

void check_sharp_edges(const std::string& name, const TriangleMesh& m) {
  MeshConvertParams p;
  p.spacing = 0.02;
  const MeshConversion conv = convert_mesh(m, p);
  const MeshDistance md(m);
  const double H = conv.stats.spacing;
  // Feature edges (dihedral above 30 degrees) and their vertices.
  const FaceAdjacency adj = face_adjacency(m);
  std::vector<std::array<char, 3>> sharp_edge(m.num_faces(), {0, 0, 0});
  std::vector<char> sharp_vertex(m.num_vertices(), 0);
  const double cos30 = std::cos(30.0 * 3.14159265358979 / 180.0);
  for (size_t f = 0; f < m.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int32_t g = adj.neighbor[f][size_t(k)];
      if (g >= 0 && md.face_normal(f).dot(md.face_normal(size_t(g))) < cos30) {
        sharp_edge[f][size_t(k)] = 1;
        sharp_vertex[m.faces[f][size_t(k)]] = sharp_vertex[m.faces[f][size_t((k + 1) % 3)]] = 1;
      }
    }
  size_t wrong_pseudo = 0, near_edges = 0, wrong_exact = 0;
  const auto& c = conv.cloud;
  for (size_t i = 0; i < c.size(); ++i) {
    const Vec3d x = c.position(i).cast<double>();
    const TriangleBvh::Closest cl = md.closest(x);
    if (cl.distance() < 1e-6 * H) continue;  // on the surface: either sign
    const bool inside = c.value[i] < 0.0f;
    wrong_pseudo += inside != md.inside_by_pseudo_normal(x, cl);
    // Points whose nearest feature is a sharp edge or one of its vertices,
    // within half a spacing: where fig. 5.2's offsets go wrong.
    const int fe = int(cl.feature);
    const bool on_sharp = fe >= int(TriangleFeature::Edge0)
                              ? sharp_edge[cl.face][size_t(fe - int(TriangleFeature::Edge0))] != 0
                              : fe >= int(TriangleFeature::Vertex0) &&
                                    sharp_vertex[m.faces[cl.face][size_t(fe - int(TriangleFeature::Vertex0))]] != 0;
    if (on_sharp && cl.distance() < 0.5 * H && near_edges < 3000) {
      ++near_edges;
      wrong_exact += inside != (winding_number_brute_force(m, x) > 0.5);
    }
  }
  MESSAGE(name << ": " << c.size() << " points; " << near_edges << " next to sharp edges checked by brute force");
  CHECK(near_edges > 500);
  CHECK(wrong_pseudo == 0);
  CHECK(wrong_exact == 0);
}

}  // namespace

TEST_CASE("sharp edges: fig. 5.2's failure (offsets across an acute edge) does not happen") {
  // A prism whose cross-section has a 20 degree apex: a face sample near the
  // apex edge, offset inward by half a spacing along its face normal, comes
  // out through the other face. The thesis gives it the inside value -offset.
  const double half = 10.0 * 3.14159265358979 / 180.0, len = 1.0;
  TriangleMesh m;
  const Vec3d base[3] = {{0, 0, 0}, {len, 0, -len * std::tan(half)}, {len, 0, len * std::tan(half)}};
  for (double y : {0.0, 0.5}) for (const Vec3d& b : base) m.vertices.push_back(b + Vec3d(0, y, 0));
  m.faces = {{0, 2, 1}, {3, 4, 5}, {0, 1, 4}, {0, 4, 3}, {1, 2, 5}, {1, 5, 4}, {2, 0, 3}, {2, 3, 5}};
  MeshReport rep;
  repair_mesh(m, rep);
  REQUIRE(rep.closed());
  MeshConvertParams p;
  p.spacing = 0.04;
  const MeshConversion conv = convert_mesh(m, p);
  const auto& c = conv.cloud;
  size_t thesis_wrong = 0, wrong = 0, offsets = 0;
  // Surface samples (value 0) are each followed by their outer and inner offset.
  for (size_t i = 0; i + 2 < conv.stats.count(SampleKind::Offset) * 3 / 2; i += 3) {
    REQUIRE(c.value[i] == 0.0f);
    for (int s = 1; s <= 2; ++s) {
      const Vec3d x = c.position(i + size_t(s)).cast<double>();
      const bool truly_inside = winding_number_brute_force(m, x) > 0.5;
      ++offsets;
      thesis_wrong += (s == 2) != truly_inside;  // thesis: outer offset +, inner offset -
      wrong += (c.value[i + size_t(s)] < 0.0f) != truly_inside;
    }
  }
  MESSAGE(offsets << " offset samples: thesis-style signs wrong for " << thesis_wrong << ", ours for " << wrong);
  CHECK(thesis_wrong > 10);
  CHECK(wrong == 0);
}

TEST_CASE("convert: the band reaches its width on both sides and phi follows the distance across it") {
  const TriangleMesh m = make_torus_mesh(Vec3d::Zero(), 1.0, 0.45, 64, 32);
  MeshConvertParams p;
  p.spacing = 0.05;
  const MeshConversion conv = convert_mesh(m, p);
  const double H = conv.stats.spacing, W = p.sampling.band * H, R = conv.stats.kernel_radius;
  const auto [lo, hi] = std::minmax_element(conv.cloud.value.begin(), conv.cloud.value.end());
  // Band points lie within W; the farthest ones come within a spacing of it.
  CHECK(*hi < W);
  CHECK(*hi > W - H);
  CHECK(*lo > -W);
  CHECK(*lo < -(W - H));
  // Inside the band, less one kernel radius, the level set is the distance:
  // MLS of an exact distance field, off by a few percent of H.
  const LevelSet<3> ls(conv.cloud, conv.level_set_params);
  const MeshDistance md(m);
  Rng rng(9);
  double worst = 0.0;
  int probes = 0;
  while (probes < 2000) {
    const Vec3d x(rng.uniform(-1.6f, 1.6f), rng.uniform(-1.6f, 1.6f), rng.uniform(-0.6f, 0.6f));
    const double sdf = md.signed_distance(x);
    if (std::abs(sdf) > W - R) continue;
    ++probes;
    const DolbowSample<3> d = ls.dolbow<kValue>(x.cast<float>());
    REQUIRE(d.valid());
    worst = std::max(worst, std::abs(double(d.value) - sdf));
  }
  MESSAGE("largest |phi - sdf| within W - R of the torus: " << worst / H << " H");
  CHECK(worst < 0.1 * H);
}

TEST_CASE("convert: a volume fill gives the distance deep inside and far outside") {
  const TriangleMesh m = make_sphere_mesh(Vec3d::Zero(), 1.0, 12);
  MeshConvertParams p;
  p.spacing = 0.05;
  p.sampling.volume = true;
  const MeshConversion conv = convert_mesh(m, p);
  const LevelSet<3> ls(conv.cloud, conv.level_set_params);
  const MeshDistance md(m);
  // Half way to the centre (whose kink, the medial point, any quadratic
  // fit smooths) and half a radius outside, two kernel radii or more from
  // the edge of the filled box: all farther from the surface than the band
  // (0.2) and a kernel radius (0.1).
  for (const Vec3d& x : {Vec3d(0.5, 0, 0), Vec3d(0.1, -0.3, 0.4), Vec3d(-0.2, 0.1, -0.45), Vec3d(0.95, 0.95, 0.6)}) {
    const DolbowSample<3> d = ls.dolbow<kValue>(x.cast<float>());
    REQUIRE(d.valid());
    CHECK(std::abs(double(d.value) - md.signed_distance(x)) < 0.1 * p.spacing);
  }
  CHECK(conv.stats.inside > conv.stats.points / 10);
}

TEST_CASE("convert: the cloud is identical for 1 and 2 threads") {
  const TriangleMesh m = make_box_with_hole(Vec3d(0, 0, 0), Vec3d(1, 1, 1), 6, 0.2);
  MeshConvertParams p;
  p.spacing = 0.06;
  MeshConversion one, two;
  tbb::task_arena(1).execute([&] { one = convert_mesh(m, p); });
  tbb::task_arena(2).execute([&] { two = convert_mesh(m, p); });
  REQUIRE(one.cloud.size() == two.cloud.size());
  CHECK(one.cloud.pos == two.cloud.pos);
  CHECK(one.cloud.value == two.cloud.value);
  CHECK(one.cloud.radius == two.cloud.radius);
}

TEST_CASE("convert: a point budget is met within 5%") {
  const TriangleMesh m = make_torus_mesh(Vec3d::Zero(), 1.0, 0.3, 64, 24);
  for (size_t target : {20000, 60000}) {
    MeshConvertParams p;
    p.points = target;
    const MeshConversion conv = convert_mesh(m, p);
    CHECK(std::abs(double(conv.stats.points) / double(target) - 1.0) < 0.05);
    CHECK(conv.stats.budget_iterations >= 1);
  }
}

TEST_CASE("adaptivity: smaller kernels at sharp edges buy accuracy at an equal budget") {
  // A slab: twelve 90 degree edges and broad flat faces.
  const TriangleMesh m = make_box_mesh(Vec3d(0, 0, 0), Vec3d(2, 1, 0.5), 2);
  MeshConvertParams adaptive;
  adaptive.points = 40000;
  MeshConvertParams uniform = adaptive;
  uniform.sizing.levels = 0;
  const MeshConversion a = convert_mesh(m, adaptive), u = convert_mesh(m, uniform);
  const int finest = adaptive.sizing.levels;
  REQUIRE(finest >= 1);
  CHECK(a.stats.by_level[finest] > a.stats.points / 10);
  CHECK(u.stats.by_level[0] == u.stats.points);
  // Surface samples on an edge (on two sides of the box) have the finest
  // kernel; those at least 3 H from every edge the coarsest.
  const float F = float(adaptive.radius_factor), H = float(a.stats.spacing), hmin = float(a.stats.finest_spacing);
  size_t on_edges = 0, far = 0;
  for (size_t i = 0; i < a.cloud.size(); ++i) {
    if (a.cloud.value[i] != 0.0f) continue;
    const Vec3f x = a.cloud.position(i);
    const float lo[3] = {0, 0, 0}, hi[3] = {2, 1, 0.5f};
    int sides = 0;
    float gap = std::numeric_limits<float>::infinity();
    for (int k = 0; k < 3; ++k) {
      const float d = std::min(x[k] - lo[k], hi[k] - x[k]);
      sides += d < 1e-6f;
      if (d >= 1e-6f) gap = std::min(gap, d);
    }
    if (sides >= 2) {
      ++on_edges;
      CHECK(a.cloud.radius[i] <= F * hmin * 1.0001f);
    } else if (gap > 3 * H) {
      ++far;
      CHECK(a.cloud.radius[i] == doctest::Approx(F * H));
    }
  }
  CHECK(on_edges > 100);
  CHECK(far > 10);
  const MeshDistance md(m);
  const LevelSet<3> la(a.cloud, a.level_set_params), lu(u.cloud, u.level_set_params);
  ZeroSetParams zp;
  zp.seeds = 5000;
  zp.mesh_samples = 5000;
  const ZeroSetReport ra = measure_zero_set(la, md, a.stats.spacing, zp);
  const ZeroSetReport ru = measure_zero_set(lu, md, u.stats.spacing, zp);
  const double err_a = ra.max * a.stats.spacing, err_u = ru.max * u.stats.spacing;
  MESSAGE("equal budget: adaptive " << a.stats.points << " points, max error " << err_a << "; uniform " << u.stats.points
                                    << " points, max error " << err_u);
  CHECK(err_a < 0.7 * err_u);
}

TEST_CASE("convert: the cache key follows file and parameters, and level_set_from_mesh reuses its cache") {
  const std::string path = mesh_test::temp_path("cache_box.off");
  write_off(path, make_box_mesh(Vec3d(0, 0, 0), Vec3d(1, 1, 1), 2));
  MeshConvertParams p;
  p.spacing = 0.1;
  const std::string k1 = mesh_conversion_key(path, p);
  CHECK(k1.size() == 16);
  CHECK(mesh_conversion_key(path, p) == k1);
  MeshConvertParams q = p;
  q.sampling.band = 5.0;
  CHECK(mesh_conversion_key(path, q) != k1);
  const std::string cache = mesh_test::temp_path("cache");
  std::filesystem::remove_all(cache);
  MeshConversion first, second;
  const LevelSet<3> a = level_set_from_mesh(path, p, cache, &first);
  const std::string cached = cache + "/cache_box-" + k1 + ".ply";
  CHECK(std::filesystem::exists(cached));
  const LevelSet<3> b = level_set_from_mesh(path, p, cache, &second);
  CHECK_FALSE(first.cached);
  CHECK(second.cached);
  CHECK(second.stats.points == a.size());
  CHECK(b.radius() == a.radius());
  for (const Vec3f& x : {Vec3f(0.5f, 0.5f, 1.02f), Vec3f(0.1f, 0.2f, 0.3f), Vec3f(-0.05f, 0.5f, 0.5f)})
    CHECK(b.value(x) == a.value(x));
  write_off(path, make_box_mesh(Vec3d(0, 0, 0), Vec3d(1, 1, 2), 2));
  CHECK(mesh_conversion_key(path, p) != k1);
}

TEST_CASE("convert: the PLY header carries the kernel radius") {
  MeshConvertParams p;
  p.spacing = 0.2;
  const MeshConversion conv = convert_mesh(make_sphere_mesh(Vec3d::Zero(), 1.0, 4), p);
  const std::string path = mesh_test::temp_path("sphere_cloud.ply");
  write_ply(path, conv.cloud, conv.ply_info());
  PlyInfo info;
  const PointCloud<3> back = read_ply<3>(path, &info);
  CHECK(back.size() == conv.cloud.size());
  REQUIRE(conv.cloud.has_radius());
  REQUIRE(back.has_radius());
  CHECK(std::stod(info.comments.at("kernel_radius")) == doctest::Approx(2.0 * 0.2));
  CHECK(back.radius == conv.cloud.radius);
}

TEST_CASE("convert: bad parameters are refused with a message") {
  const TriangleMesh m = make_box_mesh(Vec3d(0, 0, 0), Vec3d(1, 1, 1), 1);
  MeshConvertParams p;
  p.spacing = 0.1;
  p.radius_factor = 0.5;
  CHECK_THROWS_WITH_AS(convert_mesh(m, p), "mesh conversion: radius factor must be in [1, 8]", Error);
  p.radius_factor = 2.0;
  p.sampling.band = -1.0;
  CHECK_THROWS_AS(convert_mesh(m, p), Error);
  p.sampling.band = 4.0;
  p.spacing = -1.0;
  CHECK_THROWS_AS(convert_mesh(m, p), Error);
  CHECK_THROWS_WITH_AS(convert_mesh(TriangleMesh{}, MeshConvertParams{}), "mesh conversion: the mesh has no faces",
                       Error);
}
