// Reconstruction filters (their samples must have the filter's density)
// and cameras (pinhole geometry, thin-lens focus).
#include "render/tracing/camera.h"
#include "render/tracing/film.h"

#include "pbls/base/error.h"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <vector>

using namespace pbls;
using namespace pbls::render;

namespace {

// Kolmogorov-Smirnov distance between the 1D marginal of the filter's
// samples and a CDF, over a stratified set of u (deterministic); the
// stratification makes the distance O(1/n) for an exact sampler.
double ks_distance(const Filter& f, const std::function<double(double)>& cdf) {
  const int n = 20000;
  std::vector<double> x(n);
  for (int i = 0; i < n; ++i) x[size_t(i)] = f.sample(Vec2f((float(i) + 0.5f) / float(n), 0.5f)).x();
  std::sort(x.begin(), x.end());
  double d = 0.0;
  for (int i = 0; i < n; ++i) {
    const double c = cdf(x[size_t(i)]);
    d = std::max(d, std::max(std::abs(c - double(i) / n), std::abs(c - double(i + 1) / n)));
  }
  return d;
}

}  // namespace

TEST_CASE("film: box, tent and Gaussian filters sample their own densities") {
  FilterParams p;
  p.type = FilterType::Box;
  p.radius = 0.5f;
  CHECK(ks_distance(Filter(p), [](double x) { return std::clamp(x + 0.5, 0.0, 1.0); }) < 1e-3);
  p.type = FilterType::Tent;
  p.radius = 1.0f;
  CHECK(ks_distance(Filter(p), [](double x) {
          return x < 0 ? 0.5 * (1 + x) * (1 + x) : 1.0 - 0.5 * (1 - x) * (1 - x);
        }) < 1e-3);
  p.type = FilterType::Gaussian;
  p.radius = 1.5f;
  p.sigma = 0.5f;
  const double s = 0.5, r = 1.5, er = std::erf(r / (s * std::sqrt(2.0)));
  CHECK(ks_distance(Filter(p), [&](double x) { return 0.5 * (1.0 + std::erf(x / (s * std::sqrt(2.0))) / er); }) <
        1e-3);
  // Every offset stays inside the footprint, and the axes are independent.
  const Filter g(p);
  for (int i = 0; i < 1000; ++i) {
    const Vec2f o = g.sample(Vec2f(float(i % 37) / 37.0f, float(i % 101) / 101.0f));
    CHECK(std::abs(o.x()) <= 1.5f);
    CHECK(std::abs(o.y()) <= 1.5f);
  }
  CHECK(g.sample(Vec2f(0.5f, 0.5f)).norm() < 1e-6f);
  p.radius = 0.0f;
  CHECK_THROWS_AS(Filter{p}, Error);
}

TEST_CASE("camera: pinhole rays follow the look-at frame and the vertical field of view") {
  CameraParams p;
  p.eye = Vec3f(1, 2, 3);
  p.target = Vec3f(1, 2, -1);
  p.up = Vec3f(0, 1, 0);
  p.fov_degrees = 60.0f;
  const Camera cam(p, 200, 100);
  const Ray centre = cam.generate_ray(Vec2f(100, 50), Vec2f::Zero());
  CHECK((centre.o - p.eye).norm() == doctest::Approx(0.0f));
  CHECK(centre.d.dot(Vec3f(0, 0, -1)) == doctest::Approx(1.0f));
  // The top edge's centre is fov / 2 above the axis; the right edge is at
  // the horizontal angle atan(aspect tan(fov / 2)).
  const Ray top = cam.generate_ray(Vec2f(100, 0), Vec2f::Zero());
  CHECK(std::acos(top.d.dot(centre.d)) == doctest::Approx(kPi / 6.0f).epsilon(1e-5));
  CHECK(top.d.y() > 0.0f);
  const Ray right = cam.generate_ray(Vec2f(200, 50), Vec2f::Zero());
  CHECK(std::acos(right.d.dot(centre.d)) == doctest::Approx(std::atan(2.0f * std::tan(kPi / 6.0f))).epsilon(1e-5));
  CHECK(right.d.x() > 0.0f);
}

TEST_CASE("camera: thin-lens rays through one film point meet on the plane of focus") {
  CameraParams p;
  p.eye = Vec3f(0, 0, 5);
  p.target = Vec3f(0, 0, 0);
  p.aperture_radius = 0.2f;
  p.focus_distance = 3.0f;
  const Camera cam(p, 64, 64);
  CameraParams pin = p;
  pin.aperture_radius = 0.0f;
  const Camera pinhole(pin, 64, 64);
  const Vec2f film(10.3f, 50.7f);
  const Ray chief = pinhole.generate_ray(film, Vec2f::Zero());
  const Vec3f focus = chief.at(3.0f / chief.d.dot(Vec3f(0, 0, -1)));
  double spread = 0.0;
  for (int i = 0; i < 64; ++i) {
    const Ray r = cam.generate_ray(film, Vec2f((float(i % 8) + 0.5f) / 8.0f, (float(i / 8) + 0.5f) / 8.0f));
    CHECK((r.o - p.eye).norm() <= 0.2f + 1e-5f);
    spread = std::max(spread, double((r.o - p.eye).norm()));
    const float t = (focus.z() - r.o.z()) / r.d.z();
    CHECK((r.at(t) - focus).norm() < 1e-4f);
  }
  CHECK(spread > 0.15);  // the lens is actually used
}

TEST_CASE("camera: degenerate frames are errors") {
  CameraParams p;
  p.target = p.eye;
  CHECK_THROWS_AS(Camera(p, 8, 8), Error);
  p = CameraParams{};
  p.up = p.target - p.eye;
  CHECK_THROWS_AS(Camera(p, 8, 8), Error);
  p = CameraParams{};
  p.fov_degrees = 180.0f;
  CHECK_THROWS_AS(Camera(p, 8, 8), Error);
  p = CameraParams{};
  CHECK_THROWS_AS(Camera(p, 0, 8), Error);
}
