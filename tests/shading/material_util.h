// Helpers shared by the material tests.
#pragma once

#include "chi_square.h"
#include "render/shading/material.h"

#include <cmath>

namespace pbls::render::test {

/// Independent reference for the dielectric Fresnel reflectance, in the
/// angle form of Fresnel's equations (Born and Wolf, sec. 1.5.2):
/// R = (sin^2(ti - tt) / sin^2(ti + tt) + tan^2(ti - tt) / tan^2(ti + tt)) / 2,
/// in double; eta = eta_t / eta_i.
inline double reference_fresnel(double cos_i, double eta) {
  const double ti = std::acos(std::min(1.0, std::max(0.0, cos_i)));
  const double st = std::sin(ti) / eta;
  if (st >= 1.0) return 1.0;
  if (ti < 1e-6) return std::pow((eta - 1.0) / (eta + 1.0), 2.0);
  const double tt = std::asin(st);
  const double s = std::sin(ti - tt) / std::sin(ti + tt);
  const double t = std::tan(ti - tt) / std::tan(ti + tt);
  return 0.5 * (s * s + t * t);
}

/// Directional albedo int eval(wo, wi) dwi over the upper hemisphere, by
/// nested adaptive Simpson on (theta, phi).
inline Spectrum directional_albedo(const Material& m, const Vec3f& wo, double tolerance = 1e-6) {
  Spectrum out;
  for (int c = 0; c < 3; ++c) {
    out[c] = static_cast<float>(integrate_2d(
        [&](double theta, double phi) { return m.eval(wo, spherical(theta, phi))[c] * std::sin(theta); }, 0.0,
        0.5 * M_PI, 0.0, 2.0 * M_PI, tolerance));
  }
  return out;
}

}  // namespace pbls::render::test
