#include "render/shading/materials.h"
#include "render/shading/warp.h"
#include "validate.h"

namespace pbls::render {

Diffuse::Diffuse(const DiffuseParams& params) : Material(params.two_sided), albedo_(params.albedo) {
  detail::check_unit_spectrum("diffuse", "albedo", params.albedo);
}

Spectrum Diffuse::eval(const Vec3f& wo, const Vec3f& wi) const {
  if (wo.z() <= 0.0f || wi.z() <= 0.0f) return Spectrum::Zero();
  return albedo_ * (wi.z() * kInvPi);
}

float Diffuse::pdf(const Vec3f& wo, const Vec3f& wi) const {
  if (wo.z() <= 0.0f) return 0.0f;
  return cosine_hemisphere_pdf(wi.z());
}

std::optional<BsdfSample> Diffuse::sample(const Vec3f& wo, float, const Vec2f& u) const {
  if (wo.z() <= 0.0f) return std::nullopt;
  const Vec3f wi = square_to_cosine_hemisphere(u);
  if (wi.z() <= 0.0f) return std::nullopt;
  BsdfSample s;
  s.wi = wi;
  s.weight = albedo_;  // (albedo / pi) cos / (cos / pi)
  s.pdf = cosine_hemisphere_pdf(wi.z());
  return s;
}

}  // namespace pbls::render
