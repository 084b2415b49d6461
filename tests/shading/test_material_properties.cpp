// Materials: sample weights against eval / pdf, reciprocity, energy
// (white-furnace integrals), Fresnel, robustness at grazing angles and
// roughness 0.
#include "material_util.h"
#include "render/shading/fresnel.h"
#include "render/shading/materials.h"
#include "render/shading/warp.h"

#include <doctest/doctest.h>

#include <memory>
#include <vector>

using namespace pbls::render;
using namespace pbls::render::test;
using pbls::Rng;

namespace {

struct Named {
  std::string name;
  std::shared_ptr<Material> m;
};

std::vector<Named> non_delta_materials() {
  std::vector<Named> v;
  v.push_back({"diffuse", std::make_shared<Diffuse>(DiffuseParams{Spectrum(0.9f, 0.5f, 0.1f)})});
  for (float r : {0.05f, 0.3f, 0.7f, 1.0f}) {
    ConductorParams p;
    p.ior = conductor_preset("copper");
    p.roughness = r;
    v.push_back({"conductor " + std::to_string(r), std::make_shared<Conductor>(p)});
  }
  ConductorParams aniso;
  aniso.color = Spectrum(0.9f, 0.6f, 0.3f);
  aniso.roughness = 0.2f;
  aniso.roughness_v = 0.6f;
  v.push_back({"anisotropic Schlick conductor", std::make_shared<Conductor>(aniso)});
  v.push_back({"smooth plastic", std::make_shared<Plastic>(PlasticParams{Spectrum(0.6f, 0.3f, 0.9f), 1.5f, 0.0f})});
  v.push_back({"rough plastic", std::make_shared<Plastic>(PlasticParams{Spectrum(0.6f, 0.3f, 0.9f), 1.4f, 0.5f})});
  return v;
}

Vec3f random_upper(Rng& rng) {
  Vec3f w = square_to_uniform_hemisphere(Vec2f(rng.uniform(), rng.uniform()));
  w.z() = std::max(w.z(), 1e-3f);
  return w.normalized();
}

bool close(const Spectrum& a, const Spectrum& b, float rel) {
  return ((a - b).abs() <= rel * a.abs().max(b.abs()) + 1e-6f).all();
}

}  // namespace

TEST_CASE("sample(): weight == eval / pdf and pdf == pdf() for every non-delta lobe") {
  Rng rng(11);
  for (const Named& n : non_delta_materials()) {
    int non_delta = 0;
    for (int i = 0; i < 20000; ++i) {
      const Vec3f wo = random_upper(rng);
      const float ul = rng.uniform();
      const Vec2f u(rng.uniform(), rng.uniform());
      const auto s = n.m->sample(wo, ul, u);
      if (!s || s->delta) continue;
      ++non_delta;
      const float pdf = n.m->pdf(wo, s->wi);
      const Spectrum f = n.m->eval(wo, s->wi);
      INFO(n.name << " wo = " << wo.transpose() << " wi = " << s->wi.transpose());
      REQUIRE(s->pdf > 0.0f);
      CHECK(s->pdf == doctest::Approx(pdf).epsilon(2e-3));
      CHECK(close(s->weight, f / pdf, 2e-3f));
      CHECK(is_finite(s->weight));
    }
    CHECK(non_delta > 1000);
  }
}

TEST_CASE("reciprocity: eval(wo, wi) / cos_i == eval(wi, wo) / cos_o") {
  Rng rng(12);
  for (const Named& n : non_delta_materials()) {
    for (int i = 0; i < 5000; ++i) {
      const Vec3f wo = random_upper(rng), wi = random_upper(rng);
      const Spectrum a = n.m->eval(wo, wi) / wi.z(), b = n.m->eval(wi, wo) / wo.z();
      INFO(n.name << " wo = " << wo.transpose() << " wi = " << wi.transpose());
      CHECK(close(a, b, 1e-3f));
    }
  }
}

TEST_CASE("opaque materials are zero below the surface") {
  const Vec3f up(0.3f, 0.2f, 0.93f), down(0.3f, 0.2f, -0.93f);
  for (const Named& n : non_delta_materials()) {
    INFO(n.name);
    CHECK(is_black(n.m->eval(up, down)));
    CHECK(is_black(n.m->eval(down, up)));
    CHECK(n.m->pdf(down, up) == 0.0f);
    CHECK(!n.m->sample(down, 0.5f, Vec2f(0.3f, 0.4f)));
  }
}

TEST_CASE("white furnace: diffuse albedo 1 reflects exactly 1") {
  const Diffuse m({Spectrum::Ones()});
  for (double deg : {0.0, 30.0, 60.0, 89.0}) {
    const Spectrum a = directional_albedo(m, spherical(deg * M_PI / 180.0, 0.1));
    CHECK((a - 1.0f).abs().maxCoeff() < 1e-4f);
  }
}

TEST_CASE("white furnace: conductors never exceed 1, a smooth F = 1 mirror reflects exactly 1") {
  ConductorParams p;
  p.color = Spectrum::Ones();
  for (float r : {0.2f, 0.5f, 1.0f}) {
    p.roughness = r;
    const Conductor m(p);
    for (double deg : {0.0, 45.0, 75.0, 88.0}) {
      const Vec3f wo = spherical(deg * M_PI / 180.0, 0.2);
      const float a = directional_albedo(m, wo, 1e-7)[0];
      // The mean sample weight (misses count 0) estimates the same albedo
      // through the sampling code: within 4 standard errors.
      Rng rng(static_cast<uint64_t>(deg * 10 + r * 1000));
      constexpr int n = 40000;
      double sum = 0.0, sum2 = 0.0;
      for (int i = 0; i < n; ++i) {
        const float u0 = rng.uniform();
        const auto s = m.sample(wo, 0.5f, Vec2f(u0, rng.uniform()));
        const double w = s ? s->weight[0] : 0.0;
        sum += w;
        sum2 += w * w;
      }
      const double mean = sum / n, err = std::sqrt(std::max(0.0, sum2 / n - mean * mean) / n);
      INFO("roughness " << r << ", theta_o " << deg << ": albedo " << a << ", sampled " << mean << " +- " << err);
      // The single-scattering GGX loses energy (a few % at alpha 0.04, up
      // to 70% at alpha 1); it must never gain any. The quadrature is
      // accurate to ~1e-5.
      CHECK(a <= 1.0f + 1e-4f);
      CHECK(a > 0.25f);
      CHECK(std::abs(mean - a) < 4.0 * err + 1e-4);
    }
  }
  p.roughness = 0.0f;
  const Conductor mirror(p);
  CHECK(mirror.is_delta());
  Rng rng(4);
  for (int i = 0; i < 100; ++i) {
    const Vec3f wo = random_upper(rng);
    const auto s = mirror.sample(wo, rng.uniform(), Vec2f(rng.uniform(), rng.uniform()));
    REQUIRE(s);
    CHECK(s->delta);
    CHECK((s->weight - 1.0f).abs().maxCoeff() < 1e-6f);
    CHECK((s->wi - Vec3f(-wo.x(), -wo.y(), wo.z())).norm() < 1e-6f);
    CHECK(is_black(mirror.eval(wo, s->wi)));
  }
}

TEST_CASE("white furnace: plastic conserves energy (exactly 1 for a white base) and never exceeds 1") {
  for (float rough : {0.0f, 0.3f, 0.7f}) {
    for (float ior : {1.33f, 1.5f, 2.0f}) {
      const Plastic white({Spectrum::Ones(), ior, rough});
      const Plastic grey({Spectrum::Constant(0.5f), ior, rough});
      for (double deg : {0.0, 40.0, 70.0, 87.0}) {
        const Vec3f wo = spherical(deg * M_PI / 180.0, 0.4);
        // Specular part: F(cos_o) for the delta coat (the sample's weight
        // times its probability); for the rough coat it is inside eval.
        const float spec = white.smooth() ? static_cast<float>(reference_fresnel(wo.z(), ior)) : 0.0f;
        const float total_white = spec + directional_albedo(white, wo, 1e-7)[0];
        const float total_grey = spec + directional_albedo(grey, wo, 1e-7)[0];
        INFO("roughness " << rough << ", ior " << ior << ", theta_o " << deg << ": white " << total_white
                          << ", grey " << total_grey);
        // Smooth: exact up to quadrature (1e-5); rough: the tabulated E(mu)
        // is accurate to ~2e-3 (see plastic.cpp).
        CHECK(total_white == doctest::Approx(1.0f).epsilon(rough == 0.0f ? 1e-4 : 5e-3));
        CHECK(total_grey < total_white - 0.1f);
      }
    }
  }
  // The internal reflections: for the smooth coat the directional albedo is
  // F(mu) + (1 - F(mu)) rho (1 - Fdr_int) / (1 - rho Fdr_int) in closed
  // form, with Fdr_int = 1 - (1 - Fdr_ext) / eta^2 and Fdr_ext integrated
  // here from the reference Fresnel (midpoint rule, 1e5 intervals).
  for (float ior : {1.33f, 1.5f, 2.0f}) {
    double fdr_ext = 0.0;
    constexpr int kN = 100000;
    for (int i = 0; i < kN; ++i) {
      const double mu = (i + 0.5) / kN;
      fdr_ext += 2.0 * reference_fresnel(mu, ior) * mu / kN;
    }
    const double fdr_int = 1.0 - (1.0 - fdr_ext) / (ior * ior);
    for (float rho : {0.2f, 0.5f, 0.9f}) {
      const Plastic m({Spectrum::Constant(rho), ior, 0.0f});
      for (double deg : {0.0, 50.0, 80.0}) {
        const Vec3f wo = spherical(deg * M_PI / 180.0, 0.4);
        const double f = reference_fresnel(wo.z(), ior);
        const double expected = (1.0 - f) * rho * (1.0 - fdr_int) / (1.0 - rho * fdr_int);
        INFO("ior " << ior << ", rho " << rho << ", theta_o " << deg);
        CHECK(directional_albedo(m, wo, 1e-8)[0] == doctest::Approx(expected).epsilon(1e-4));
      }
    }
  }
  // The delta coat's sample weight times its probability is F.
  const Plastic m({Spectrum::Constant(0.3f), 1.5f, 0.0f});
  for (double deg : {10.0, 50.0, 85.0}) {
    const Vec3f wo = spherical(deg * M_PI / 180.0, 0.0);
    const auto s = m.sample(wo, 0.0f, Vec2f(0.5f, 0.5f));
    REQUIRE(s);
    CHECK(s->delta);
    CHECK(s->weight[0] * s->pdf == doctest::Approx(reference_fresnel(wo.z(), 1.5)).epsilon(1e-4));
  }
}

TEST_CASE("dielectric: reflect + transmit = 1 per Fresnel, Snell's law, 1/eta^2 radiance scaling, both sides") {
  const float ior = 1.5f;
  const Dielectric m({ior, Spectrum::Ones()});
  CHECK(m.is_delta());
  for (bool inside : {false, true}) {
    for (double deg : {0.0, 20.0, 40.0, 41.0, 43.0, 60.0, 89.0}) {
      Vec3f wo = spherical(deg * M_PI / 180.0, 1.1);
      if (inside) wo.z() = -wo.z();
      const float eta = inside ? 1.0f / ior : ior;
      const double f = reference_fresnel(std::abs(wo.z()), eta);
      INFO((inside ? "inside" : "outside") << ", theta_o " << deg);
      // u_lobe below F reflects; above refracts (unless F = 1).
      const auto r = m.sample(wo, 0.0f, Vec2f::Zero());
      REQUIRE(r);
      CHECK(r->delta);
      CHECK(r->pdf == doctest::Approx(f).epsilon(1e-4));
      CHECK((r->wi - Vec3f(-wo.x(), -wo.y(), wo.z())).norm() < 1e-6f);
      CHECK((r->weight - 1.0f).abs().maxCoeff() < 1e-6f);
      const auto t = m.sample(wo, std::nextafter(1.0f, 0.0f), Vec2f::Zero());
      REQUIRE(t);
      if (f >= 1.0) {
        CHECK(t->wi.z() * wo.z() > 0.0f);  // total internal reflection
        continue;
      }
      CHECK(t->pdf == doctest::Approx(1.0 - f).epsilon(1e-4));
      CHECK(t->wi.z() * wo.z() < 0.0f);
      CHECK(t->eta == doctest::Approx(eta));
      // Snell: eta_i sin_i = eta_t sin_t, in the plane of incidence.
      const float sin_o = std::hypot(wo.x(), wo.y()), sin_t = std::hypot(t->wi.x(), t->wi.y());
      CHECK(sin_t * eta == doctest::Approx(sin_o).epsilon(1e-5));
      CHECK(t->wi.norm() == doctest::Approx(1.0f).epsilon(1e-6));
      if (sin_o > 1e-3f) CHECK(t->wi.head<2>().normalized().dot(-wo.head<2>().normalized()) > 0.9999f);
      // Radiance scaling: weight (1 - F) / eta^2 / (1 - F); in flux (times
      // eta^2) reflection and transmission add up to 1.
      CHECK(t->weight[0] == doctest::Approx(1.0 / (eta * eta)).epsilon(1e-5));
      CHECK(f * r->weight[0] + (1.0 - f) * t->weight[0] * eta * eta == doctest::Approx(1.0).epsilon(1e-5));
      // Reversibility: refracting the result back gives wo.
      const auto back = m.sample(t->wi, std::nextafter(1.0f, 0.0f), Vec2f::Zero());
      REQUIRE(back);
      CHECK((back->wi - wo).norm() < 1e-4f);
    }
  }
  // The tint applies to transmission only.
  const Dielectric tinted({1.33f, Spectrum(1.0f, 0.5f, 0.25f)});
  const auto t = tinted.sample(Vec3f(0, 0, 1), 0.99f, Vec2f::Zero());
  REQUIRE(t);
  CHECK(t->weight[2] == doctest::Approx(0.25f / (1.33f * 1.33f)));
}

TEST_CASE("Fresnel: exact dielectric and conductor formulas, diffuse reflectance") {
  for (float eta : {1.0f / 1.5f, 1.33f, 1.5f, 2.4f}) {
    for (int i = 0; i <= 100; ++i) {
      const float c = i / 100.0f;
      CHECK(fresnel_dielectric(c, eta).reflectance == doctest::Approx(reference_fresnel(c, eta)).epsilon(1e-5));
    }
  }
  // A conductor with k = 0 is a dielectric; at normal incidence R =
  // ((n - 1)^2 + k^2) / ((n + 1)^2 + k^2).
  for (int i = 0; i <= 20; ++i) {
    const float c = i / 20.0f;
    CHECK(fresnel_conductor(c, Spectrum::Constant(1.5f), Spectrum::Zero())[1] ==
          doctest::Approx(reference_fresnel(c, 1.5)).epsilon(1e-5));
  }
  const ConductorIor gold = conductor_preset("gold");
  const Spectrum f0 = fresnel_conductor(1.0f, gold.eta, gold.k);
  for (int c = 0; c < 3; ++c) {
    const float n = gold.eta[c], k = gold.k[c];
    CHECK(f0[c] == doctest::Approx(((n - 1) * (n - 1) + k * k) / ((n + 1) * (n + 1) + k * k)).epsilon(1e-5));
  }
  // Gold is yellow: red reflects most, blue least; metals go to 1 at grazing.
  CHECK(f0[0] > f0[1]);
  CHECK(f0[1] > f0[2]);
  CHECK((fresnel_conductor(0.0f, gold.eta, gold.k) - 1.0f).abs().maxCoeff() < 1e-5f);
  // Schlick hits F0 and 1 at the ends.
  CHECK((fresnel_schlick(1.0f, Spectrum::Constant(0.04f)) - 0.04f).abs().maxCoeff() < 1e-7f);
  CHECK((fresnel_schlick(0.0f, Spectrum::Constant(0.04f)) - 1.0f).abs().maxCoeff() < 1e-7f);
  // 1 - Fdr_int = (1 - Fdr_ext) / eta^2, integrating directly through the
  // critical angle inside; Fdr_ext(1.5) = 0.0920 (tabulated value).
  for (float eta : {1.33f, 1.5f, 2.0f}) {
    const float ext = fresnel_diffuse_reflectance(eta), in = fresnel_diffuse_reflectance(1.0f / eta);
    CHECK(1.0f - in == doctest::Approx((1.0f - ext) / (eta * eta)).epsilon(1e-4));
  }
  CHECK(fresnel_diffuse_reflectance(1.5f) == doctest::Approx(0.0920f).epsilon(5e-3));
}

TEST_CASE("no NaN at roughness 0 or near it, grazing and normal directions") {
  std::vector<std::shared_ptr<Material>> ms;
  for (float r : {0.0f, 1e-3f, 0.02f, 0.0317f, 0.05f}) {
    ConductorParams p;
    p.roughness = r;
    ms.push_back(std::make_shared<Conductor>(p));
    ms.push_back(std::make_shared<Plastic>(PlasticParams{Spectrum::Constant(0.5f), 1.5f, r}));
  }
  ms.push_back(std::make_shared<Dielectric>(DielectricParams{}));
  const std::vector<Vec3f> dirs = {Vec3f(0, 0, 1),        Vec3f(1, 0, 0),           Vec3f(0, 1, 1e-7f).normalized(),
                                   Vec3f(0.6f, 0.8f, 0),  Vec3f(0, 0, -1),          Vec3f(0.3f, 0.1f, 0.9f).normalized(),
                                   Vec3f(-0.3f, -0.1f, 0.9f).normalized()};
  Rng rng(9);
  for (const auto& m : ms) {
    for (const Vec3f& wo : dirs) {
      for (const Vec3f& wi : dirs) {
        CHECK(is_finite(m->eval(wo, wi)));
        CHECK(std::isfinite(m->pdf(wo, wi)));
      }
      for (int i = 0; i < 200; ++i) {
        const auto s = m->sample(wo, rng.uniform(), Vec2f(rng.uniform(), rng.uniform()));
        if (!s) continue;
        CHECK(is_finite(s->weight));
        CHECK(std::isfinite(s->pdf));
        CHECK(s->wi.allFinite());
      }
    }
  }
}
