// Out-of-range parameters throw pbls::Error saying what is wrong.
#include "pbls/base/error.h"
#include "render/shading/lights.h"
#include "render/shading/materials.h"
#include "render/shading/sampler.h"

#include <doctest/doctest.h>

#include <cmath>

using namespace pbls::render;
using doctest::Contains;

namespace {
const float kNaN = std::nanf("");
}

TEST_CASE("materials reject bad parameters") {
  CHECK_THROWS_WITH_AS(Diffuse({Spectrum(1.2f, 0.5f, 0.5f)}), "diffuse: albedo must be in [0, 1], got (1.2, 0.5, 0.5)",
                       pbls::Error);
  CHECK_THROWS_WITH_AS(Diffuse({Spectrum(kNaN, 0.5f, 0.5f)}), Contains("diffuse: albedo must be in [0, 1]"),
                       pbls::Error);
  CHECK_THROWS_WITH_AS(Diffuse({Spectrum(-0.1f, 0.5f, 0.5f)}), Contains("diffuse: albedo"), pbls::Error);

  CHECK_THROWS_WITH_AS(Dielectric({0.0f}), "dielectric: ior must be finite and > 0, got 0", pbls::Error);
  CHECK_THROWS_WITH_AS(Dielectric({-1.5f}), Contains("dielectric: ior must be finite and > 0"), pbls::Error);
  CHECK_THROWS_WITH_AS(Dielectric({kNaN}), Contains("dielectric: ior"), pbls::Error);
  CHECK_THROWS_WITH_AS(Dielectric({1.5f, Spectrum(1.0f, 2.0f, 1.0f)}), Contains("dielectric: transmittance"),
                       pbls::Error);

  DielectricParams d;
  d.roughness = 1.5f;
  CHECK_THROWS_WITH_AS(Dielectric{d}, "dielectric: roughness must be in [0, 1], got 1.5", pbls::Error);
  d.roughness = 0.3f;
  d.roughness_v = -0.2f;
  CHECK_THROWS_WITH_AS(Dielectric{d}, Contains("dielectric: roughness_v must be in [0, 1]"), pbls::Error);
  d.roughness_v.reset();
  d.absorption = Spectrum(0.1f, -1.0f, 0.0f);
  CHECK_THROWS_WITH_AS(Dielectric{d}, "dielectric: absorption must be finite and >= 0, got (0.1, -1, 0)",
                       pbls::Error);
  d.absorption = Spectrum(0.1f, kNaN, 0.0f);
  CHECK_THROWS_WITH_AS(Dielectric{d}, Contains("dielectric: absorption must be finite and >= 0"), pbls::Error);
  d.absorption = Spectrum(0.1f, 2.0f, 0.0f);
  CHECK_NOTHROW(Dielectric{d});

  ConductorParams c;
  c.roughness = 1.5f;
  CHECK_THROWS_WITH_AS(Conductor{c}, "conductor: roughness must be in [0, 1], got 1.5", pbls::Error);
  c.roughness = -0.1f;
  CHECK_THROWS_WITH_AS(Conductor{c}, Contains("conductor: roughness must be in [0, 1]"), pbls::Error);
  c.roughness = 0.5f;
  c.roughness_v = 2.0f;
  CHECK_THROWS_WITH_AS(Conductor{c}, Contains("conductor: roughness_v"), pbls::Error);
  c.roughness_v.reset();
  c.ior.eta = Spectrum(0.0f, 1.0f, 1.0f);
  CHECK_THROWS_WITH_AS(Conductor{c}, Contains("conductor: eta must be finite and > 0"), pbls::Error);
  c.ior = conductor_preset("silver");
  c.ior.k = Spectrum(-1.0f, 1.0f, 1.0f);
  CHECK_THROWS_WITH_AS(Conductor{c}, Contains("conductor: k must be finite and >= 0"), pbls::Error);
  c.ior = conductor_preset("copper");
  c.color = Spectrum(1.1f, 0.5f, 0.5f);
  CHECK_THROWS_WITH_AS(Conductor{c}, Contains("conductor: color must be in [0, 1]"), pbls::Error);
  CHECK_THROWS_WITH_AS(conductor_preset("unobtainium"),
                       "conductor: unknown preset \"unobtainium\"; available: gold, silver, copper, aluminium",
                       pbls::Error);
  CHECK_NOTHROW(conductor_preset("aluminum"));

  CHECK_THROWS_WITH_AS(Plastic({Spectrum::Constant(0.5f), 0.0f, 0.0f}), Contains("plastic: ior must be finite and > 0"),
                       pbls::Error);
  CHECK_THROWS_WITH_AS(Plastic({Spectrum::Constant(0.5f), 1.5f, 1.01f}), Contains("plastic: roughness must be in [0, 1]"),
                       pbls::Error);
  CHECK_THROWS_WITH_AS(Plastic({Spectrum::Constant(2.0f), 1.5f, 0.0f}), Contains("plastic: albedo must be in [0, 1]"),
                       pbls::Error);
}

TEST_CASE("lights reject bad parameters") {
  CHECK_THROWS_WITH_AS(QuadLight({Vec3f::Zero(), Vec3f(1, 0, 0), Vec3f(2, 0, 0)}),
                       Contains("quad light: edge_u (1, 0, 0) and edge_v (2, 0, 0) must be non-zero and not parallel"),
                       pbls::Error);
  CHECK_THROWS_WITH_AS(QuadLight({Vec3f::Zero(), Vec3f::Zero(), Vec3f(0, 1, 0)}), Contains("not parallel"),
                       pbls::Error);
  CHECK_THROWS_WITH_AS(QuadLight({Vec3f::Zero(), Vec3f(1, 0, 0), Vec3f(0, 1, 0), Spectrum(-1, 0, 0)}),
                       Contains("quad light: radiance must be finite and >= 0"), pbls::Error);
  CHECK_THROWS_WITH_AS(QuadLight({Vec3f(kNaN, 0, 0), Vec3f(1, 0, 0), Vec3f(0, 1, 0)}),
                       Contains("quad light: corner must be finite"), pbls::Error);
  CHECK_THROWS_WITH_AS(SphereLight({Vec3f::Zero(), 0.0f}), "sphere light: radius must be finite and > 0, got 0",
                       pbls::Error);
  CHECK_THROWS_WITH_AS(SphereLight({Vec3f::Zero(), 1.0f, Spectrum(1, kNaN, 1)}),
                       Contains("sphere light: radiance"), pbls::Error);
  CHECK_THROWS_WITH_AS(SunLight({Vec3f::Zero()}), Contains("sun: direction must be non-zero"), pbls::Error);
  CHECK_THROWS_WITH_AS(SunLight({Vec3f(0, 1, 0), Spectrum::Ones(), 90.0f}),
                       "sun: angular_radius_deg must be in [0, 90), got 90", pbls::Error);
  CHECK_THROWS_WITH_AS(SunLight({Vec3f(0, 1, 0), Spectrum(-1, 1, 1)}), Contains("sun: irradiance"), pbls::Error);
  CHECK_THROWS_WITH_AS(ConstantEnvironment(Spectrum(1, 1, kNaN)), Contains("constant environment: radiance"),
                       pbls::Error);
  CHECK_THROWS_WITH_AS(Sampler(0, 0), "sampler: samples_per_pixel must be at least 1, got 0", pbls::Error);
}
