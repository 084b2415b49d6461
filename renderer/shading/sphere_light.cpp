#include "render/shading/lights.h"
#include "render/shading/warp.h"
#include "validate.h"

#include <cmath>

namespace pbls::render {

SphereLight::SphereLight(const SphereLightParams& params) : params_(params) {
  detail::check_finite("sphere light", "centre", params.centre);
  detail::check_positive("sphere light", "radius", params.radius);
  detail::check_nonnegative_spectrum("sphere light", "radiance", params.radiance);
}

namespace {

// 1 - cos(theta_max) with sin^2(theta_max) = r^2 / d^2, written as
// sin^2 / (1 + cos) to keep its digits for distant spheres.
float one_minus_cos_max(float r2, float d2) {
  const float sin2 = r2 / d2;
  return sin2 / (1.0f + std::sqrt(std::max(0.0f, 1.0f - sin2)));
}

}  // namespace

std::optional<LightSample> SphereLight::sample(const Vec3f& p, const Vec2f& u) const {
  const Vec3f to_centre = params_.centre - p;
  const float d2 = to_centre.squaredNorm();
  const float r = params_.radius, r2 = r * r;
  LightSample s;
  s.radiance = params_.radiance;
  if (d2 > r2) {
    const float d = std::sqrt(d2);
    const float omc = one_minus_cos_max(r2, d2);
    const Vec3f local = square_to_uniform_cone(u, omc);
    s.wi = Frame(to_centre / d).to_world(local).normalized();
    // Nearest root of |p + t wi - c| = r along the sampled direction: t =
    // d cos - sqrt(r^2 - d^2 sin^2); sin^2 = x (2 - x), x = 1 - cos, rounded
    // to 0 at the cap's rim.
    const float x = 1.0f - local.z();
    const float disc = std::max(0.0f, r2 - d2 * x * (2.0f - x));
    s.dist = std::max(0.0f, d * local.z() - std::sqrt(disc));
    s.pdf = uniform_cone_pdf(omc);
    return s;
  }
  if (!params_.two_sided) return std::nullopt;
  const Vec3f n = square_to_uniform_sphere(u);
  const Vec3f d = params_.centre + r * n - p;
  const float dist2 = d.squaredNorm();
  const float dist = std::sqrt(dist2);
  if (!(dist > 0.0f)) return std::nullopt;
  s.wi = d / dist;
  const float cos_l = std::abs(n.dot(s.wi));
  if (!(cos_l > 0.0f)) return std::nullopt;
  s.dist = dist;
  s.pdf = dist2 / (4.0f * kPi * r2 * cos_l);
  if (!std::isfinite(s.pdf)) return std::nullopt;
  return s;
}

float SphereLight::pdf(const Vec3f& p, const Vec3f& wi, const Vec3f& on_light, const Vec3f& n_light) const {
  const float d2 = (params_.centre - p).squaredNorm();
  const float r2 = params_.radius * params_.radius;
  if (d2 > r2) return uniform_cone_pdf(one_minus_cos_max(r2, d2));
  if (!params_.two_sided) return 0.0f;
  const float cos_l = std::abs(n_light.dot(wi));
  if (!(cos_l > 0.0f)) return 0.0f;
  const float pdf = (on_light - p).squaredNorm() / (4.0f * kPi * r2 * cos_l);
  return std::isfinite(pdf) ? pdf : 0.0f;
}

Spectrum SphereLight::radiance(const Vec3f& wi, const Vec3f& n) const {
  return (params_.two_sided || n.dot(wi) < 0.0f) ? params_.radiance : Spectrum::Zero();
}

float SphereLight::power(float) const {
  const float area = 4.0f * kPi * params_.radius * params_.radius;
  return luminance(params_.radiance) * area * kPi * (params_.two_sided ? 2.0f : 1.0f);
}

}  // namespace pbls::render
