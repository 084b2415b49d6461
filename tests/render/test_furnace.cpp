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

// --------------------------------------------------------------------------
// Rough dielectrics, absorption inside dielectrics, two-sided shading

namespace {

// The uv_sphere wound inside out: every face's corners reversed, so its
// geometric normals point into the sphere, as meshes from some exporters
// arrive.
TriangleMesh inward_uv_sphere(int n_phi, int n_theta) {
  TriangleMesh m = uv_sphere(n_phi, n_theta);
  for (Face& f : m.faces) std::swap(f[1], f[2]);
  return m;
}

int diffuse(Scene& scene, float albedo, bool two_sided = true) {
  DiffuseParams p;
  p.albedo = Spectrum::Constant(albedo);
  p.two_sided = two_sided;
  return scene.add_material(std::make_shared<const Diffuse>(p));
}

int dielectric(Scene& scene, float ior, float roughness, const Spectrum& absorption = Spectrum::Zero()) {
  DielectricParams p;
  p.ior = ior;
  p.roughness = roughness;
  p.absorption = absorption;
  return scene.add_material(std::make_shared<const Dielectric>(p));
}

// A narrow camera on the z axis looking down -z at the origin, in the
// uniform environment of radiance 1. Camera rays leave at most (size / 2 +
// 1.5) pixels (the Gaussian filter's radius) of fov / size each from the
// axis: 0.44 degrees for 4 pixels over 0.5 degrees, where a path length d
// along the axis becomes d / cos(theta) <= d (1 + 3e-5).
RenderLayers render_axis(Scene& scene, int size, int spp, int max_depth, float fov_degrees) {
  scene.add_light(std::make_shared<const ConstantEnvironment>(Spectrum::Ones()));
  scene.commit();
  CameraParams cp;
  cp.eye = Vec3f(0, 0, 5);
  cp.target = Vec3f::Zero();
  cp.up = Vec3f(0, 1, 0);
  cp.fov_degrees = fov_degrees;
  RenderSettings s;
  s.width = s.height = size;
  s.spp = spp;
  s.seed = 5;
  s.variance = true;
  const Camera cam(cp, s.width, s.height);
  IntegratorParams ip;
  ip.max_depth = max_depth;
  const auto integrator = make_integrator(ip, scene);
  RenderStats stats;
  RenderLayers out = pbls::render::render(scene, cam, Filter(), *integrator, s, &stats);
  CHECK(stats.nan_samples == 0);
  return out;
}

}  // namespace

// The microfacet dielectric is a single-scattering model: it loses the
// light that would scatter more than once among the facets, a few percent
// per interface at roughness 0.3 (tests/shading measure the BSDF's energy
// albedo), and must gain none. Rough refraction in and out of the sphere
// scales radiance by 1 / eta^2 and eta^2; were either factor or a
// Jacobian wrong the furnace would glow above 1 or darken far more. So:
// the image mean is below 1 (plus 4 standard errors of noise, ~0.002),
// and above 0.9, since every path crosses at most a few interfaces before
// escaping (the measured mean is given in the test's message). At
// roughness 0.05 (alpha 0.0025, close to the smooth limit) the loss per
// interface is below 0.1% and the sphere must be within 0.5% of invisible.
TEST_CASE("furnace: a rough dielectric sphere loses a little energy and gains none") {
  for (const float r : {0.05f, 0.3f}) {
    Scene scene(0);
    scene.add_sphere(Vec3f::Zero(), 1.0f, dielectric(scene, 1.5f, r));
    const Furnace f = render_furnace(scene, 256, 64);
    INFO("roughness " << r << ": mean " << f.mean);
    CHECK(f.nan_samples == 0);
    CHECK(f.mean < 1.0 + 0.002);
    CHECK(f.mean > (r < 0.1f ? 0.995 : 0.9));
    CHECK(f.hit_pixels >= int(sphere_coverage(1.0) * 256.0));
  }
}

// Beer-Lambert through a slab of thickness d with ior 1 (no refraction, no
// reflection, F = 0): every camera ray sees the environment through the
// slab, exp(-sigma d) per channel. Two one-sided quads bound the slab,
// their fronts facing out (+z towards the camera at z = 5, -z away), so
// the path enters at the front and leaves at the back. Checked for three
// thicknesses and three coefficients: -ln(pixel) / d must be sigma in
// every pixel, to 2e-4 relative (the 1 / cos(theta) spread is 1e-5, float
// exp and the path length's rounding well below that); a path that were
// not attenuated, or attenuated outside or twice, is off by 100% or more.
TEST_CASE("Beer-Lambert: a slab of index 1 transmits exactly exp(-sigma d)") {
  const Spectrum sigma(0.2f, 1.0f, 3.0f);
  for (const float d : {0.25f, 1.0f, 2.0f}) {
    Scene scene(0);
    const int mat = dielectric(scene, 1.0f, 0.0f, sigma);
    scene.add_quad(Vec3f(-50, -50, 0.5f * d), Vec3f(100, 0, 0), Vec3f(0, 100, 0), mat);
    scene.add_quad(Vec3f(-50, -50, -0.5f * d), Vec3f(0, 100, 0), Vec3f(100, 0, 0), mat);
    const RenderLayers out = render_axis(scene, 4, 4, 8, 0.5f);
    double worst = 0.0;
    for (int y = 0; y < 4; ++y) {
      for (int x = 0; x < 4; ++x) {
        for (int c = 0; c < 3; ++c) {
          const double v = out.color.pixel(x, y)[c];
          REQUIRE(v > 0.0);
          worst = std::max(worst, std::abs(-std::log(v) / d - sigma[c]) / sigma[c]);
        }
      }
    }
    MESSAGE("slab d = ", d, ": largest relative error of -ln(T) / d against sigma ", worst);
    CHECK(worst < 2e-4);
  }
}

// A glass sphere (ior 1.5, radius 1) seen through its centre at normal
// incidence: the environment arrives by every chain of reflections and
// refractions along the axis. With F = ((1.5 - 1) / (1.5 + 1))^2 = 0.04
// at both faces and a = exp(-2 sigma) per crossing of the diameter, the
// reflected light F and the light transmitted after any number k of
// internal reflections, out of either side, sum to
//   F + (1 - F)^2 a sum_k (F a)^k = F + (1 - F)^2 a / (1 - F a)
// (out the back after even k, out the front after odd k; both see the
// environment's radiance 1). This checks the medium across internal
// reflections: a reflection inside must not leave the medium. The
// render is a Monte Carlo estimate (the lobe choice and Russian
// roulette): within 4 standard errors from its variance layer. One pixel
// over 0.05 degrees: rays within 0.1 degrees of the axis meet the sphere
// within 0.5 degrees of normal incidence, changing a and F by < 1e-4.
TEST_CASE("Beer-Lambert: an absorbing glass sphere along its axis, internal reflections included") {
  const Spectrum sigma(0.05f, 0.4f, 1.5f);
  Scene scene(0);
  scene.add_sphere(Vec3f::Zero(), 1.0f, dielectric(scene, 1.5f, 0.0f, sigma));
  constexpr int spp = 16384;
  const RenderLayers out = render_axis(scene, 1, spp, 256, 0.05f);
  const double f = 0.04;
  for (int c = 0; c < 3; ++c) {
    const double a = std::exp(-2.0 * sigma[c]);
    const double expected = f + (1 - f) * (1 - f) * a / (1 - f * a);
    const double v = out.color.pixel(0, 0)[c];
    const double err = std::sqrt(out.variance.pixel(0, 0)[c]);
    INFO("channel " << c << ": rendered " << v << " +- " << err << ", analytic " << expected);
    CHECK(std::abs(v - expected) < 4.0 * err + 1e-5);
    // The interval must be able to tell absorption from none.
    CHECK(4.0 * err < 0.2 * (1.0 - expected));
  }
}

// An albedo-0.5 diffuse convex object in the furnace: every reflected ray
// escapes to the environment, so a camera sample that hits renders 0.5
// and one that misses 1. So colour + albedo = 1 in expectation, per pixel
// and over the image (the albedo layer is 0.5 x the hit fraction),
// whichever way the mesh is wound, when the material is two-sided (the
// default). One-sided, the inward-wound sphere shows its back: black, so
// colour + 2 albedo = 1. Noise: the image mean at 64 samples per pixel is
// within ~0.001 of its expectation; 0.003 is three times that. The wrong
// behaviour is off by half the covered fraction, 0.3 on the image mean.
TEST_CASE("two-sided: an inward-wound diffuse mesh sphere renders like the outward one, black when one-sided") {
  struct Case {
    bool inward, two_sided;
  };
  double means[2] = {0.0, 0.0};
  for (const Case c : {Case{false, true}, Case{true, true}, Case{true, false}}) {
    Scene scene(0);
    scene.add_mesh(c.inward ? inward_uv_sphere(48, 24) : uv_sphere(48, 24), Transform{},
                   diffuse(scene, 0.5f, c.two_sided));
    const Furnace f = render_furnace(scene, 64, 8);
    // f.coverage is the albedo layer's mean: 0.5 x the hit fraction.
    const double k = c.two_sided ? 1.0 : 2.0;
    INFO((c.inward ? "inward" : "outward") << (c.two_sided ? ", two-sided" : ", one-sided") << ": mean " << f.mean
                                           << ", albedo layer " << f.coverage);
    CHECK(f.nan_samples == 0);
    CHECK(std::abs(f.mean + k * f.coverage - 1.0) < 0.003);
    CHECK(f.coverage > 0.45 * sphere_coverage(1.0));
    if (c.two_sided) means[c.inward ? 1 : 0] = f.mean;
  }
  CHECK(std::abs(means[0] - means[1]) < 0.003);
}

// Next-event estimation inside a medium. A slab of index 1 from z = -1 to
// 1 (sigma per channel) holds a diffuse quad at z = 0 and a small sphere
// light at distance D = sqrt(1.25) from the quad's centre, with no other
// light; the camera looks down the axis at the quad's centre from
// outside. Without reflection at the interfaces (F = 0), every path that
// carries light runs camera -> quad (a length 1 inside) -> the light's
// visible cap: the pixel is exp(-sigma (1 + D_eff)) times its value with
// sigma = 0. The cap of a sphere of radius r seen from afar is a disk whose
// points lie sqrt(r^2 - rho^2) nearer than the centre, 2 r / 3 on average
// over the disk, so D_eff = D - 2 r / 3 (r = 0.02), to second order in
// sigma r (1e-4). The two renders share their seed, so their noise mostly
// cancels in the ratio (measured: within 6e-5 of the formula in every
// channel); 0.5% is the bound. Leaving out the 2 r / 3 would be off by
// 0.7% in red; shadow rays that ignored the medium by exp(sigma D), 75%.
TEST_CASE("Beer-Lambert: next-event estimation to a light inside the medium is attenuated") {
  const Spectrum sigma(0.5f, 0.2f, 0.05f);
  auto render_with = [](const Spectrum& s) {
    Scene scene(0);
    const int slab = dielectric(scene, 1.0f, 0.0f, s);
    scene.add_quad(Vec3f(-50, -50, 1), Vec3f(100, 0, 0), Vec3f(0, 100, 0), slab);
    scene.add_quad(Vec3f(-50, -50, -1), Vec3f(0, 100, 0), Vec3f(100, 0, 0), slab);
    scene.add_quad(Vec3f(-0.5f, -0.5f, 0), Vec3f(1, 0, 0), Vec3f(0, 1, 0), diffuse(scene, 0.8f));
    SphereLightParams lp;
    lp.centre = Vec3f(1.0f, 0.0f, 0.5f);
    lp.radius = 0.02f;
    lp.radiance = Spectrum::Constant(100.0f);
    const int id = scene.add_light(std::make_shared<const SphereLight>(lp));
    scene.add_sphere(lp.centre, lp.radius, -1, id);
    scene.commit();
    CameraParams cp;
    cp.eye = Vec3f(0, 0, 5);
    cp.target = Vec3f::Zero();
    cp.up = Vec3f(0, 1, 0);
    cp.fov_degrees = 0.05f;
    RenderSettings rs;
    rs.width = rs.height = 1;
    rs.spp = 4096;
    rs.seed = 9;
    const Camera cam(cp, rs.width, rs.height);
    const auto integrator = make_integrator(IntegratorParams{}, scene);
    RenderStats stats;
    const RenderLayers out = pbls::render::render(scene, cam, Filter(), *integrator, rs, &stats);
    CHECK(stats.nan_samples == 0);
    return Spectrum(out.color.pixel(0, 0)[0], out.color.pixel(0, 0)[1], out.color.pixel(0, 0)[2]);
  };
  const Spectrum clear = render_with(Spectrum::Zero()), murky = render_with(sigma);
  const double d = std::sqrt(1.25);
  for (int c = 0; c < 3; ++c) {
    const double expected = std::exp(-double(sigma[c]) * (1.0 + d - 2.0 * 0.02 / 3.0));
    INFO("channel " << c << ": clear " << clear[c] << ", absorbing " << murky[c] << ", ratio " << murky[c] / clear[c]
                    << ", analytic " << expected);
    REQUIRE(clear[c] > 0.0f);
    CHECK(std::abs(murky[c] / clear[c] / expected - 1.0) < 0.005);
  }
}
