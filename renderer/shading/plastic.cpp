#include "render/shading/fresnel.h"
#include "render/shading/materials.h"
#include "render/shading/warp.h"
#include "validate.h"

#include <algorithm>

namespace pbls::render {

namespace {

// E(mu) is tabulated at 64 cosines: it varies smoothly in mu (by less than
// 0.01 between nodes except at grazing angles), so linear interpolation is
// accurate to ~1e-3. Each node integrates the specular lobe with a 32 x 32
// stratified grid of visible-normal samples; the integrand F G2 / G1 lies
// in [0, 1] and is smooth, so the midpoint rule is accurate to ~1e-4.
constexpr int kTableSize = 64;
constexpr int kTableGrid = 32;

float specular_albedo_integral(const Ggx& ggx, float eta, float mu) {
  const Vec3f wo(safe_sqrt(1.0f - mu * mu), 0.0f, mu);
  double sum = 0.0;
  for (int i = 0; i < kTableGrid; ++i) {
    for (int j = 0; j < kTableGrid; ++j) {
      const Vec2f u((i + 0.5f) / kTableGrid, (j + 0.5f) / kTableGrid);
      const Vec3f m = ggx.sample_visible(wo, u);
      const Vec3f wi = reflect(wo, m);
      if (wi.z() <= 0.0f || wo.dot(m) <= 0.0f) continue;
      sum += fresnel_dielectric(wo.dot(m), eta).reflectance * ggx.g2(wo, wi) / ggx.g1(wo);
    }
  }
  return static_cast<float>(sum / (kTableGrid * kTableGrid));
}

}  // namespace

Plastic::Plastic(const PlasticParams& params)
    : Material(params.two_sided),
      albedo_(params.albedo),
      eta_(params.ior),
      smooth_(params.roughness * params.roughness < Conductor::kMinAlpha),
      ggx_(std::max(params.roughness * params.roughness, Conductor::kMinAlpha),
           std::max(params.roughness * params.roughness, Conductor::kMinAlpha)) {
  detail::check_unit_spectrum("plastic", "albedo", params.albedo);
  detail::check_positive("plastic", "ior", params.ior);
  detail::check_unit_interval("plastic", "roughness", params.roughness);

  // Fdr_int from Fdr_ext by 1 - Fdr_int = (1 - Fdr_ext) / eta^2 (conservation
  // of etendue across the interface), which avoids integrating through the
  // critical-angle kink on the inside.
  const float fdr_ext = fresnel_diffuse_reflectance(eta_);
  fdr_int_ = 1.0f - (1.0f - fdr_ext) / (eta_ * eta_);
  if (smooth_) {
    e_avg_ = fdr_ext;
  } else {
    e_table_.resize(kTableSize);
    double avg = 0.0;
    for (int j = 0; j < kTableSize; ++j) {
      const float mu = (j + 0.5f) / kTableSize;
      e_table_[j] = specular_albedo_integral(ggx_, eta_, mu);
      avg += 2.0 * e_table_[j] * mu / kTableSize;
    }
    e_avg_ = static_cast<float>(avg);
  }
  const Spectrum escape = albedo_ * (1.0f - fdr_int_) / (Spectrum::Ones() - albedo_ * fdr_int_);
  diffuse_albedo_mean_ = escape.mean();
  // 1 - E_avg > 0 always: a dielectric coat transmits part of the light at
  // every angle except grazing.
  diffuse_scale_ = escape / (kPi * std::max(1.0f - e_avg_, 1e-6f));
}

float Plastic::specular_albedo(float cos_o) const {
  cos_o = std::clamp(cos_o, 0.0f, 1.0f);
  if (smooth_) return fresnel_dielectric(cos_o, eta_).reflectance;
  const float x = std::clamp(cos_o * kTableSize - 0.5f, 0.0f, kTableSize - 1.0f);
  const int j = std::min(static_cast<int>(x), kTableSize - 2);
  const float t = x - static_cast<float>(j);
  return (1.0f - t) * e_table_[j] + t * e_table_[j + 1];
}

float Plastic::specular_probability(float cos_o) const {
  const float es = specular_albedo(cos_o);
  const float ed = (1.0f - es) * diffuse_albedo_mean_;
  return es + ed > 0.0f ? es / (es + ed) : 0.5f;
}

Spectrum Plastic::diffuse_eval(float cos_o, float cos_i) const {
  return diffuse_scale_ * ((1.0f - specular_albedo(cos_i)) * (1.0f - specular_albedo(cos_o)) * cos_i);
}

Spectrum Plastic::specular_eval(const Vec3f& wo, const Vec3f& wi) const {
  const Vec3f h = (wo + wi).normalized();
  const float f = fresnel_dielectric(wo.dot(h), eta_).reflectance;
  return Spectrum::Constant(ggx_.d(h) * ggx_.g2(wo, wi) * f / (4.0f * wo.z()));
}

float Plastic::specular_pdf(const Vec3f& wo, const Vec3f& wi) const {
  const Vec3f h = (wo + wi).normalized();
  const float c = wo.dot(h);
  return c > 0.0f ? ggx_.d_visible(wo, h) / (4.0f * c) : 0.0f;
}

Spectrum Plastic::eval(const Vec3f& wo, const Vec3f& wi) const {
  if (wo.z() <= 0.0f || wi.z() <= 0.0f) return Spectrum::Zero();
  Spectrum f = diffuse_eval(wo.z(), wi.z());
  if (!smooth_) f += specular_eval(wo, wi);
  return f;
}

float Plastic::pdf(const Vec3f& wo, const Vec3f& wi) const {
  if (wo.z() <= 0.0f || wi.z() <= 0.0f) return 0.0f;
  const float ps = specular_probability(wo.z());
  float p = (1.0f - ps) * cosine_hemisphere_pdf(wi.z());
  if (!smooth_) p += ps * specular_pdf(wo, wi);
  return p;
}

std::optional<BsdfSample> Plastic::sample(const Vec3f& wo, float u_lobe, const Vec2f& u) const {
  if (wo.z() <= 0.0f) return std::nullopt;
  const float ps = specular_probability(wo.z());
  BsdfSample s;
  if (u_lobe < ps) {
    if (smooth_) {
      s.wi = Vec3f(-wo.x(), -wo.y(), wo.z());
      s.weight = Spectrum::Constant(fresnel_dielectric(wo.z(), eta_).reflectance / ps);
      s.pdf = ps;
      s.delta = true;
      return s;
    }
    const Vec3f m = ggx_.sample_visible(wo, u);
    if (wo.dot(m) <= 0.0f) return std::nullopt;
    s.wi = reflect(wo, m);
  } else {
    s.wi = square_to_cosine_hemisphere(u);
  }
  if (s.wi.z() <= 0.0f) return std::nullopt;
  s.pdf = pdf(wo, s.wi);
  if (!(s.pdf > 0.0f)) return std::nullopt;
  s.weight = eval(wo, s.wi) / s.pdf;
  return s;
}

}  // namespace pbls::render
