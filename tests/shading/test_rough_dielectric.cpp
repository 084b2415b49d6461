// The rough dielectric (Walter et al. 2007 GGX transmission and
// reflection): the weak white furnace (exact 1), energy never gained,
// sampled weights against quadrature, the radiance BTDF's generalised
// reciprocity, and the switch to the smooth interface.
#include "material_util.h"
#include "render/shading/fresnel.h"
#include "render/shading/materials.h"
#include "render/shading/warp.h"

#include <doctest/doctest.h>

#include <cmath>

using namespace pbls::render;
using namespace pbls::render::test;
using pbls::Rng;

namespace {

Dielectric rough(float ior, float ru, float rv) {
  DielectricParams p;
  p.ior = ior;
  p.roughness = ru;
  p.roughness_v = rv;
  return Dielectric(p);
}

// The index on the side of w: 1 outside, ior inside.
double side_index(const Vec3f& w, double ior) { return w.z() > 0.0f ? 1.0 : ior; }

// int g(wi) dwi over the sphere by the midpoint rule in (theta, phi) on
// 1024 x 1024 points: the horizon, where the integrand jumps between the
// lobes, falls between two rows. Adaptive Simpson (chi_square.h) never
// meets a tight tolerance on these float densities. Spacing 3 mrad in
// theta; the narrowest lobe here is the transmission into water at
// roughness 0.3, about alpha (1 - 1/1.33) = 22 mrad wide, where the
// rule's error (h / width)^2 / 24 reaches ~1e-3 (measured: 0.9e-3 at
// normal incidence); the reflection lobes are 4x wider and 16x better.
double sphere_integral(const std::function<double(const Vec3f&)>& g) {
  constexpr int nt = 1024, np = 1024;
  const double dt = M_PI / nt, dp = 2.0 * M_PI / np;
  double sum = 0.0;
  for (int i = 0; i < nt; ++i) {
    const double t = (i + 0.5) * dt, st = std::sin(t);
    for (int j = 0; j < np; ++j) sum += g(spherical(t, (j + 0.5) * dp)) * st;
  }
  return sum * dt * dp;
}

// Undoes the radiance compression of the transmitted lobe: eval() times
// etap^2 is the BSDF for energy (importance), whose integral is the
// fraction of the light's power that is scattered.
double energy_weight(const Vec3f& wo, const Vec3f& wi, double ior) {
  const double etap = side_index(wi, ior) / side_index(wo, ior);
  return etap * etap;
}

}  // namespace

// Heitz 2014 (sec. 5, "weak white furnace test"): with G2 replaced by
// G1(wo) and the radiance factor undone, the BSDF times |cos_i| is
// F D_wo(m) / (4 |wo.m|) or (1 - F) D_wo(m) |wi.m| / (wi.m + wo.m /
// etap)^2: the visible-normal density carried to wi by the Jacobians of
// each lobe. So it must equal pdf() pointwise, and its integral is the
// probability that a visible normal scatters to a direction on the
// lobe's own side, which is what sample() returns: the fraction of
// sample() calls that give a direction (4 standard errors), <= 1, and
// above 0.85 (facets whose reflection dips below the horizon, or whose
// refraction turns back up, are lost; a few percent at grazing).
// A Jacobian or half-vector error in eval() breaks the pointwise
// identity; one shared with pdf() breaks the integral (and chi-square).
TEST_CASE("rough dielectric: weak white furnace, both sides") {
  for (const float ior : {1.33f, 1.5f}) {
    for (const float r : {0.3f, 0.6f}) {
      const Dielectric m = rough(ior, r, r);
      const Ggx& ggx = m.distribution();
      for (const double deg : {0.0, 40.0, 75.0}) {
        for (const bool inside : {false, true}) {
          Vec3f wo = spherical(deg * M_PI / 180.0, 0.3);
          if (inside) wo.z() = -wo.z();
          double worst = 0.0;
          const double e = sphere_integral([&](const Vec3f& wi) {
            const double f = m.eval(wo, wi)[0];
            const double weak = f == 0.0 ? 0.0 : f * energy_weight(wo, wi, ior) * ggx.g1(wo) / ggx.g2(wo, wi);
            const double p = m.pdf(wo, wi);
            worst = std::max(worst, std::abs(weak - p) / std::max(p, 1e-3));
            return weak;
          });
          Rng rng(uint64_t(deg * 7 + r * 100 + ior * 1000 + (inside ? 1 : 0)));
          constexpr int n = 200000;
          int returned = 0;
          for (int i = 0; i < n; ++i) {
            const float ul = rng.uniform(), u0 = rng.uniform();
            returned += bool(m.sample(wo, ul, Vec2f(u0, rng.uniform())));
          }
          const double frac = double(returned) / n, err = std::sqrt(frac * (1.0 - frac) / n);
          INFO("ior " << ior << " roughness " << r << " theta_o " << deg << std::string(inside ? " inside" : " outside")
                      << ": integral " << e << ", samples returned " << frac << " +- " << err
                      << ", largest pointwise departure " << worst);
          // 3e-3: the quadrature's error (sphere_integral) with a margin;
          // a wrong Jacobian is off by tens of percent.
          CHECK(worst < 1e-3);
          CHECK(e <= 1.0 + 3e-3);
          CHECK(e > 0.85);
          CHECK(std::abs(e - frac) < 4.0 * err + 3e-3);
        }
      }
    }
  }
}

// With the real G2 the single-scattering model loses energy (light that
// would scatter again among the facets) and must never gain any: the
// energy albedo is <= 1 (to the quadrature's 1e-3 at roughness 0.3,
// less when rougher) and above 0.5 for
// these roughnesses (the loss is about 2% at roughness 0.3, near normal
// incidence, and grows towards grazing and with roughness). The mean
// sampled weight times etap^2 estimates the same integral through
// sample(): within 4 standard errors of the quadrature.
TEST_CASE("rough dielectric: energy never gained, sampled weights agree with the integral of eval") {
  for (const float r : {0.3f, 0.7f}) {
    const Dielectric m = rough(1.5f, r, r);
    for (const double deg : {10.0, 60.0, 85.0}) {
      for (const bool inside : {false, true}) {
        Vec3f wo = spherical(deg * M_PI / 180.0, 0.3);
        if (inside) wo.z() = -wo.z();
        const double e = sphere_integral(
            [&](const Vec3f& wi) {
              const double f = m.eval(wo, wi)[0];
              return f == 0.0 ? 0.0 : f * energy_weight(wo, wi, 1.5);
            });
        Rng rng(uint64_t(deg * 100 + r * 10 + (inside ? 1 : 0)));
        constexpr int n = 100000;
        double sum = 0.0, sum2 = 0.0;
        for (int i = 0; i < n; ++i) {
          const float ul = rng.uniform(), u0 = rng.uniform();
          const auto s = m.sample(wo, ul, Vec2f(u0, rng.uniform()));
          const double w = s ? s->weight[0] * energy_weight(wo, s->wi, 1.5) : 0.0;
          sum += w;
          sum2 += w * w;
        }
        const double mean = sum / n, err = std::sqrt(std::max(0.0, sum2 / n - mean * mean) / n);
        INFO("roughness " << r << " theta_o " << deg << std::string(inside ? " inside" : " outside") << ": albedo " << e
                          << ", sampled " << mean << " +- " << err);
        CHECK(e <= 1.0 + 3e-3);
        CHECK(e > 0.5);
        CHECK(std::abs(mean - e) < 4.0 * err + 3e-3);
      }
    }
  }
}

// Radiance BTDFs are not symmetric: f(wo, wi) / n(wo)^2 = f(wi, wo) /
// n(wi)^2 (Veach 1997, eq. 5.12), with f = eval / |cos_i|. Reflection is
// symmetric (n(wo) = n(wi)). 1e-3 relative is float rounding of D and
// the half vector.
TEST_CASE("rough dielectric: generalised reciprocity of the radiance BSDF") {
  Rng rng(21);
  for (const float ior : {1.33f, 1.5f}) {
    const Dielectric m = rough(ior, 0.4f, 0.7f);
    int nonzero = 0;
    for (int i = 0; i < 20000; ++i) {
      const Vec3f wo = square_to_uniform_sphere(Vec2f(rng.uniform(), rng.uniform()));
      const Vec3f wi = square_to_uniform_sphere(Vec2f(rng.uniform(), rng.uniform()));
      if (std::abs(wo.z()) < 1e-3f || std::abs(wi.z()) < 1e-3f) continue;
      const double no = side_index(wo, ior), ni = side_index(wi, ior);
      const double a = m.eval(wo, wi)[0] / std::abs(wi.z()) / (no * no);
      const double b = m.eval(wi, wo)[0] / std::abs(wo.z()) / (ni * ni);
      INFO("wo = " << wo.transpose() << " wi = " << wi.transpose());
      CHECK(std::abs(a - b) <= 1e-3 * std::max(a, b) + 1e-7);
      nonzero += a > 0.0 && wo.z() * wi.z() < 0.0f;
    }
    CHECK(nonzero > 1000);  // the transmission lobe was exercised
  }
}

// sample() reports the index ratio it crossed, its weight is eval / pdf,
// and its pdf is pdf(): the integrator relies on all three.
TEST_CASE("rough dielectric: sample() agrees with eval() and pdf(), reports eta") {
  const Dielectric m = rough(1.5f, 0.35f, 0.35f);
  Rng rng(22);
  int transmitted = 0, reflected = 0;
  for (int i = 0; i < 20000; ++i) {
    Vec3f wo = square_to_uniform_sphere(Vec2f(rng.uniform(), rng.uniform()));
    if (std::abs(wo.z()) < 1e-2f) continue;
    const float ul = rng.uniform(), u0 = rng.uniform();
    const auto s = m.sample(wo, ul, Vec2f(u0, rng.uniform()));
    if (!s) continue;
    REQUIRE(!s->delta);
    const bool crossed = s->wi.z() * wo.z() < 0.0f;
    (crossed ? transmitted : reflected)++;
    CHECK(s->eta == doctest::Approx(crossed ? (wo.z() > 0.0f ? 1.5f : 1.0f / 1.5f) : 1.0f));
    CHECK(s->pdf == doctest::Approx(m.pdf(wo, s->wi)).epsilon(1e-5));
    const Spectrum f = m.eval(wo, s->wi);
    CHECK(s->weight[0] == doctest::Approx(f[0] / s->pdf).epsilon(1e-5));
  }
  CHECK(transmitted > 5000);
  CHECK(reflected > 500);
}

// Below the conductor's alpha threshold, or index-matched, the interface
// is the smooth delta dielectric; at roughness 0.04 (alpha 1.6e-3) it is
// rough and its lobe concentrates around the mirror and Snell directions.
TEST_CASE("rough dielectric: the smooth limit") {
  CHECK(rough(1.5f, 0.0f, 0.0f).is_delta());
  CHECK(rough(1.5f, 0.03f, 0.03f).is_delta());
  CHECK(!rough(1.5f, 0.03f, 0.2f).is_delta());
  CHECK(rough(1.0f, 0.5f, 0.5f).is_delta());
  CHECK(rough(1.0005f, 0.5f, 0.5f).is_delta());
  const Dielectric m = rough(1.5f, 0.04f, 0.04f);
  REQUIRE(!m.is_delta());
  const Vec3f wo = spherical(30.0 * M_PI / 180.0, 0.0);
  const DielectricFresnel fr = fresnel_dielectric(wo.z(), 1.5f);
  const Vec3f snell = refract_local(wo, 1.5f, fr.cos_t).normalized();
  Rng rng(23);
  int near = 0, n = 0;
  for (int i = 0; i < 4000; ++i) {
    const auto s = m.sample(wo, rng.uniform(), Vec2f(rng.uniform(), rng.uniform()));
    if (!s) continue;
    ++n;
    const Vec3f ideal = s->wi.z() > 0.0f ? Vec3f(-wo.x(), -wo.y(), wo.z()) : snell;
    near += s->wi.dot(ideal) > std::cos(0.05f);
  }
  // A facet tilt theta deflects the reflection by 2 theta and the
  // refraction by less; GGX puts alpha^2 / (alpha^2 + tan^2 theta) of its
  // facets beyond theta, 0.4% beyond 0.025 rad: 98% within 0.05 rad leaves
  // room for the foreshortening of visible normals.
  CHECK(n > 3900);
  CHECK(near > 0.98 * n);
}
