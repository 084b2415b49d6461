// White furnace tests (the self-checks of pbrt and Mitsuba): in a uniform
// environment of radiance 1, a closed object that neither absorbs nor emits
// is invisible, every pixel renders as 1. A diffuse albedo-1 sphere checks
// next-event estimation, the BSDF sampling and their MIS weights together
// (a missing weight double counts, a wrong pdf biases); a dielectric sphere
// checks that refraction, total internal reflection and the 1/eta^2
// radiance scaling conserve energy along delta paths.
#include "render/shading/lights.h"
#include "render/shading/materials.h"
#include "render/tracing/renderer.h"

#include "pbls/core/sampling.h"
#include "pbls/core/shapes.h"

#include <doctest/doctest.h>

#include <cmath>

using namespace pbls;
using namespace pbls::render;

namespace {

std::shared_ptr<const LevelSetGeometry> unit_sphere_level_set() {
  SampleParams<3> sp;
  sp.spacing = 0.05f;
  LevelSetParams lp;
  lp.radius = 0.1f;
  auto ls = std::make_shared<const LevelSet<3>>(sample_shape<3>(Sphere<3>(Vec3d::Zero(), 1.0), sp), lp);
  return std::make_shared<const LevelSetGeometry>(ls);
}

// A closed UV sphere with flat (geometric) normals, so that its shading is
// exactly that of its triangles.
TriangleMesh uv_sphere(int n_phi, int n_theta) {
  TriangleMesh m;
  for (int j = 0; j <= n_theta; ++j) {
    const double th = M_PI * j / n_theta;
    for (int i = 0; i < n_phi; ++i) {
      const double ph = 2.0 * M_PI * i / n_phi;
      m.vertices.emplace_back(float(std::sin(th) * std::cos(ph)), float(std::sin(th) * std::sin(ph)),
                              float(std::cos(th)));
    }
  }
  auto id = [&](int i, int j) { return uint32_t(j * n_phi + (i % n_phi)); };
  for (int j = 0; j < n_theta; ++j) {
    for (int i = 0; i < n_phi; ++i) {
      // Counter-clockwise seen from outside (theta grows downwards from +z).
      if (j > 0) m.faces.push_back({id(i, j), id(i, j + 1), id(i + 1, j)});
      if (j + 1 < n_theta) m.faces.push_back({id(i + 1, j), id(i, j + 1), id(i + 1, j + 1)});
    }
  }
  return m;
}

struct Furnace {
  double mean = 0.0;      // over pixels and channels
  double mean_abs = 0.0;  // mean |pixel - 1|
  double max_abs = 0.0;
  uint64_t nan_samples = 0;
  // An object that is never hit also renders as 1 in the furnace, so the
  // tests check that it was hit: `coverage` is the mean over pixels of the
  // fraction of camera samples that hit (the depth layer, 0 for a miss, is
  // > 0 exactly where a sample hit; its per-pixel mean is not a fraction, so
  // the fraction comes from the albedo layer of a white material, which is
  // 1 for a hit and 0 for a miss), `hit_pixels` the pixels any sample hit.
  double coverage = 0.0;
  int hit_pixels = 0;
};

constexpr double kPi = 3.14159265358979323846;
const Vec3f kEye(0.3f, -0.2f, 3.2f);
constexpr double kFovDegrees = 40.0;

// The fraction of the square image that a sphere of radius r at the origin
// covers, seen from kEye looking at its centre: its silhouette is a circle
// of half-angle asin(r / d), whose tangent-space radius tan(asin(r / d))
// against the image's half-width tan(fov / 2) gives the area ratio
// pi tan^2(asin(r / d)) / (2 tan(fov / 2))^2 (0.633 for the unit sphere).
double sphere_coverage(double r) {
  const double d = kEye.cast<double>().norm();
  const double t = std::tan(std::asin(r / d)), half = std::tan(kFovDegrees * kPi / 360.0);
  return kPi * t * t / (4.0 * half * half);
}

Furnace render_furnace(Scene& scene, int spp, int max_depth) {
  scene.add_light(std::make_shared<const ConstantEnvironment>(Spectrum::Ones()));
  scene.commit();
  CameraParams cp;
  cp.eye = kEye;
  cp.target = Vec3f::Zero();
  cp.fov_degrees = float(kFovDegrees);  // the sphere fills most of the frame
  RenderSettings s;
  s.width = s.height = 16;
  s.albedo = s.depth = true;
  s.spp = spp;
  s.seed = 17;
  const Camera cam(cp, s.width, s.height);
  IntegratorParams ip;
  ip.max_depth = max_depth;
  const auto integrator = make_integrator(ip, scene);
  RenderStats stats;
  const RenderLayers out = pbls::render::render(scene, cam, Filter(), *integrator, s, &stats);
  Furnace f;
  for (float v : out.color.data()) {
    f.mean += v;
    f.mean_abs += std::abs(v - 1.0);
    f.max_abs = std::max(f.max_abs, std::abs(double(v) - 1.0));
  }
  const double n = double(out.color.data().size());
  f.mean /= n;
  f.mean_abs /= n;
  f.nan_samples = stats.nan_samples;
  for (size_t i = 0; i < out.depth.data().size(); ++i) {
    f.coverage += out.albedo.data()[3 * i];
    f.hit_pixels += out.depth.data()[i] > 0.0f;
  }
  f.coverage /= double(out.depth.data().size());
  MESSAGE("furnace: mean ", f.mean, ", mean |v - 1| ", f.mean_abs, ", max |v - 1| ", f.max_abs, ", coverage ",
          f.coverage, ", ", f.hit_pixels, " pixels hit");
  return f;
}

int white_diffuse(Scene& scene) {
  DiffuseParams p;
  p.albedo = Spectrum::Ones();
  return scene.add_material(std::make_shared<const Diffuse>(p));
}

// The silhouette: about 45 of the 256 pixels straddle its edge, each with
// a hit fraction known to about 0.5 / sqrt(spp) = 0.03 at 256 samples (less
// at 64 with the filter's spread), so the mean over the image is within
// 0.002 of the analytic fraction from noise and the pixel-centre placement;
// 0.01 is that with a margin of five, while a missed or a doubled surface
// is off by 0.6. Every pixel inside the circle is hit.
void check_sphere_coverage(const Furnace& f) {
  CHECK(std::abs(f.coverage - sphere_coverage(1.0)) < 0.01);
  CHECK(f.hit_pixels >= int(sphere_coverage(1.0) * 256.0));
}

}  // namespace

// 1% per pixel on average at 256 samples: the stratified estimator's pixel
// means measure about 0.002 from 1 here (seed fixed), so the bound has a
// margin of five for noise; a dropped MIS weight gives about 2, a missing
// next-event term about 0.5.
TEST_CASE("furnace: an albedo-1 diffuse level-set sphere vanishes in a uniform environment") {
  Scene scene(0);
  scene.add_level_set(unit_sphere_level_set(), Transform{}, white_diffuse(scene));
  const Furnace f = render_furnace(scene, 256, 8);
  CHECK(f.nan_samples == 0);
  CHECK(std::abs(f.mean - 1.0) < 0.005);
  CHECK(f.mean_abs < 0.01);
  check_sphere_coverage(f);
}

TEST_CASE("furnace: an albedo-1 diffuse mesh sphere vanishes in a uniform environment") {
  Scene scene(0);
  scene.add_mesh(uv_sphere(48, 24), Transform{}, white_diffuse(scene));
  const Furnace f = render_furnace(scene, 256, 8);
  CHECK(f.nan_samples == 0);
  CHECK(std::abs(f.mean - 1.0) < 0.005);
  CHECK(f.mean_abs < 0.01);
  check_sphere_coverage(f);
}

// Every path through the glass is a chain of delta events with weight
// exactly 1 overall, so each sample is 1 up to rounding, provided Russian
// roulette does not mistake the 1/eta^2 inside the glass for absorption
// (it would stay unbiased but add noise); the depth limit is high enough
// that no path is cut off by it here.
TEST_CASE("furnace: a dielectric level-set sphere conserves energy") {
  Scene scene(0);
  DielectricParams p;
  p.ior = 1.5f;
  scene.add_level_set(unit_sphere_level_set(), Transform{}, scene.add_material(std::make_shared<const Dielectric>(p)));
  const Furnace f = render_furnace(scene, 64, 64);
  CHECK(f.nan_samples == 0);
  CHECK(std::abs(f.mean - 1.0) < 1e-4);
  CHECK(f.max_abs < 1e-4);
  check_sphere_coverage(f);
}

// A thin two-sided sheet in the furnace: each side sees a hemisphere of
// radiance 1, so an albedo-1 diffuse quad renders as 1 from the front and
// from behind; shading only its front side would leave the back black.
TEST_CASE("furnace: a two-sided diffuse quad vanishes seen from either side") {
  for (float side : {1.0f, -1.0f}) {
    Scene scene(0);
    // Normal edge_u x edge_v = side * +z, the camera looks from +z.
    scene.add_quad(Vec3f(-3, -3 * side, 0), Vec3f(6, 0, 0), Vec3f(0, 6 * side, 0), white_diffuse(scene));
    const Furnace f = render_furnace(scene, 64, 8);
    CHECK(std::abs(f.mean - 1.0) < 0.005);
    CHECK(f.mean_abs < 0.01);
    // The 6 x 6 quad fills the view (1.2 wide at this distance).
    CHECK(f.coverage == doctest::Approx(1.0).epsilon(1e-6));
    CHECK(f.hit_pixels == 256);
  }
}
