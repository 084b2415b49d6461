// Motion blur (docs/tracing.md sec. 4): a sphere moving across the view at a
// known speed while the shutter is open, as an analytic sphere, a triangle
// mesh, a level set moved rigidly and a level set whose points carry the
// velocity (read from a PLY point cache). The coverage of each pixel (the
// albedo layer of a white surface) is checked against the fraction of the
// shutter during which the pixel's ray meets the sphere; the path tracer's
// bounces carry the ray's time (a mirror); a closed shutter changes nothing;
// blurred renders are the same for any thread count.
#include "render_test_util.h"

#include "render/tracing/camera.h"
#include "render/tracing/level_set_geometry.h"
#include "render/tracing/scene_file.h"

#include "pbls/base/error.h"
#include "pbls/core/sampling.h"
#include "pbls/core/shapes.h"
#include "pbls/io/ply.h"
#include "pbls/mesh/generate.h"

#include <doctest/doctest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

using namespace pbls;
using namespace pbls::render;
namespace fs = std::filesystem;
using pbls::render::test::scratch_dir;
using pbls::render::test::write_text;

namespace {

// One scanline of 64 pixels looking down -z at the plane z = 0, about
// +-1.5 wide: fov 0.5371 degrees is 2 atan(1.5 / (5 * 64)).
constexpr int kWidth = 64;
constexpr int kSpp = 256;
constexpr double kRadius = 0.5;
constexpr double kSpeed = 2.0;             // along +x, world units per second
constexpr double kOpen = -0.25, kClose = 0.75;  // the centre sweeps x = -1 .. 1
constexpr double kCenterX = -0.5;          // at the frame's time (tau = 0)
constexpr float kSpacing = 0.05f;          // level sets: R = 0.1

const char* kCamera =
    R"("camera": {"type": "pinhole", "eye": [0, 0, 5], "target": [0, 0, 0], "fov": 0.5371, "shutter": [-0.25, 0.75]},
  "film": {"resolution": [64, 1], "layers": ["albedo"], "filter": {"type": "box", "radius": 0.001}},)";

// Fraction of [open, close] during which the line o + s d (d unit, the
// sphere in front) meets the ball of radius r about c0 + v tau: the
// distance from the centre to the line is |a + tau b| with a, b the parts of
// c0 - o and v normal to d, so the hit times solve a quadratic.
double coverage(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Eigen::Vector3d& c0,
                const Eigen::Vector3d& v, double r) {
  auto normal_part = [&](const Eigen::Vector3d& x) { return Eigen::Vector3d(x - x.dot(d) * d); };
  const Eigen::Vector3d a = normal_part(c0 - o), b = normal_part(v);
  const double B = b.squaredNorm(), A = a.dot(b), C = a.squaredNorm() - r * r;
  double lo, hi;
  if (B == 0.0) {
    if (C > 0.0) return 0.0;
    lo = kOpen;
    hi = kClose;
  } else {
    const double disc = A * A - B * C;
    if (disc < 0.0) return 0.0;
    lo = (-A - std::sqrt(disc)) / B;
    hi = (-A + std::sqrt(disc)) / B;
  }
  return std::max(0.0, std::min(hi, kClose) - std::max(lo, kOpen)) / (kClose - kOpen);
}

Eigen::Vector3d to_d(const Vec3f& v) { return v.cast<double>(); }

// The level set the scenes below sample (the scene reader's defaults for a
// "shape" source: band 3 R, jitter and seed as SampleParams and seed 1).
PointCloud<3> sphere_points(const Vec3d& center) {
  const Sphere<3> sphere(center, kRadius);
  SampleParams<3> sp;
  sp.spacing = kSpacing;
  sp.band = 3.0f * 2.0f * kSpacing;
  sp.seed = 1;
  return sample_shape<3>(sphere, sp);
}

// The smallest and largest distance from the centre to the level set's zero
// set over 4000 directions (a Fibonacci sphere), widened by half their
// spread (directions between the samples) and the secant tolerance.
std::pair<double, double> level_set_radius_bracket() {
  LevelSetParams lp;
  lp.radius = 2.0f * kSpacing;
  auto ls = std::make_shared<const LevelSet<3>>(sphere_points(Vec3d::Zero()), lp);
  const LevelSetGeometry g(ls);
  double lo = 1e30, hi = 0.0;
  const int n = 4000;
  for (int i = 0; i < n; ++i) {
    const double z = 1.0 - (2.0 * i + 1.0) / n, s = std::sqrt(1.0 - z * z), phi = 2.399963229728653 * i;
    const Vec3f d(float(s * std::cos(phi)), float(s * std::sin(phi)), float(z));
    float t;
    REQUIRE(g.intersect_brute_force(Vec3f::Zero(), d, 0.0f, 10.0f, &t));
    lo = std::min(lo, double(t));
    hi = std::max(hi, double(t));
  }
  const double margin = 0.5 * (hi - lo) + g.tolerance();
  return {lo - margin, hi + margin};
}

// The inscribed radius of a convex triangulated sphere about the origin:
// the nearest face plane (its vertices lie on the sphere).
double inscribed_radius(const TriangleMesh& m) {
  double r = 1e30;
  for (const Face& f : m.faces) {
    const Vec3d a = m.vertices[f[0]], b = m.vertices[f[1]], c = m.vertices[f[2]];
    const Vec3d n = (b - a).cross(c - a).normalized();
    r = std::min(r, std::abs(n.dot(a)));
  }
  return r;
}

std::string scene_with(const std::string& materials, const std::string& shape, const std::string& extra = "") {
  return std::string("{\n  ") + kCamera + "\n  " + extra + "\"materials\": {" + materials + "},\n  \"shapes\": [" +
         shape + "]\n}\n";
}

// Checks every pixel's coverage (layer `img`, channel 0, mapped by `f`)
// against [coverage(r_lo), coverage(r_hi)] along each pixel's ray.
// Tolerance 2 / spp: the ray's times are the first spp points of a
// scrambled Sobol dimension, one in each of spp equal strata of the
// shutter, and a single interval of hit times (a convex ball swept
// linearly) then has at most its two end strata miscounted. The box filter
// of radius 1e-3 pixels moves a ray by 3e-5 world units, 1.5e-5 of the
// sweep: the extra 1e-4 covers it.
template <class RayOf, class Expect>
int check_scanline(const Image& img, RayOf&& ray_of, Expect&& expect, double r_lo, double r_hi) {
  const double tol = 2.0 / kSpp + 1e-4;
  int partial = 0;
  for (int x = 0; x < kWidth; ++x) {
    const auto [o, d] = ray_of(x);
    const double c_lo = expect(o, d, r_lo), c_hi = expect(o, d, r_hi);
    const double got = img.pixel(x, 0)[0];
    CHECK_MESSAGE(got >= std::min(c_lo, c_hi) - tol, "pixel ", x, ": ", got, " against [", c_lo, ", ", c_hi, "]");
    CHECK_MESSAGE(got <= std::max(c_lo, c_hi) + tol, "pixel ", x, ": ", got, " against [", c_lo, ", ", c_hi, "]");
    partial += (c_lo > 0.05 && c_hi < 0.95);
  }
  return partial;
}

}  // namespace

TEST_CASE("motion blur: a moving sphere's silhouette matches its analytic coverage") {
  const fs::path dir = scratch_dir("motion_blur");
  // A black backdrop (albedo 0: no coverage) far behind, and a second
  // moving sphere behind the camera: Embree keeps one BVH per kind of
  // geometry (static or moving, triangles or user), and a BVH of a single
  // leaf tests no box, which would hide bounds that do not follow the
  // motion. With these the moving shape's own bounds are tested.
  const std::string white = R"("white": {"type": "diffuse", "albedo": 1}, "black": {"type": "diffuse", "albedo": 0})";
  const std::string backdrop =
      R"({"type": "quad", "corner": [-20, -20, -30], "edge_u": [40, 0, 0], "edge_v": [0, 40, 0], "material": "black"},
         {"type": "sphere", "center": [0, 0, 20], "radius": 0.5, "material": "black", "velocity": [2, 0, 0]}, )";
  const Eigen::Vector3d c0(kCenterX, 0, 0), v(kSpeed, 0, 0);
  std::string shape;
  double r_lo = kRadius, r_hi = kRadius;
  SUBCASE("analytic sphere") {
    shape = R"({"type": "sphere", "center": [-0.5, 0, 0], "radius": 0.5, "material": "white", "velocity": [2, 0, 0]})";
    // Float roots: a relative 1e-6 of the radius.
    r_lo = kRadius * (1.0 - 1e-6);
    r_hi = kRadius * (1.0 + 1e-6);
  }
  SUBCASE("triangle mesh (Embree's two time steps)") {
    const TriangleMesh m = make_sphere_mesh(Vec3d::Zero(), kRadius, 24);
    std::ostringstream obj;
    obj.precision(17);
    for (const Vec3d& p : m.vertices) obj << "v " << p.x() << " " << p.y() << " " << p.z() << "\n";
    for (const Face& f : m.faces) obj << "f " << f[0] + 1 << " " << f[1] + 1 << " " << f[2] + 1 << "\n";
    write_text(dir / "ball.obj", obj.str());
    shape = R"({"type": "mesh", "file": "ball.obj", "smooth": false, "material": "white", "velocity": [2, 0, 0],
                "transform": {"translate": [-0.5, 0, 0]}})";
    // Between the inscribed ball and the circumscribed one (vertices on the
    // sphere; float vertices: 1e-6 more).
    r_lo = inscribed_radius(m) * (1.0 - 1e-6);
    r_hi = kRadius * (1.0 + 1e-6);
    REQUIRE(r_lo > 0.98 * kRadius);
  }
  SUBCASE("level set moved as a whole (a motion-blurred instance)") {
    shape = R"({"type": "level_set", "spacing": 0.05, "material": "white", "velocity": [2, 0, 0],
                "shape": {"type": "sphere", "center": [0, 0, 0], "radius": 0.5},
                "transform": {"translate": [-0.5, 0, 0]}})";
    std::tie(r_lo, r_hi) = level_set_radius_bracket();
  }
  SUBCASE("level set whose points carry the velocity (a PLY point cache with vx, vy, vz)") {
    PointCloud<3> cloud = sphere_points(Vec3d(kCenterX, 0, 0));
    cloud.enable_velocity();
    for (size_t i = 0; i < cloud.size(); ++i) cloud.velocity[0][i] = float(kSpeed);
    PlyInfo info;
    info.comments["kernel_radius"] = std::to_string(2.0f * kSpacing);
    write_ply((dir / "ball.ply").string(), cloud, info);
    shape = R"({"type": "level_set", "points": "ball.ply", "material": "white"})";
    // The same points as the bracket's level set, translated by exactly
    // representable -0.5: the same surface up to float rounding.
    std::tie(r_lo, r_hi) = level_set_radius_bracket();
  }
  CAPTURE(shape);
  write_text(dir / "scene.json", scene_with(white, backdrop + shape, R"("integrator": {"type": "normals", "spp": 256},)"));
  const RenderJob job = load_scene((dir / "scene.json").string());
  REQUIRE(job.camera.has_shutter());
  const RenderLayers out = render_job(job, {}).layers;
  const Camera cam(job.camera, kWidth, 1);
  auto ray_of = [&](int x) {
    const Ray r = cam.generate_ray(Vec2f(float(x) + 0.5f, 0.5f), Vec2f::Zero());
    return std::pair{to_d(r.o), Eigen::Vector3d(to_d(r.d).normalized())};
  };
  auto expect = [&](const Eigen::Vector3d& o, const Eigen::Vector3d& d, double r) { return coverage(o, d, c0, v, r); };
  const int partial = check_scanline(out.albedo, ray_of, expect, r_lo, r_hi);
  // The sweep of 2 units over a 1-unit ball leaves most pixels partly covered.
  CHECK(partial >= 30);
}

TEST_CASE("motion blur: the path tracer's bounces keep the camera ray's time (a moving ball seen in a mirror)") {
  // A mirror (colour 1: reflectance 1) in the plane y + z = 0 turns the
  // camera's rays (-z) up (+y), towards a black ball at y = 3 moving along
  // x, under a constant white sky: each pixel is 1 - the coverage of its
  // reflected ray.
  const fs::path dir = scratch_dir("motion_blur_mirror");
  const std::string materials =
      R"("mirror": {"type": "conductor", "color": 1, "roughness": 0}, "black": {"type": "diffuse", "albedo": 0})";
  const std::string shapes =
      R"({"type": "quad", "corner": [-3, -1, 1], "edge_u": [6, 0, 0], "edge_v": [0, 2, -2], "material": "mirror"},
         {"type": "sphere", "center": [-0.5, 3, 0], "radius": 0.5, "material": "black", "velocity": [2, 0, 0]})";
  write_text(dir / "scene.json",
             scene_with(materials, shapes,
                        R"("integrator": {"type": "path", "spp": 256, "max_depth": 3},
  "lights": [{"type": "environment", "radiance": 1}],
  )"));
  const RenderJob job = load_scene((dir / "scene.json").string());
  const RenderLayers out = render_job(job, {}).layers;
  const Camera cam(job.camera, kWidth, 1);
  const Eigen::Vector3d n = Eigen::Vector3d(0, 1, 1).normalized();
  auto ray_of = [&](int x) {
    const Ray r = cam.generate_ray(Vec2f(float(x) + 0.5f, 0.5f), Vec2f::Zero());
    const Eigen::Vector3d o = to_d(r.o), d = to_d(r.d).normalized();
    const double s = -o.dot(n) / d.dot(n);  // the plane through the origin
    return std::pair{Eigen::Vector3d(o + s * d), Eigen::Vector3d(d - 2.0 * d.dot(n) * n)};
  };
  const Eigen::Vector3d c0(kCenterX, 3, 0), v(kSpeed, 0, 0);
  auto expect = [&](const Eigen::Vector3d& o, const Eigen::Vector3d& d, double r) {
    return 1.0 - coverage(o, d, c0, v, r);
  };
  const int partial = check_scanline(out.color, ray_of, expect, kRadius * (1.0 - 1e-5), kRadius * (1.0 + 1e-5));
  CHECK(partial >= 30);
}

TEST_CASE("motion blur: a shutter of zero length renders bit-identically to none") {
  const fs::path dir = scratch_dir("motion_blur_closed");
  std::ifstream in(fs::path(PBLS_SOURCE_DIR) / "tests" / "render" / "scenes" / "cornell.json");
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string plain = ss.str();
  const std::string key = R"("fov": 40)";
  REQUIRE(plain.find(key) != std::string::npos);
  std::string closed = plain;
  closed.replace(closed.find(key), key.size(), R"("fov": 40, "shutter": [0, 0])");
  write_text(dir / "plain.json", plain);
  write_text(dir / "closed.json", closed);
  SceneOverrides over;
  over.spp = 8;
  const RenderLayers a = test::render_file((dir / "plain.json").string(), over);
  const RenderLayers b = test::render_file((dir / "closed.json").string(), over);
  REQUIRE(a.color.data().size() == b.color.data().size());
  CHECK(a.color.data() == b.color.data());
  CHECK(a.variance.data() == b.variance.data());
  // The guard: an open shutter on the same static scene draws one more
  // dimension per sample, so the noise (not the expectation) changes.
  std::string open = plain;
  open.replace(open.find(key), key.size(), R"("fov": 40, "shutter": [0, 0.01])");
  write_text(dir / "open.json", open);
  const RenderLayers c = test::render_file((dir / "open.json").string(), over);
  CHECK(a.color.data() != c.color.data());
}

TEST_CASE("motion blur: renders are the same for any thread count") {
  const fs::path dir = scratch_dir("motion_blur_threads");
  PointCloud<3> cloud = sphere_points(Vec3d(-0.3, 0.0, 0.0));
  cloud.enable_velocity();
  // A non-uniform velocity (a shear): the per-point path off its exact case.
  for (size_t i = 0; i < cloud.size(); ++i) {
    cloud.velocity[0][i] = 1.0f + cloud.pos[1][i];
    cloud.velocity[1][i] = 0.3f;
  }
  PlyInfo info;
  info.comments["kernel_radius"] = std::to_string(2.0f * kSpacing);
  write_ply((dir / "ball.ply").string(), cloud, info);
  write_text(dir / "scene.json", R"({
  "camera": {"type": "pinhole", "eye": [0, 0, 5], "target": [0, 0, 0], "fov": 30, "shutter": [-0.1, 0.2]},
  "film": {"resolution": [40, 30]},
  "integrator": {"type": "path", "spp": 8, "max_depth": 4},
  "materials": {"white": {"type": "diffuse", "albedo": 0.8}},
  "lights": [{"type": "environment", "radiance": 1}],
  "shapes": [
    {"type": "level_set", "points": "ball.ply", "material": "white"},
    {"type": "sphere", "center": [0.6, 0.2, 0], "radius": 0.3, "material": "white", "velocity": [0, -1, 0]},
    {"type": "quad", "corner": [-3, -1, -3], "edge_u": [0, 0, 6], "edge_v": [6, 0, 0], "material": "white"}
  ]
})");
  const RenderLayers one = test::render_file((dir / "scene.json").string(), {}, 1);
  const RenderLayers two = test::render_file((dir / "scene.json").string(), {}, 2);
  CHECK(one.color.data() == two.color.data());
  CHECK(test::image_mean(one.color) > 0.1);
}

TEST_CASE("motion blur: point velocities move a level set exactly when uniform, to first order when sheared") {
  // Points moving with their velocities v_j = A x_j + b carry the sphere
  // |x - c0| = r to the ellipsoid M (x - c0) + c0 + tau (A c0 + b), M = I + tau A,
  // whose ray from its centre m along unit d meets it at r / |M^-1 d|. The
  // level set's phi(x, tau) (level_set_geometry.h) is exact for A = 0 and
  // first order in tau otherwise, on top of the static interpolant's own
  // error (measured at tau = 0).
  const Vec3d c0(0.2, -0.1, 0.0);
  auto max_error = [&](const Eigen::Matrix3d& A, const Eigen::Vector3d& b, double tau) {
    PointCloud<3> cloud = sphere_points(c0);
    cloud.enable_velocity();
    for (size_t i = 0; i < cloud.size(); ++i) {
      const Eigen::Vector3d x(cloud.pos[0][i], cloud.pos[1][i], cloud.pos[2][i]);
      const Eigen::Vector3d u = A * x + b;
      for (int k = 0; k < 3; ++k) cloud.velocity[size_t(k)][i] = float(u[k]);
    }
    LevelSetParams lp;
    lp.radius = 2.0f * kSpacing;
    const LevelSetGeometry g(std::make_shared<const LevelSet<3>>(std::move(cloud), lp));
    REQUIRE(g.has_velocity());
    const Eigen::Matrix3d M = Eigen::Matrix3d::Identity() + tau * A;
    const Eigen::Vector3d m = c0 + tau * (A * c0 + b);
    double err = 0.0;
    const int n = 200;
    for (int i = 0; i < n; ++i) {
      const double z = 1.0 - (2.0 * i + 1.0) / n, s = std::sqrt(1.0 - z * z), phi = 2.399963229728653 * i;
      const Eigen::Vector3d d(s * std::cos(phi), s * std::sin(phi), z);
      float t;
      REQUIRE(g.intersect_brute_force(m.cast<float>(), d.cast<float>(), 0.0f, 10.0f, &t, float(tau)));
      err = std::max(err, std::abs(double(t) - kRadius / (M.inverse() * d).norm()));
    }
    return err;
  };
  const Eigen::Vector3d b(0.7, -0.4, 0.3);
  const double still = max_error(Eigen::Matrix3d::Zero(), b, 0.0);
  // A uniform velocity: within the static error (plus float rounding of the
  // moved positions, 1e-6).
  for (double tau : {-0.3, 0.25}) {
    const double e = max_error(Eigen::Matrix3d::Zero(), b, tau);
    CAPTURE(tau);
    CHECK(e <= still + 1e-6);
  }
  // A shear u = (1.5 y, 0, 0) + b: the errors at tau, tau / 2, tau / 4
  // vanish at least linearly in tau. Two parts: tau |Du| delta, delta the
  // offset of the Dolbow-weighted mean of the points' positions from the
  // evaluation point (the weighted velocity reproduces constants, not
  // linear fields; delta shrinks with the spacing), and the fixed-point
  // step's tau^2 |Du| |u - c|. Measured orders are near 1 (1.2 and 1.0 at
  // this spacing); the bounds [0.8, 2.4] admit either part dominating and
  // reject an error that does not vanish with tau. The static error
  // (`still`) is well below the smallest of them.
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  A(0, 1) = 1.5;
  const double e1 = max_error(A, b, 0.2), e2 = max_error(A, b, 0.1), e3 = max_error(A, b, 0.05);
  MESSAGE("static error ", still, "; sheared: ", e1, ", ", e2, ", ", e3);
  REQUIRE(e3 > 5.0 * still);
  const double p1 = std::log2(e1 / e2), p2 = std::log2(e2 / e3);
  CHECK(p1 >= 0.8);
  CHECK(p1 <= 2.4);
  CHECK(p2 >= 0.8);
  CHECK(p2 <= 2.4);
  // And small: below a tenth of a spacing at a motion of 0.2 s x 1.5 / s.
  CHECK(e1 < 0.1 * kSpacing);
}
