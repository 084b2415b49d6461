#include "render/shading/fresnel.h"
#include "render/shading/materials.h"
#include "validate.h"

#include <algorithm>
#include <cmath>

namespace pbls::render {

ConductorIor conductor_preset(const std::string& name) {
  // Optical constants n + i k of the pure metals (measured spectra, e.g.
  // Palik's handbook, reduced to the R, G, B channels).
  if (name == "gold") return {Spectrum(0.143119f, 0.374957f, 1.442479f), Spectrum(3.983160f, 2.385721f, 1.603215f)};
  if (name == "silver") return {Spectrum(0.155265f, 0.116723f, 0.138381f), Spectrum(4.828343f, 3.122246f, 2.146950f)};
  if (name == "copper") return {Spectrum(0.200438f, 0.924033f, 1.102212f), Spectrum(3.912949f, 2.452848f, 2.142188f)};
  if (name == "aluminium" || name == "aluminum") {
    return {Spectrum(1.657460f, 0.880369f, 0.521229f), Spectrum(9.223869f, 6.269523f, 4.837001f)};
  }
  throw Error("conductor: unknown preset \"" + name + "\"; available: gold, silver, copper, aluminium");
}

namespace {

float roughness_to_alpha(float roughness) {
  return std::max(roughness * roughness, Conductor::kMinAlpha);
}

}  // namespace

Conductor::Conductor(const ConductorParams& params)
    : Material(params.two_sided),
      ior_(params.ior),
      color_(params.color),
      ggx_(roughness_to_alpha(params.roughness), roughness_to_alpha(params.roughness_v.value_or(params.roughness))),
      delta_(false) {
  detail::check_unit_interval("conductor", "roughness", params.roughness);
  if (params.roughness_v) detail::check_unit_interval("conductor", "roughness_v", *params.roughness_v);
  if (color_) {
    detail::check_unit_spectrum("conductor", "color", *color_);
  } else {
    detail::check_positive_spectrum("conductor", "eta", ior_.eta);
    detail::check_nonnegative_spectrum("conductor", "k", ior_.k);
  }
  const float ru = params.roughness, rv = params.roughness_v.value_or(params.roughness);
  delta_ = ru * ru < kMinAlpha && rv * rv < kMinAlpha;
}

Spectrum Conductor::fresnel(float cos_i) const {
  return color_ ? fresnel_schlick(cos_i, *color_) : fresnel_conductor(cos_i, ior_.eta, ior_.k);
}

Spectrum Conductor::eval(const Vec3f& wo, const Vec3f& wi) const {
  if (delta_ || wo.z() <= 0.0f || wi.z() <= 0.0f) return Spectrum::Zero();
  const Vec3f h = (wo + wi).normalized();
  // D G2 F / (4 cos_o cos_i), times cos_i.
  return fresnel(wo.dot(h)) * (ggx_.d(h) * ggx_.g2(wo, wi) / (4.0f * wo.z()));
}

float Conductor::pdf(const Vec3f& wo, const Vec3f& wi) const {
  if (delta_ || wo.z() <= 0.0f || wi.z() <= 0.0f) return 0.0f;
  const Vec3f h = (wo + wi).normalized();
  // D_wo(h) / (4 wo.h): the Jacobian of the reflection map h -> wi
  // (Walter et al. 2007).
  const float c = wo.dot(h);
  return c > 0.0f ? ggx_.d_visible(wo, h) / (4.0f * c) : 0.0f;
}

std::optional<BsdfSample> Conductor::sample(const Vec3f& wo, float, const Vec2f& u) const {
  if (wo.z() <= 0.0f) return std::nullopt;
  BsdfSample s;
  if (delta_) {
    s.wi = Vec3f(-wo.x(), -wo.y(), wo.z());
    s.weight = fresnel(wo.z());
    s.pdf = 1.0f;
    s.delta = true;
    return s;
  }
  const Vec3f m = ggx_.sample_visible(wo, u);
  if (wo.dot(m) <= 0.0f) return std::nullopt;
  const Vec3f wi = reflect(wo, m);
  if (wi.z() <= 0.0f) return std::nullopt;
  // The density and Fresnel term use the half vector of (wo, wi) as pdf()
  // and eval() do, not m, so that they agree to the last bit (m and h
  // differ by rounding, which matters for the sharpest lobes at grazing).
  const Vec3f h = (wo + wi).normalized();
  const float c = wo.dot(h);
  if (!(c > 0.0f)) return std::nullopt;
  s.wi = wi;
  s.pdf = ggx_.d_visible(wo, h) / (4.0f * c);
  if (!(s.pdf > 0.0f) || !std::isfinite(s.pdf)) return std::nullopt;
  // f cos_i / pdf = F D G2 / (4 cos_o) / (G1 c D / cos_o / (4 c)) = F G2 / G1.
  s.weight = fresnel(c) * (ggx_.g2(wo, wi) / ggx_.g1(wo));
  return s;
}

}  // namespace pbls::render
