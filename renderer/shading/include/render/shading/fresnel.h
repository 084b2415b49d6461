/// @file fresnel.h
/// @brief Fresnel reflectance of dielectric and conducting interfaces, and
/// the mirror and refraction directions.
///
/// Conventions: cos_i >= 0 is the cosine between the incident direction and
/// the normal on the incident side; eta = eta_t / eta_i is the ratio of the
/// refractive index on the far side to that on the incident side.
#pragma once

#include "render/shading/math.h"

#include <algorithm>
#include <cmath>

namespace pbls::render {

struct DielectricFresnel {
  float reflectance = 1.0f;  ///< F, unpolarised
  float cos_t = 0.0f;        ///< cosine of the refracted direction; 0 under total internal reflection
};

/// Exact unpolarised Fresnel reflectance of a smooth dielectric interface:
/// the mean of the s and p amplitude ratios squared (Born and Wolf, sec.
/// 1.5.2), r_s = (cos_i - eta cos_t) / (cos_i + eta cos_t),
/// r_p = (eta cos_i - cos_t) / (eta cos_i + cos_t), with Snell's law
/// sin_t = sin_i / eta. Total internal reflection when sin_t >= 1.
inline DielectricFresnel fresnel_dielectric(float cos_i, float eta) {
  cos_i = std::clamp(cos_i, 0.0f, 1.0f);
  const float sin2_t = (1.0f - cos_i * cos_i) / (eta * eta);
  if (sin2_t >= 1.0f) return {1.0f, 0.0f};
  const float cos_t = std::sqrt(1.0f - sin2_t);
  const float rs = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
  const float rp = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
  return {0.5f * (rs * rs + rp * rp), cos_t};
}

/// Exact unpolarised reflectance of a conductor with complex relative index
/// eta + i k per channel (Born and Wolf, sec. 14.2): the dielectric formula
/// with complex eta and the complex cos_t of Snell's law.
Spectrum fresnel_conductor(float cos_i, const Spectrum& eta, const Spectrum& k);

/// Schlick 1994: F0 + (1 - F0) (1 - cos_i)^5, the usual artist-facing
/// approximation parametrised by the colour at normal incidence.
inline Spectrum fresnel_schlick(float cos_i, const Spectrum& f0) {
  const float m = 1.0f - std::clamp(cos_i, 0.0f, 1.0f);
  const float m2 = m * m;
  return f0 + (Spectrum::Ones() - f0) * (m2 * m2 * m);
}

/// Hemispherical average of the dielectric reflectance for light arriving
/// from the side where eta = eta_t / eta_i applies, weighted by cosine:
/// 2 int_0^1 F(mu, eta) mu dmu, by composite Simpson quadrature in double.
float fresnel_diffuse_reflectance(float eta);

/// Mirror direction of w about the normal n (both unit; result unit).
inline Vec3f reflect(const Vec3f& w, const Vec3f& n) { return 2.0f * w.dot(n) * n - w; }

/// Refracted direction, local frame (z = normal): w points away from the
/// surface on the side of w.z()'s sign, eta = eta_t / eta_i for that side,
/// cos_t from fresnel_dielectric. The result points into the other side:
/// its tangential part is -w_xy / eta (Snell), its z is -sign(w.z) cos_t.
inline Vec3f refract_local(const Vec3f& w, float eta, float cos_t) {
  const float s = w.z() >= 0.0f ? 1.0f : -1.0f;
  return Vec3f(-w.x() / eta, -w.y() / eta, -s * cos_t);
}

}  // namespace pbls::render
