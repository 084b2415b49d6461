// Chi-square tests of every material's sample() against its pdf(), and of
// the delta lobes' probabilities against the Fresnel reflectance.
#include "material_util.h"
#include "render/shading/fresnel.h"
#include "render/shading/materials.h"

#include <doctest/doctest.h>

using namespace pbls::render;
using namespace pbls::render::test;
using pbls::Rng;

namespace {

// Polar angles of wo: normal, oblique, grazing (degrees).
constexpr double kAngles[] = {5.0, 45.0, 80.0, 89.0};

Vec3f wo_at(double deg) { return spherical(deg * M_PI / 180.0, 0.7); }

// Delta samples are filed as discrete outcome 0 (reflection) or 1
// (refraction) with the given probabilities; non-delta ones on the sphere.
// Each case draws from its own random stream, seeded by its description,
// so that the cases' statistics are independent as the Sidak correction
// assumes, and reproducible.
Chi2Result material_chi2(const std::string& what, const Material& m, const Vec3f& wo,
                         std::vector<double> delta_probabilities = {}, int cell_points = 0) {
  Chi2Setup s = sphere_setup([&](const Vec3f& wi) { return m.pdf(wo, wi); });
  s.seed = seed_from(what);
  s.cell_points = cell_points;
  s.discrete_probabilities = std::move(delta_probabilities);
  return chi2_test(s, [&](Rng& rng) {
    const float ul = rng.uniform();
    const float u0 = rng.uniform();
    const std::optional<BsdfSample> b = m.sample(wo, ul, Vec2f(u0, rng.uniform()));
    if (!b) return Draw::miss();
    if (b->delta) return Draw::discrete(b->wi.z() * wo.z() > 0.0f ? 0 : 1);
    return sphere_draw(b->wi);
  });
}

void check(const std::string& what, const Material& m, const Vec3f& wo, std::vector<double> delta_probabilities = {},
           int cell_points = 0) {
  const Chi2Result r = material_chi2(what, m, wo, std::move(delta_probabilities), cell_points);
  INFO(what << ": " << r.summary);
  CHECK(!r.support_violation);
  CHECK(r.p_value > chi2_significance());
}

}  // namespace

TEST_CASE("chi-square: diffuse") {
  const Diffuse m({Spectrum(0.8f, 0.5f, 0.2f)});
  for (double a : {5.0, 45.0, 89.0}) check("diffuse, theta_o = " + std::to_string(a), m, wo_at(a));
}

TEST_CASE("chi-square: rough conductor, isotropic and anisotropic") {
  struct Case {
    float ru, rv;
  };
  for (const Case c : {Case{0.3f, 0.3f}, Case{0.6f, 0.6f}, Case{1.0f, 1.0f}, Case{0.3f, 0.8f}}) {
    ConductorParams p;
    p.ior = conductor_preset("gold");
    p.roughness = c.ru;
    p.roughness_v = c.rv;
    const Conductor m(p);
    for (double a : kAngles) {
      check("conductor " + std::to_string(c.ru) + "/" + std::to_string(c.rv) + ", theta_o = " + std::to_string(a), m,
            wo_at(a));
    }
  }
}

TEST_CASE("chi-square: smooth plastic, with the delta coat's probability") {
  const Plastic m({Spectrum(0.7f, 0.4f, 0.2f), 1.5f, 0.0f});
  for (double a : {5.0, 60.0, 85.0}) {
    const Vec3f wo = wo_at(a);
    check("smooth plastic, theta_o = " + std::to_string(a), m, wo, {m.specular_probability(wo.z())});
  }
}

TEST_CASE("chi-square: rough plastic") {
  const Plastic m({Spectrum(0.7f, 0.4f, 0.2f), 1.5f, 0.4f});
  for (double a : kAngles) check("rough plastic, theta_o = " + std::to_string(a), m, wo_at(a));
}

TEST_CASE("chi-square: smooth dielectric lobe choice is Fresnel, from both sides") {
  const Dielectric m({1.5f, Spectrum::Ones()});
  // Outside at normal and grazing incidence, inside below and above the
  // critical angle (41.8 degrees): F = 1 there.
  struct Case {
    double deg;
    bool inside;
  };
  for (const Case c : {Case{5.0, false}, Case{80.0, false}, Case{30.0, true}, Case{50.0, true}}) {
    Vec3f wo = wo_at(c.deg);
    if (c.inside) wo.z() = -wo.z();
    const double f = reference_fresnel(std::abs(wo.z()), c.inside ? 1.0 / 1.5 : 1.5);
    check("dielectric, theta_o = " + std::to_string(c.deg) + (c.inside ? " inside" : " outside"), m, wo, {f, 1.0 - f});
  }
}

// The rough dielectric's two lobes share the sphere: reflection on wo's
// side, transmission on the other, each with its own Jacobian, so one grid
// over the whole sphere checks both and their relative probability F.
// Cases: normal and oblique incidence from outside, from inside below and
// beyond the critical angle (48.8 degrees for 1.33, 41.8 for 1.5; rough
// facets still transmit beyond it), water and dense glass, anisotropy.
TEST_CASE("chi-square: rough dielectric, reflection and transmission, from both sides") {
  struct Case {
    float ru, rv, ior;
    double deg;
    bool inside;
  };
  const Case cases[] = {{0.3f, 0.3f, 1.5f, 10.0, false},  {0.3f, 0.3f, 1.5f, 70.0, false},
                        {0.3f, 0.3f, 1.5f, 30.0, true},   {0.3f, 0.3f, 1.5f, 60.0, true},
                        {0.6f, 0.6f, 1.33f, 45.0, false}, {0.6f, 0.6f, 1.33f, 45.0, true},
                        {0.2f, 0.5f, 1.5f, 60.0, false},  {1.0f, 1.0f, 2.0f, 85.0, false},
                        {0.5f, 0.5f, 0.75f, 40.0, false}};
  for (const Case& c : cases) {
    DielectricParams p;
    p.ior = c.ior;
    p.roughness = c.ru;
    p.roughness_v = c.rv;
    const Dielectric m(p);
    REQUIRE(!m.is_delta());
    Vec3f wo = wo_at(c.deg);
    if (c.inside) wo.z() = -wo.z();
    // The midpoint rule on 24 x 24 points per cell (9 mrad apart): the
    // narrowest lobe here (roughness 0.2, alpha 0.04) is ~80 mrad wide, so
    // the rule's relative error (h / width)^2 / 24 is ~5e-4 of a cell,
    // below the Poisson noise of any cell kept (>= 5 samples: 45%).
    check("rough dielectric " + std::to_string(c.ru) + "/" + std::to_string(c.rv) + " ior " + std::to_string(c.ior) +
              ", theta_o = " + std::to_string(c.deg) + (c.inside ? " inside" : " outside"),
          m, wo, {}, 48);
  }
}
