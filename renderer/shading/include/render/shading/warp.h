/// @file warp.h
/// @brief Maps from the unit square to directions and points, with their
/// densities.
///
/// Each square_to_X(u) maps u in [0,1)^2 to X; X_pdf gives the density of the
/// result with respect to solid angle (directions) or area (points).
/// Directions are in a local frame with z as the pole.
#pragma once

#include "render/shading/math.h"

#include <algorithm>
#include <cmath>

namespace pbls::render {

/// sqrt(max(0, x)): rounding can push 1 - cos^2 slightly below zero.
inline float safe_sqrt(float x) { return std::sqrt(std::max(0.0f, x)); }

/// Shirley and Chiu 1997, "A Low Distortion Map Between Disk and Square",
/// in the form with one branch per pair of opposite wedges. Uniform on the
/// unit disk: density 1/pi.
inline Vec2f square_to_concentric_disk(const Vec2f& u) {
  const float a = 2.0f * u.x() - 1.0f;
  const float b = 2.0f * u.y() - 1.0f;
  if (a == 0.0f && b == 0.0f) return Vec2f::Zero();
  float r, phi;
  if (std::abs(a) > std::abs(b)) {
    r = a;
    phi = (kPi / 4.0f) * (b / a);
  } else {
    r = b;
    phi = (kPi / 2.0f) - (kPi / 4.0f) * (a / b);
  }
  return Vec2f(r * std::cos(phi), r * std::sin(phi));
}
inline float concentric_disk_pdf() { return kInvPi; }

/// Malley's method: project the uniform disk up to the hemisphere, density
/// cos(theta)/pi.
inline Vec3f square_to_cosine_hemisphere(const Vec2f& u) {
  const Vec2f d = square_to_concentric_disk(u);
  return Vec3f(d.x(), d.y(), safe_sqrt(1.0f - d.squaredNorm()));
}
inline float cosine_hemisphere_pdf(float cos_theta) { return cos_theta > 0.0f ? cos_theta * kInvPi : 0.0f; }

/// Archimedes: z uniform in [-1, 1] is uniform on the sphere; density 1/(4 pi).
inline Vec3f square_to_uniform_sphere(const Vec2f& u) {
  const float z = 1.0f - 2.0f * u.x();
  const float r = safe_sqrt(1.0f - z * z);
  const float phi = 2.0f * kPi * u.y();
  return Vec3f(r * std::cos(phi), r * std::sin(phi), z);
}
inline float uniform_sphere_pdf() { return 0.25f * kInvPi; }

/// z uniform in [0, 1): the upper hemisphere, density 1/(2 pi).
inline Vec3f square_to_uniform_hemisphere(const Vec2f& u) {
  const float z = 1.0f - u.x();
  const float r = safe_sqrt(1.0f - z * z);
  const float phi = 2.0f * kPi * u.y();
  return Vec3f(r * std::cos(phi), r * std::sin(phi), z);
}
inline float uniform_hemisphere_pdf() { return 0.5f * kInvPi; }

/// Uniform over the cone of directions within theta_max of +z. The cone is
/// given by one_minus_cos_max = 1 - cos(theta_max) so that narrow cones keep
/// their precision: for the sun (theta_max = 4.65e-3 rad) cos(theta_max) in
/// float is off by 0.5% in 1 - cos, and so would be the density. With
/// x = u.x * one_minus_cos_max, cos(theta) = 1 - x and sin(theta) =
/// sqrt(x (2 - x)) without cancellation. Density 1 / (2 pi one_minus_cos_max).
inline Vec3f square_to_uniform_cone(const Vec2f& u, float one_minus_cos_max) {
  const float x = u.x() * one_minus_cos_max;
  const float sin_theta = safe_sqrt(x * (2.0f - x));
  const float phi = 2.0f * kPi * u.y();
  return Vec3f(sin_theta * std::cos(phi), sin_theta * std::sin(phi), 1.0f - x);
}
inline float uniform_cone_pdf(float one_minus_cos_max) {
  return one_minus_cos_max > 0.0f ? 1.0f / (2.0f * kPi * one_minus_cos_max) : 0.0f;
}

/// Uniform on a triangle, as barycentric coordinates (b0, b1) of the first
/// two vertices (b2 = 1 - b0 - b1): the square-root map of Osada et al. 2002,
/// "Shape Distributions". The area density is 1 / (triangle area).
inline Vec2f square_to_uniform_triangle(const Vec2f& u) {
  const float s = std::sqrt(u.x());
  return Vec2f(1.0f - s, u.y() * s);
}

}  // namespace pbls::render
