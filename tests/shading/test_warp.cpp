// Warps and piecewise-constant distributions against their densities.
#include "chi_square.h"
#include "pbls/base/error.h"
#include "render/shading/distribution.h"
#include "render/shading/warp.h"

#include <doctest/doctest.h>

using namespace pbls::render;
using namespace pbls::render::test;
using pbls::Rng;

namespace {

Vec2f uniform2(Rng& rng) {
  const float a = rng.uniform();
  return Vec2f(a, rng.uniform());
}

void check_sphere_warp(const char* name, const std::function<Vec3f(const Vec2f&)>& warp,
                       const std::function<double(const Vec3f&)>& pdf) {
  const Chi2Result r = chi2_sphere([&](Rng& rng) { return std::optional<Vec3f>(warp(uniform2(rng))); }, pdf,
                                   Frame(), 20, 40, 200000, seed_from(name));
  INFO(name << ": " << r.summary);
  CHECK(!r.support_violation);
  CHECK(r.p_value > chi2_significance());
}

}  // namespace

TEST_CASE("chi-square test rejects a wrong density (the test has power)") {
  // Uniform hemisphere samples against the cosine density.
  const Chi2Result r = chi2_sphere(
      [](Rng& rng) { return std::optional<Vec3f>(square_to_uniform_hemisphere(uniform2(rng))); },
      [](const Vec3f& w) { return cosine_hemisphere_pdf(w.z()); }, Frame(), 20, 40, 20000);
  INFO(r.summary);
  CHECK(r.p_value < 1e-6);
  // Samples where the density is zero are flagged.
  const Chi2Result s = chi2_sphere(
      [](Rng& rng) { return std::optional<Vec3f>(square_to_uniform_sphere(uniform2(rng))); },
      [](const Vec3f& w) { return w.z() > 0.0f ? 0.5 * kInvPi : 0.0; }, Frame(), 20, 40, 20000);
  CHECK(s.support_violation);
  // The incomplete gamma function: Q(1, x) = e^-x and Q(k/2, x/2) for k = 2
  // dof; Q(5, 3) = e^-3 (1 + 3 + 9/2 + 27/6 + 81/24).
  CHECK(gamma_q(1.0, 2.5) == doctest::Approx(std::exp(-2.5)).epsilon(1e-12));
  CHECK(gamma_q(5.0, 3.0) == doctest::Approx(std::exp(-3.0) * (1 + 3 + 4.5 + 4.5 + 3.375)).epsilon(1e-12));
  // Q(n, n) = P(Poisson(n) <= n - 1): 0.4867 for n = 100.
  CHECK(gamma_q(100.0, 100.0) == doctest::Approx(0.4867).epsilon(1e-3));
}

TEST_CASE("chi-square: direction warps") {
  check_sphere_warp("cosine hemisphere", square_to_cosine_hemisphere,
                    [](const Vec3f& w) { return cosine_hemisphere_pdf(w.z()); });
  check_sphere_warp("uniform sphere", square_to_uniform_sphere, [](const Vec3f&) { return uniform_sphere_pdf(); });
  check_sphere_warp("uniform hemisphere", square_to_uniform_hemisphere,
                    [](const Vec3f& w) { return w.z() >= 0.0f ? uniform_hemisphere_pdf() : 0.0f; });
}

TEST_CASE("chi-square: uniform cone") {
  // Histogram on (cos theta, phi) over the cone itself, so that the density
  // has no edge inside a cell; samples outside the cone are misses.
  const float omc = 0.3f;
  Chi2Setup s;
  s.x0 = 1.0 - omc;
  s.x1 = 1.0;
  s.y1 = 2.0 * M_PI;
  s.seed = seed_from("cone");
  s.density = [&](double, double) { return uniform_cone_pdf(omc); };
  const Chi2Result r = chi2_test(s, [&](Rng& rng) {
    const Vec3f w = square_to_uniform_cone(uniform2(rng), omc);
    // The histogram reads only z and phi: a wrong sin(theta) shows as a
    // vector off the unit sphere.
    if (std::abs(w.norm() - 1.0f) > 1e-5f) return Draw::miss();
    double phi = std::atan2(w.y(), w.x());
    return Draw::point(w.z(), phi < 0 ? phi + 2 * M_PI : phi);
  });
  INFO(r.summary);
  CHECK(r.integral == doctest::Approx(1.0).epsilon(1e-6));
  CHECK(r.p_value > chi2_significance());
  // A very narrow cone (the sun) keeps its precision.
  const float sun = 2.0f * std::pow(std::sin(0.5f * 0.00465f), 2.0f);
  Rng rng(3);
  for (int i = 0; i < 1000; ++i) {
    const Vec3f w = square_to_uniform_cone(uniform2(rng), sun);
    CHECK(w.norm() == doctest::Approx(1.0f).epsilon(1e-6));
    CHECK((w - Vec3f(0, 0, 1)).squaredNorm() <= 2.0f * sun * 1.0001f);
  }
}

TEST_CASE("chi-square: concentric disk and uniform triangle") {
  {
    // Polar histogram (r^2, phi): uniform on the disk is uniform there, with
    // density (1 / pi) / 2 per unit of r^2 and radian.
    Chi2Setup s;
    s.y1 = 2.0 * M_PI;
    s.seed = seed_from("disk");
    s.density = [](double, double) { return 0.5 * kInvPi; };
    const Chi2Result r = chi2_test(s, [](Rng& rng) {
      const Vec2f d = square_to_concentric_disk(uniform2(rng));
      const double phi = std::atan2(d.y(), d.x());
      return Draw::point(d.squaredNorm(), phi < 0 ? phi + 2 * M_PI : phi);
    });
    INFO("disk: " << r.summary);
    CHECK(r.p_value > chi2_significance());
  }
  {
    // Coordinates (b0, b1 / (1 - b0)) in the unit square; area density 2 on
    // the unit triangle becomes 2 (1 - b0).
    Chi2Setup s;
    s.seed = seed_from("triangle");
    s.density = [](double b0, double) { return 2.0 * (1.0 - b0); };
    const Chi2Result r = chi2_test(s, [](Rng& rng) {
      const Vec2f b = square_to_uniform_triangle(uniform2(rng));
      if (b.x() < 0 || b.y() < 0 || b.x() + b.y() > 1.0f + 1e-6f) return Draw::miss();
      return Draw::point(b.x(), b.x() < 1.0f ? b.y() / (1.0 - b.x()) : 0.0);
    });
    INFO("triangle: " << r.summary);
    CHECK(r.p_value > chi2_significance());
  }
}

TEST_CASE("Distribution1D and Distribution2D sample their densities") {
  const std::vector<float> f = {0.0f, 1.0f, 3.0f, 0.5f, 0.0f, 2.0f, 7.0f, 0.25f};
  const Distribution1D d(f);
  CHECK(d.integral() == doctest::Approx(13.75 / 8.0));
  Rng rng(5);
  for (int i = 0; i < 10000; ++i) {
    const auto s = d.sample(rng.uniform());
    CHECK(f[s.index] > 0.0f);
    CHECK(s.pdf == doctest::Approx(d.pdf(s.x)).epsilon(1e-6));
    CHECK(d.cell(s.x) == s.index);
  }
  {
    Chi2Setup s;
    s.nx = 8;
    s.ny = 1;
    s.seed = seed_from("distribution 1D");
    s.density = [&](double x, double) { return d.pdf(static_cast<float>(x)); };
    const Chi2Result r = chi2_test(s, [&](Rng& g) { return Draw::point(d.sample(g.uniform()).x, 0.5); });
    INFO("1D: " << r.summary);
    CHECK(!r.support_violation);
    CHECK(r.p_value > chi2_significance());
  }
  // 2D: 6 x 4 cells, one row all zero.
  std::vector<float> g(24);
  for (int i = 0; i < 24; ++i) g[i] = (i / 6 == 2) ? 0.0f : float((i * 7) % 5);
  const Distribution2D d2(g, 6, 4);
  Chi2Setup s;
  s.nx = 6;
  s.ny = 4;
  s.seed = seed_from("distribution 2D");
  s.density = [&](double x, double y) { return d2.pdf(Vec2f(float(x), float(y))); };
  const Chi2Result r = chi2_test(s, [&](Rng& r2) {
    const auto smp = d2.sample(uniform2(r2));
    CHECK(smp.pdf == doctest::Approx(d2.pdf(smp.uv)).epsilon(1e-6));
    return Draw::point(smp.uv.x(), smp.uv.y());
  });
  INFO("2D: " << r.summary);
  CHECK(r.integral == doctest::Approx(1.0).epsilon(1e-5));
  CHECK(!r.support_violation);
  CHECK(r.p_value > chi2_significance());

  CHECK_THROWS_WITH_AS(Distribution1D({1.0f, -1.0f}), doctest::Contains("value 1 is negative"), pbls::Error);
  CHECK_THROWS_AS(Distribution1D(std::vector<float>{}), pbls::Error);
  CHECK_THROWS_WITH_AS(Distribution2D(g, 5, 4), doctest::Contains("do not fill a 5 x 4 grid"), pbls::Error);
}
