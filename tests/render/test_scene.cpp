// Scene geometry other than level sets: assimp meshes in the formats users
// bring (OBJ, PLY, OFF, STL) read by pbls::read_mesh as the renderer reads
// them, their errors, winding and transforms, the analytic torus
// triangulation, analytic spheres and quads.
#include "render/shading/materials.h"
#include "render/tracing/scene.h"

#include "pbls/base/error.h"
#include "pbls/core/shapes.h"
#include "pbls/mesh/generate.h"

#include <doctest/doctest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

using namespace pbls;
using namespace pbls::render;
namespace fs = std::filesystem;

namespace {

fs::path scratch(const std::string& name) {
  const fs::path d = fs::path(PBLS_BINARY_DIR) / "tests" / "render" / "scratch" / "meshes";
  fs::create_directories(d);
  return d / name;
}

void write(const fs::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary);
  out << text;
}

// The unit cube [0, 1]^3 with outward (counter-clockwise) faces, as text in
// each format; 12 triangles after triangulation.
const char* kCubeVertices[8] = {"0 0 0", "1 0 0", "1 1 0", "0 1 0", "0 0 1", "1 0 1", "1 1 1", "0 1 1"};
const int kCubeQuads[6][4] = {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4}, {2, 3, 7, 6}, {1, 2, 6, 5}, {0, 4, 7, 3}};

std::string cube_obj() {
  std::string s = "# unit cube\n";
  for (const char* v : kCubeVertices) s += std::string("v ") + v + "\n";
  for (const auto& q : kCubeQuads)
    s += "f " + std::to_string(q[0] + 1) + " " + std::to_string(q[1] + 1) + " " + std::to_string(q[2] + 1) + " " +
         std::to_string(q[3] + 1) + "\n";
  return s;
}
std::string cube_off() {
  std::string s = "OFF\n8 6 0\n";
  for (const char* v : kCubeVertices) s += std::string(v) + "\n";
  for (const auto& q : kCubeQuads)
    s += "4 " + std::to_string(q[0]) + " " + std::to_string(q[1]) + " " + std::to_string(q[2]) + " " +
         std::to_string(q[3]) + "\n";
  return s;
}
std::string cube_ply() {
  std::string s = "ply\nformat ascii 1.0\nelement vertex 8\nproperty float x\nproperty float y\nproperty float z\n"
                  "element face 6\nproperty list uchar int vertex_indices\nend_header\n";
  for (const char* v : kCubeVertices) s += std::string(v) + "\n";
  for (const auto& q : kCubeQuads)
    s += "4 " + std::to_string(q[0]) + " " + std::to_string(q[1]) + " " + std::to_string(q[2]) + " " +
         std::to_string(q[3]) + "\n";
  return s;
}
std::string cube_stl() {
  std::string s = "solid cube\n";
  auto vtx = [](int i) { return std::string(kCubeVertices[i]); };
  for (const auto& q : kCubeQuads) {
    for (const auto& t : {std::array<int, 3>{q[0], q[1], q[2]}, std::array<int, 3>{q[0], q[2], q[3]}}) {
      s += "facet normal 0 0 0\nouter loop\n";
      for (int i : t) s += "vertex " + vtx(i) + "\n";
      s += "endloop\nendfacet\n";
    }
  }
  return s + "endsolid cube\n";
}

// A ray into the cube (placed by xf) from each side finds the face at the
// right distance with the outward normal.
void check_cube(const TriangleMesh& mesh, const Transform& xf = {}) {
  CHECK(mesh.num_faces() == 12);
  Scene scene(0);
  scene.add_mesh(mesh, xf, 0);
  scene.commit();
  const Vec3f c(0.5f, 0.5f, 0.5f);
  for (int a = 0; a < 3; ++a) {
    for (float s : {-1.0f, 1.0f}) {
      Vec3f n = Vec3f::Zero();
      n[a] = s;
      Vec3f off(0.1f, 0.07f, 0.03f);
      off[a] = 0.0f;  // off the face's centre, not along the ray
      Ray ray;
      ray.o = c + 3.0f * n + off;
      ray.d = -n;
      SurfaceHit hit;
      REQUIRE(scene.intersect(ray, &hit));
      CHECK(hit.t == doctest::Approx(2.5f).epsilon(1e-5));
      CHECK(hit.ng.dot(n) == doctest::Approx(1.0f).epsilon(1e-5));
    }
  }
}

// The message of reading a mesh as a mesh shape does (with shading).
std::string error_of(const std::string& path) {
  try {
    MeshShading shading;
    read_mesh(path, nullptr, &shading);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("scene: assimp reads OBJ, PLY, OFF and STL, with outward winding") {
  write(scratch("cube.obj"), cube_obj());
  write(scratch("cube.off"), cube_off());
  write(scratch("cube.ply"), cube_ply());
  write(scratch("cube.stl"), cube_stl());
  for (const std::string f : {"cube.obj", "cube.off", "cube.ply", "cube.stl"}) {
    CAPTURE(f);
    check_cube(read_mesh(scratch(f).string()));
  }
}

TEST_CASE("scene: unreadable and empty meshes are errors that name the file") {
  CHECK(error_of(scratch("missing.obj").string()).find("missing.obj: cannot read mesh") != std::string::npos);
  write(scratch("garbage.stl"), "this is not a mesh\n\x01\x02\x03");
  CHECK(error_of(scratch("garbage.stl").string()).find("garbage.stl") != std::string::npos);
  write(scratch("points.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\n");
  const std::string e = error_of(scratch("points.obj").string());
  CHECK(e.find("points.obj") != std::string::npos);
  CHECK_FALSE(e.empty());
  write(scratch("empty.off"), "");
  CHECK_FALSE(error_of(scratch("empty.off").string()).empty());
}

TEST_CASE("scene: a mirroring transform keeps triangle normals outward") {
  write(scratch("cube.obj"), cube_obj());
  const TriangleMesh m = read_mesh(scratch("cube.obj").string());
  check_cube(m, Transform::scale(Vec3f(-1, 1, 1)) * Transform::translate(Vec3f(-1, 0, 0)));
}

TEST_CASE("scene: a mirroring, scaling transform carries per-corner normals and uvs with their corners") {
  // One triangle with three distinct corner normals and uvs, mirrored in x
  // and stretched in y: the shading normal at a hit is the barycentric mix
  // of the corners' transformed normals (inverse transpose, renormalised),
  // whatever order the mirror puts the corners in for Embree.
  TriangleMesh tri;
  tri.vertices = {Vec3d(0, 0, 0), Vec3d(1, 0, 0), Vec3d(0, 1, 0)};
  tri.faces = {{0, 1, 2}};
  MeshShading shading;
  shading.normals = {Vec3f(0, 0, 1), Vec3f(1, 0, 1).normalized(), Vec3f(0, 1, 1).normalized()};
  shading.uvs = {Vec2f(0, 0), Vec2f(1, 0), Vec2f(0, 1)};
  const Transform xf = Transform::scale(Vec3f(-1, 2, 1));
  Scene scene(0);
  scene.add_mesh(tri, xf, 0, -1, false, &shading);
  scene.commit();
  // The object point with barycentrics (0.2, 0.6, 0.2), seen from +z.
  const Vec3f object(0.6f, 0.2f, 0.0f);
  Ray ray;
  ray.o = xf.point(object) + Vec3f(0, 0, 2);
  ray.d = Vec3f(0, 0, -1);
  SurfaceHit hit;
  REQUIRE(scene.intersect(ray, &hit));
  CHECK(hit.t == doctest::Approx(2.0f));
  CHECK(hit.ng.z() == doctest::Approx(1.0f));  // still counter-clockwise seen from +z
  auto world = [&](const Vec3f& n) { return xf.normal(n).normalized(); };
  const Vec3f ns = (0.2f * world(shading.normals[0]) + 0.6f * world(shading.normals[1]) +
                    0.2f * world(shading.normals[2])).normalized();
  CHECK((hit.ns - ns).norm() < 1e-5f);
  CHECK((hit.uv - Vec2f(0.6f, 0.2f)).norm() < 1e-5f);
}

TEST_CASE("scene: the torus triangulation stays within its chordal error bound") {
  const float R = 1.0f, r = 0.4f;
  const int n = 64, m = 32;
  MeshShading normals;
  const TriangleMesh mesh = make_torus_mesh(Vec3d::Zero(), R, r, n, m, &normals);
  CHECK(mesh.num_faces() == size_t(2 * n * m));
  const double bound = (R + r) * (1.0 - std::cos(M_PI / n)) + r * (1.0 - std::cos(M_PI / m));
  const Torus torus(Vec3d::Zero(), R, r);
  double worst = 0.0;
  for (size_t t = 0; t < mesh.num_faces(); t += 7) {
    const Vec3f p[3] = {mesh.corner(t, 0).cast<float>(), mesh.corner(t, 1).cast<float>(),
                        mesh.corner(t, 2).cast<float>()};
    for (float a : {0.2f, 0.33f, 0.5f})
      for (float b : {0.2f, 0.33f}) {
        const Vec3f q = (1 - a - b) * p[0] + a * p[1] + b * p[2];
        worst = std::max(worst, std::abs(torus.sdf(Vec3d(q.cast<double>()))));
      }
  }
  CHECK(worst <= bound * 1.01);
  CHECK(worst > 0.25 * bound);  // the bound is not vacuous
  // Outward winding: Embree's geometric normal agrees with the exact one.
  Scene scene(0);
  scene.add_mesh(mesh, Transform{}, 0, -1, false, &normals);
  scene.commit();
  Ray ray;
  ray.o = Vec3f(3, 0.2f, 0.1f);
  ray.d = Vec3f(-1, 0, 0);
  SurfaceHit hit;
  REQUIRE(scene.intersect(ray, &hit));
  const Vec3f exact = torus.gradient(Vec3d(hit.p.cast<double>())).cast<float>().normalized();
  CHECK(hit.ng.dot(exact) > 0.99f);
  CHECK(hit.ns.dot(exact) > 0.999f);
}

TEST_CASE("scene: analytic spheres from outside and inside, quads from both sides") {
  Scene scene(0);
  // A dielectric sphere (never two-sided) and a diffuse quad (two-sided by
  // its material's default).
  REQUIRE(scene.add_material(std::make_shared<const Dielectric>(DielectricParams{})) == 0);
  REQUIRE(scene.add_material(std::make_shared<const Diffuse>(DiffuseParams{})) == 1);
  const uint32_t sphere = scene.add_sphere(Vec3f(0, 0, 0), 1.0f, 0);
  const uint32_t quad = scene.add_quad(Vec3f(-1, -1, 5), Vec3f(2, 0, 0), Vec3f(0, 2, 0), 1);
  scene.commit();
  Ray ray;
  ray.o = Vec3f(0.3f, 0.2f, -4.0f);
  ray.d = Vec3f(0, 0, 1);
  SurfaceHit hit;
  REQUIRE(scene.intersect(ray, &hit));
  CHECK(hit.geom_id == sphere);
  CHECK(hit.t == doctest::Approx(4.0f - std::sqrt(1.0f - 0.13f)).epsilon(1e-6));
  CHECK(hit.ng.dot(hit.p) == doctest::Approx(1.0f).epsilon(1e-5));
  // From inside: the far side, normal still outward.
  ray.o = Vec3f(0.3f, 0.2f, 0.0f);
  REQUIRE(scene.intersect(ray, &hit));
  CHECK(hit.geom_id == sphere);
  CHECK(hit.t == doctest::Approx(std::sqrt(1.0f - 0.13f)).epsilon(1e-6));
  CHECK(hit.ng.z() > 0.9f);
  // The spawned ray leaves the sphere and meets the quad (its back, whose
  // front faces +z).
  const Ray out = scene.spawn_ray(hit, ray.d);
  REQUIRE(scene.intersect(out, &hit));
  CHECK(hit.geom_id == quad);
  CHECK(hit.ng.z() == doctest::Approx(1.0f));
  CHECK(hit.p.z() == doctest::Approx(5.0f));
  CHECK(hit.uv.x() == doctest::Approx(0.65f).epsilon(1e-4));
  CHECK(hit.uv.y() == doctest::Approx(0.6f).epsilon(1e-4));
  CHECK(scene.two_sided(quad));
  CHECK_FALSE(scene.two_sided(sphere));
  // A tiny sphere far away keeps its digits (the line-distance discriminant).
  Scene far(0);
  far.add_sphere(Vec3f(0, 0, 1e4f), 1e-2f, 0);
  far.commit();
  ray.o = Vec3f(0, 0, 0);
  REQUIRE(far.intersect(ray, &hit));
  CHECK(hit.t == doctest::Approx(1e4f - 1e-2f).epsilon(1e-6));
}

TEST_CASE("scene: invalid geometry is rejected") {
  Scene scene(0);
  CHECK_THROWS_AS(scene.add_quad(Vec3f::Zero(), Vec3f(1, 0, 0), Vec3f(2, 0, 0), 0), Error);
  CHECK_THROWS_AS(scene.add_sphere(Vec3f::Zero(), -1.0f, 0), Error);
  TriangleMesh bad;
  bad.vertices = {Vec3d::Zero(), Vec3d(1, 0, 0)};
  bad.faces = {{0, 1, 2}};
  CHECK_THROWS_AS(scene.add_mesh(bad, Transform{}, 0), Error);
  CHECK_THROWS_AS(scene.add_level_set(nullptr, Transform{}, 0), Error);
}
