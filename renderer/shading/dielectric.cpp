#include "render/shading/fresnel.h"
#include "render/shading/materials.h"
#include "validate.h"

#include <algorithm>
#include <cmath>

namespace pbls::render {

namespace {

float clamped_alpha(float roughness) { return std::max(roughness * roughness, Conductor::kMinAlpha); }

// The generalised half vector of (wo, wi) (Walter et al. 2007, eq. 16),
// with what eval() and pdf() share. valid is false where the pair has no
// microfacet that could connect them: grazing directions, a degenerate
// half vector, or a facet that faces away from wo or wi.
struct HalfVector {
  Vec3f m = Vec3f(0, 0, 1);
  float etap = 1.0f;   ///< eta(wi side) / eta(wo side), 1 for reflection
  float dom = 0.0f;    ///< wo . m
  float dim = 0.0f;    ///< wi . m
  bool reflect = true;
  bool valid = false;
};

HalfVector half_vector(const Vec3f& wo, const Vec3f& wi, float ior) {
  HalfVector h;
  const float co = wo.z(), ci = wi.z();
  if (co == 0.0f || ci == 0.0f) return h;
  h.reflect = co * ci > 0.0f;
  h.etap = h.reflect ? 1.0f : (co > 0.0f ? ior : 1.0f / ior);
  Vec3f m = h.etap * wi + wo;
  const float len2 = m.squaredNorm();
  if (!(len2 > 0.0f)) return h;
  m /= std::sqrt(len2);
  if (m.z() < 0.0f) m = -m;
  h.m = m;
  h.dom = wo.dot(m);
  h.dim = wi.dot(m);
  // A facet contributes only if both directions see its front on their
  // own side of the macro-surface.
  h.valid = h.dom * co > 0.0f && h.dim * ci > 0.0f;
  return h;
}

// Fresnel reflectance at the facet m. A transmitted pair satisfies Snell's
// law about m, so F is the same seen from either side; it is evaluated
// from the outside, where it is well conditioned (from inside, 1 - F
// goes as the square root of the distance to the critical angle, and
// float rounding there broke the reciprocity of f_t by 0.5%).
float facet_fresnel(const HalfVector& h, float ior) {
  if (!h.reflect && h.dom < 0.0f) return fresnel_dielectric(std::abs(h.dim), ior).reflectance;
  return fresnel_dielectric(std::abs(h.dom), h.dom > 0.0f ? ior : 1.0f / ior).reflectance;
}

}  // namespace

Dielectric::Dielectric(const DielectricParams& params)
    : Material(false),
      ior_(params.ior),
      transmittance_(params.transmittance),
      absorption_(params.absorption),
      ggx_(clamped_alpha(params.roughness), clamped_alpha(params.roughness_v.value_or(params.roughness))),
      delta_(true) {
  detail::check_positive("dielectric", "ior", params.ior);
  detail::check_unit_spectrum("dielectric", "transmittance", params.transmittance);
  detail::check_unit_interval("dielectric", "roughness", params.roughness);
  if (params.roughness_v) detail::check_unit_interval("dielectric", "roughness_v", *params.roughness_v);
  detail::check_nonnegative_spectrum("dielectric", "absorption", params.absorption);
  const float ru = params.roughness, rv = params.roughness_v.value_or(params.roughness);
  const bool smooth = ru * ru < Conductor::kMinAlpha && rv * rv < Conductor::kMinAlpha;
  // Index matched: see the class comment.
  const bool matched = std::abs(1.0f - 1.0f / ior_) < Conductor::kMinAlpha;
  delta_ = smooth || matched;
}

std::optional<BsdfSample> Dielectric::sample_smooth(const Vec3f& wo, float u_lobe) const {
  const bool outside = wo.z() >= 0.0f;
  // eta_t / eta_i along the path: from wo's side into the other one.
  const float eta = outside ? ior_ : 1.0f / ior_;
  const DielectricFresnel fr = fresnel_dielectric(std::abs(wo.z()), eta);
  BsdfSample s;
  s.delta = true;
  if (u_lobe < fr.reflectance) {
    // Chosen with probability F and worth F: weight 1.
    s.wi = Vec3f(-wo.x(), -wo.y(), wo.z());
    s.weight = Spectrum::Ones();
    s.pdf = fr.reflectance;
    return s;
  }
  // Chosen with probability 1 - F and worth (1 - F) / eta^2.
  s.wi = refract_local(wo, eta, fr.cos_t).normalized();
  s.weight = transmittance_ / (eta * eta);
  s.pdf = 1.0f - fr.reflectance;
  s.eta = eta;
  return s;
}

Spectrum Dielectric::eval(const Vec3f& wo, const Vec3f& wi) const {
  if (delta_) return Spectrum::Zero();
  const HalfVector h = half_vector(wo, wi, ior_);
  if (!h.valid) return Spectrum::Zero();
  const float f = facet_fresnel(h, ior_);
  const float dg = ggx_.d(h.m) * ggx_.g2(wo, wi);
  const float abs_co = std::abs(wo.z());
  // Both lobes times |cos_i| (which cancels one factor of the denominators).
  if (h.reflect) return Spectrum::Constant(f * dg / (4.0f * abs_co));
  const float denom = h.dim + h.dom / h.etap;
  const float ft = (1.0f - f) * dg * std::abs(h.dim * h.dom) / (abs_co * denom * denom) / (h.etap * h.etap);
  return transmittance_ * ft;
}

float Dielectric::pdf(const Vec3f& wo, const Vec3f& wi) const {
  if (delta_) return 0.0f;
  const HalfVector h = half_vector(wo, wi, ior_);
  if (!h.valid) return 0.0f;
  const float f = facet_fresnel(h, ior_);
  // Visible normals of wo seen from its own side: m faces +z, so from
  // inside they are those of -wo.
  const Vec3f wo_up = wo.z() > 0.0f ? wo : Vec3f(-wo);
  const float dv = ggx_.d_visible(wo_up, h.m);
  if (h.reflect) return f * dv / (4.0f * std::abs(h.dom));
  const float denom = h.dim + h.dom / h.etap;
  return (1.0f - f) * dv * std::abs(h.dim) / (denom * denom);
}

std::optional<BsdfSample> Dielectric::sample(const Vec3f& wo, float u_lobe, const Vec2f& u) const {
  if (delta_) return sample_smooth(wo, u_lobe);
  if (wo.z() == 0.0f) return std::nullopt;
  const bool outside = wo.z() > 0.0f;
  const Vec3f m = ggx_.sample_visible(outside ? wo : Vec3f(-wo), u);
  // The facet seen from wo's side, and the relative index across it.
  const Vec3f n = outside ? m : Vec3f(-m);
  const float c = wo.dot(n);
  if (!(c > 0.0f)) return std::nullopt;
  const float eta = outside ? ior_ : 1.0f / ior_;
  const DielectricFresnel fr = fresnel_dielectric(c, eta);
  BsdfSample s;
  if (u_lobe < fr.reflectance) {
    s.wi = reflect(wo, n);
    if (s.wi.z() * wo.z() <= 0.0f) return std::nullopt;
  } else {
    // Snell about the facet: tangential part -(wo - c n) / eta, normal
    // part -cos_t n.
    s.wi = (-wo / eta + (c / eta - fr.cos_t) * n).normalized();
    if (s.wi.z() * wo.z() >= 0.0f) return std::nullopt;
    s.eta = eta;
  }
  // Density and weight from the half vector of (wo, wi), as pdf() and
  // eval() compute them, so that the three agree to rounding (m and the
  // recomputed half vector differ in the last bits).
  s.pdf = pdf(wo, s.wi);
  if (!(s.pdf > 0.0f) || !std::isfinite(s.pdf)) return std::nullopt;
  s.weight = eval(wo, s.wi) / s.pdf;
  if (!is_finite(s.weight)) return std::nullopt;
  return s;
}

}  // namespace pbls::render
