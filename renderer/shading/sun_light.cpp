#include "render/shading/lights.h"
#include "render/shading/warp.h"
#include "validate.h"

#include <cmath>

namespace pbls::render {

SunLight::SunLight(const SunLightParams& params) : irradiance_(params.irradiance) {
  detail::check_finite("sun", "direction", params.direction);
  const float len = params.direction.norm();
  if (!(len > 0.0f)) detail::fail("sun", "direction", "non-zero", detail::to_string(params.direction));
  detail::check_nonnegative_spectrum("sun", "irradiance", params.irradiance);
  const float deg = params.angular_radius_deg;
  if (!(std::isfinite(deg) && deg >= 0.0f && deg < 90.0f)) {
    detail::fail("sun", "angular_radius_deg", "in [0, 90)", detail::to_string(deg));
  }
  dir_ = params.direction / len;
  frame_ = Frame(dir_);
  const double theta = static_cast<double>(deg) * M_PI / 180.0;
  // 1 - cos = 2 sin^2(theta / 2): no cancellation for the real sun's 4.65 mrad.
  const double omc = 2.0 * std::sin(0.5 * theta) * std::sin(0.5 * theta);
  one_minus_cos_ = static_cast<float>(omc);
  delta_ = !(one_minus_cos_ > 0.0f);
  // E = int_cone L cos dOmega = pi L sin^2 theta_s for a surface facing the sun.
  const double sin2 = omc * (2.0 - omc);
  disk_radiance_ = delta_ ? Spectrum::Zero() : Spectrum(irradiance_ / static_cast<float>(M_PI * sin2));
}

bool SunLight::in_cone(const Vec3f& wi) const {
  // |wi - dir|^2 = 2 (1 - cos): accurate for small angles, unlike 1 - dot.
  return !delta_ && (wi - dir_).squaredNorm() <= 2.0f * one_minus_cos_;
}

std::optional<LightSample> SunLight::sample(const Vec3f&, const Vec2f& u) const {
  LightSample s;
  s.dist = kInf;
  if (delta_) {
    s.wi = dir_;
    s.radiance = irradiance_;
    s.pdf = 1.0f;
    s.delta = true;
    return s;
  }
  s.wi = frame_.to_world(square_to_uniform_cone(u, one_minus_cos_)).normalized();
  s.radiance = disk_radiance_;
  s.pdf = uniform_cone_pdf(one_minus_cos_);
  return s;
}

float SunLight::pdf(const Vec3f&, const Vec3f& wi, const Vec3f&, const Vec3f&) const {
  return in_cone(wi) ? uniform_cone_pdf(one_minus_cos_) : 0.0f;
}

Spectrum SunLight::radiance(const Vec3f& wi, const Vec3f&) const {
  return in_cone(wi) ? disk_radiance_ : Spectrum::Zero();
}

float SunLight::power(float scene_radius) const {
  // The flux through the scene's bounding disk facing the sun.
  return luminance(irradiance_) * kPi * scene_radius * scene_radius;
}

}  // namespace pbls::render
