/// @file microfacet.h
/// @brief The anisotropic GGX (Trowbridge-Reitz) microfacet distribution with
/// Smith masking and sampling of visible normals.
///
/// Local frame, z = macro-normal, x/y the axes of alpha_x/alpha_y.
/// - D(m) = 1 / (pi ax ay (mx^2/ax^2 + my^2/ay^2 + mz^2)^2) (Walter et al.
///   2007, "Microfacet Models for Refraction through Rough Surfaces"; Heitz
///   2014, "Understanding the Masking-Shadowing Function in Microfacet-Based
///   BRDFs", JCGT 3(2), for the anisotropic form).
/// - Smith Lambda(w) = (sqrt(1 + (ax^2 wx^2 + ay^2 wy^2) / wz^2) - 1) / 2
///   (Heitz 2014); G1 = 1 / (1 + Lambda).
/// - Masking-shadowing is the height-correlated Smith form
///   G2 = 1 / (1 + Lambda(wo) + Lambda(wi)) (Heitz 2014), which is
///   what the microfacet model implies for uncorrelated heights and slopes
///   and is never above the separable product G1 G1.
/// - Visible normals D_wo(m) = G1(wo) max(0, wo.m) D(m) / wo.z (Heitz 2014)
///   are sampled exactly with Heitz 2018, "Sampling the GGX
///   Distribution of Visible Normals", JCGT 7(4).
#pragma once

#include "render/shading/math.h"
#include "render/shading/warp.h"

#include <cmath>

namespace pbls::render {

class Ggx {
 public:
  Ggx(float alpha_x, float alpha_y) : ax_(alpha_x), ay_(alpha_y) {}

  float alpha_x() const { return ax_; }
  float alpha_y() const { return ay_; }

  float d(const Vec3f& m) const {
    if (m.z() <= 0.0f) return 0.0f;
    const float x = m.x() / ax_, y = m.y() / ay_;
    const float e = x * x + y * y + m.z() * m.z();
    return 1.0f / (kPi * ax_ * ay_ * e * e);
  }

  float lambda(const Vec3f& w) const {
    const float z2 = w.z() * w.z();
    if (z2 == 0.0f) return kInf;
    const float t2 = (ax_ * ax_ * w.x() * w.x() + ay_ * ay_ * w.y() * w.y()) / z2;
    return 0.5f * (std::sqrt(1.0f + t2) - 1.0f);
  }

  float g1(const Vec3f& w) const { return 1.0f / (1.0f + lambda(w)); }
  float g2(const Vec3f& wo, const Vec3f& wi) const { return 1.0f / (1.0f + lambda(wo) + lambda(wi)); }

  /// Density of visible normals for wo (wo.z > 0).
  float d_visible(const Vec3f& wo, const Vec3f& m) const {
    const float c = wo.dot(m);
    if (c <= 0.0f || wo.z() <= 0.0f) return 0.0f;
    return g1(wo) * c * d(m) / wo.z();
  }

  /// Heitz 2018: stretch wo to the configuration of a unit
  /// roughness hemisphere, sample the projected area of the visible
  /// hemisphere (a disk, half of it warped by the foreshortening of the
  /// visible half-disk), lift to the hemisphere, unstretch. wo.z > 0.
  Vec3f sample_visible(const Vec3f& wo, const Vec2f& u) const {
    const Vec3f vh = Vec3f(ax_ * wo.x(), ay_ * wo.y(), wo.z()).normalized();
    const float len2 = vh.x() * vh.x() + vh.y() * vh.y();
    const Vec3f t1 = len2 > 0.0f ? Vec3f(-vh.y(), vh.x(), 0.0f) / std::sqrt(len2) : Vec3f(1.0f, 0.0f, 0.0f);
    const Vec3f t2 = vh.cross(t1);
    const float r = std::sqrt(u.x());
    const float phi = 2.0f * kPi * u.y();
    const float p1 = r * std::cos(phi);
    float p2 = r * std::sin(phi);
    const float s = 0.5f * (1.0f + vh.z());
    p2 = (1.0f - s) * safe_sqrt(1.0f - p1 * p1) + s * p2;
    const Vec3f nh = p1 * t1 + p2 * t2 + safe_sqrt(1.0f - p1 * p1 - p2 * p2) * vh;
    return Vec3f(ax_ * nh.x(), ay_ * nh.y(), std::max(1e-7f, nh.z())).normalized();
  }

 private:
  float ax_, ay_;
};

}  // namespace pbls::render
