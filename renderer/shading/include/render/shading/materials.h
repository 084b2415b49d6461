/// @file materials.h
/// @brief The materials: Lambertian diffuse, rough or smooth dielectric
/// (with Beer-Lambert absorption inside), rough or smooth conductor, and
/// coated diffuse ("plastic").
///
/// Conventions shared by all of them (see material.h for the interface):
/// - Directions are local to the shading frame, z = the normal pointing out
///   of the object; wo.z() < 0 means the path arrived from inside.
/// - eval() and pdf() cover the non-delta lobes only. Where a material has
///   both kinds of lobe, pdf() includes the probability of choosing the
///   non-delta lobe, and sample() marks a delta lobe's result delta = true
///   with pdf = the probability of having chosen it. So for every material
///   and every non-delta sample, weight == eval(wo, wi) / pdf(wo, wi).
/// - Radiance transport: a refraction from the side of wo into the side of
///   wi with eta = eta(wi side) / eta(wo side) scales the path weight by
///   1 / eta^2 (radiance is compressed by eta^2 entering a denser medium;
///   Veach 1997, sec. 5.2). BsdfSample::eta reports that ratio.
/// - Opaque materials are one-sided in their local frame: zero and no
///   sample when wo.z() <= 0 or wi.z() <= 0. Whether the back of a surface is
///   shaded is Material::two_sided() (default true, "two_sided" in each
///   Params): the integrator then turns the frame towards the ray.
/// - Constructors validate their parameters and throw pbls::Error naming the
///   material and the bad value.
#pragma once

#include "render/shading/material.h"
#include "render/shading/microfacet.h"

#include <optional>
#include <string>
#include <vector>

namespace pbls::render {

// --------------------------------------------------------------------------
// Lambertian diffuse

struct DiffuseParams {
  Spectrum albedo = Spectrum::Constant(0.5f);  ///< each channel in [0, 1]
  bool two_sided = true;                        ///< see Material::two_sided()
};

/// f = albedo / pi. Sampled with the cosine-weighted hemisphere, so the
/// weight is exactly the albedo.
class Diffuse final : public Material {
 public:
  explicit Diffuse(const DiffuseParams& params);
  Spectrum eval(const Vec3f& wo, const Vec3f& wi) const override;
  float pdf(const Vec3f& wo, const Vec3f& wi) const override;
  std::optional<BsdfSample> sample(const Vec3f& wo, float u_lobe, const Vec2f& u) const override;
  Spectrum albedo() const override { return albedo_; }
  std::string type() const override { return "diffuse"; }

 private:
  Spectrum albedo_;
};

// --------------------------------------------------------------------------
// Dielectric, smooth or rough

struct DielectricParams {
  float ior = 1.5f;  ///< index inside the object relative to outside, > 0
  /// Multiplies the weight of every refraction (entering and leaving), each
  /// channel in [0, 1]. It is a per-crossing tint, not an absorption
  /// coefficient: a glass object seen through once is tinted twice.
  Spectrum transmittance = Spectrum::Ones();
  /// In [0, 1]; alpha = roughness^2 as for Conductor, and below the same
  /// threshold (alpha < Conductor::kMinAlpha) the interface is smooth.
  float roughness = 0.0f;
  /// If set, the roughness along the frame's t axis; `roughness` is then
  /// the one along s.
  std::optional<float> roughness_v = std::nullopt;
  /// Beer-Lambert absorption coefficient sigma_a of the inside, per
  /// channel, finite and >= 0, in 1 / scene unit (Material::absorption()).
  Spectrum absorption = Spectrum::Zero();
};

/// An interface between the outside (index 1) and an inside of index ior.
///
/// Smooth (both alphas below Conductor::kMinAlpha): reflection with
/// probability F (exact dielectric Fresnel), refraction otherwise; total
/// internal reflection handled. Both lobes are deltas, so eval() and pdf()
/// are zero. Reflection weight 1; refraction weight transmittance / eta^2
/// (see the file comment).
///
/// Rough: GGX microfacets (Walter et al. 2007, "Microfacet Models for
/// Refraction through Rough Surfaces", eqs. 20-21), with the
/// height-correlated G2 of microfacet.h. With etap = eta(wi side) /
/// eta(wo side) (1 for reflection) and the generalised half vector
/// m = normalise(etap wi + wo) turned to +z (Walter eq. 16):
///   f_r = F(wo.m) D(m) G2 / (4 |cos_o| |cos_i|),
///   f_t = transmittance (1 - F(wo.m)) D(m) G2 |wi.m| |wo.m|
///         / (|cos_o| |cos_i| (wi.m + wo.m / etap)^2) / etap^2.
/// Walter's eq. 21 is written with eta_o^2 / (eta_i wi.m + eta_o wo.m)^2;
/// dividing through by eta_i^2 gives the form above, whose last 1 / etap^2
/// is the radiance compression of the file comment. That factor makes f_t
/// the BTDF for radiance (what this unidirectional path tracer carries),
/// which is not symmetric: f_t(wo, wi) / eta(wo side)^2 = f_t(wi, wo) /
/// eta(wi side)^2 (Veach 1997, eq. 5.12). A light tracer carrying
/// importance would leave the factor out; none exists here. Microfacets
/// facing away from wo or wi contribute nothing. The single-scattering
/// model loses the energy of light scattered more than once among the
/// facets, a few percent at roughness 0.3, more when rougher; it never
/// gains any (tests/shading: the importance-weighted albedo <= 1).
///
/// Sampling draws m from the visible normals of wo (of -wo when wo is
/// inside, as the facets' normals face +z), reflects with probability
/// F(wo.m), refracts otherwise; pdf = D_wo(m) F / (4 |wo.m|) for
/// reflection and D_wo(m) (1 - F) |wi.m| / (wi.m + wo.m / etap)^2 for
/// transmission (the Jacobians of Walter eqs. 14 and 17). A facet tilted
/// by theta deflects the refracted ray by about theta |1 - 1/ior|: at
/// ior = 1 not at all, so the transmission lobe is a delta whatever the
/// roughness (and the generalised half vector is undefined). So a nearly
/// index-matched interface, |1 - 1/ior| < kMinAlpha, is smooth as well: it
/// reflects F < 3e-7 and refracts straight through.
class Dielectric final : public Material {
 public:
  explicit Dielectric(const DielectricParams& params);
  Spectrum eval(const Vec3f& wo, const Vec3f& wi) const override;
  float pdf(const Vec3f& wo, const Vec3f& wi) const override;
  std::optional<BsdfSample> sample(const Vec3f& wo, float u_lobe, const Vec2f& u) const override;
  bool is_delta() const override { return delta_; }
  Spectrum albedo() const override { return transmittance_; }
  std::string type() const override { return "dielectric"; }
  bool has_interior() const override { return true; }
  Spectrum absorption() const override { return absorption_; }
  float ior() const { return ior_; }
  const Ggx& distribution() const { return ggx_; }

 private:
  std::optional<BsdfSample> sample_smooth(const Vec3f& wo, float u_lobe) const;

  float ior_;
  Spectrum transmittance_;
  Spectrum absorption_;
  Ggx ggx_;
  bool delta_;
};

// --------------------------------------------------------------------------
// Conductor

/// Complex index of refraction eta + i k per RGB channel.
struct ConductorIor {
  Spectrum eta;
  Spectrum k;
};

/// Measured optical constants of pure metals evaluated at the RGB channels
/// (the values commonly used in physically based renderers): "gold",
/// "silver", "copper", "aluminium" (also spelt "aluminum"). Throws
/// pbls::Error listing the names for any other.
ConductorIor conductor_preset(const std::string& name);

struct ConductorParams {
  /// Complex index (default: aluminium). Ignored when `color` is set.
  ConductorIor ior = conductor_preset("aluminium");
  /// If set, Schlick's approximation with this reflectance at normal
  /// incidence (each channel in [0, 1]) replaces the complex-index Fresnel.
  std::optional<Spectrum> color;
  /// In [0, 1]; alpha = roughness^2 (the perceptually linear remapping of
  /// Burley 2012). Below roughness 0.0316 (alpha < 1e-3) the surface is a
  /// perfect mirror.
  float roughness = 0.0f;
  /// If set, the roughness along the frame's t axis (anisotropy); `roughness`
  /// is then the one along s.
  std::optional<float> roughness_v;
  bool two_sided = true;  ///< see Material::two_sided()
};

/// GGX microfacet reflection f = D G2 F / (4 cos_o cos_i), height-correlated
/// Smith G2, sampled through the visible normals (weight F G2 / G1(wo)).
/// When both alphas are below kMinAlpha it is a perfect mirror (delta) with
/// weight F(cos_o); a single alpha below it is clamped to kMinAlpha.
class Conductor final : public Material {
 public:
  /// alpha below which the lobe is a delta: its width (about 2 alpha rad) is
  /// then below a thousandth of a radian, and the peak of D (1 / (pi
  /// alpha^2) > 3e5) would only produce fireflies.
  static constexpr float kMinAlpha = 1e-3f;

  explicit Conductor(const ConductorParams& params);
  Spectrum eval(const Vec3f& wo, const Vec3f& wi) const override;
  float pdf(const Vec3f& wo, const Vec3f& wi) const override;
  std::optional<BsdfSample> sample(const Vec3f& wo, float u_lobe, const Vec2f& u) const override;
  bool is_delta() const override { return delta_; }
  Spectrum albedo() const override { return fresnel(1.0f); }
  std::string type() const override { return "conductor"; }
  Spectrum fresnel(float cos_i) const;

 private:
  ConductorIor ior_;
  std::optional<Spectrum> color_;
  Ggx ggx_;
  bool delta_;
};

// --------------------------------------------------------------------------
// Coated diffuse ("plastic")

struct PlasticParams {
  Spectrum albedo = Spectrum::Constant(0.5f);  ///< of the diffuse base, each channel in [0, 1]
  float ior = 1.5f;                            ///< of the coating relative to outside, > 0
  float roughness = 0.0f;                      ///< of the coating, in [0, 1]; 0 is a smooth (delta) coat
  bool two_sided = true;                       ///< see Material::two_sided()
};

/// A dielectric coat over a Lambertian base with albedo rho.
///
/// Specular lobe: the coat's reflection, a delta with weight F(cos_o) when
/// roughness is 0, else GGX (alpha = roughness^2, as Conductor) with the
/// dielectric Fresnel. Its directional albedo is E(mu): F(mu) for the smooth
/// coat, a table integrated at construction for the rough one.
///
/// Diffuse lobe: light crosses the coat, bounces off the base any number of
/// times with internal reflections at the coat (reflectance Fdr_int, the
/// cosine-weighted average of F from inside, including total internal
/// reflection; Weidlich and Wilkie 2007 and the smooth plastic of Mitsuba),
/// and leaves with angular profile (1 - E(mu_o)) (Kelemen and Szirmay-Kalos
/// 2001, "A Microfacet Based Coupled Specular-Matte BRDF Model"):
///   f_d = (1 - E(mu_i)) (1 - E(mu_o)) / (pi (1 - E_avg))
///         * rho (1 - Fdr_int) / (1 - rho Fdr_int),
/// with E_avg = 2 int E(mu) mu dmu. For the smooth coat (1 - Fdr_int) /
/// (1 - E_avg) = 1 / eta^2 (since 1 - Fdr_int = (1 - Fdr_ext) / eta^2), the
/// radiance compression at the exit. The BRDF is reciprocal and its
/// directional albedo is E(mu_i) + (1 - E(mu_i)) rho (1 - Fdr_int) /
/// (1 - rho Fdr_int): exactly 1 for rho = 1, below 1 otherwise.
///
/// Lobe choice: the specular lobe with probability E(mu_o) / (E(mu_o) +
/// (1 - E(mu_o)) mean(rho (1 - Fdr_int) / (1 - rho Fdr_int))), the ratio of
/// the two lobes' albedos.
class Plastic final : public Material {
 public:
  explicit Plastic(const PlasticParams& params);
  Spectrum eval(const Vec3f& wo, const Vec3f& wi) const override;
  float pdf(const Vec3f& wo, const Vec3f& wi) const override;
  std::optional<BsdfSample> sample(const Vec3f& wo, float u_lobe, const Vec2f& u) const override;
  Spectrum albedo() const override { return albedo_; }
  std::string type() const override { return "plastic"; }

  /// Directional albedo E(mu) of the coat's specular reflection.
  float specular_albedo(float cos_o) const;
  /// Probability that sample() picks the specular lobe for this wo.
  float specular_probability(float cos_o) const;
  bool smooth() const { return smooth_; }

 private:
  Spectrum diffuse_eval(float cos_o, float cos_i) const;
  float specular_pdf(const Vec3f& wo, const Vec3f& wi) const;
  Spectrum specular_eval(const Vec3f& wo, const Vec3f& wi) const;

  Spectrum albedo_;
  float eta_;
  bool smooth_;
  Ggx ggx_;
  float fdr_int_ = 0.0f;
  float e_avg_ = 0.0f;
  Spectrum diffuse_scale_;       ///< rho (1 - Fdr_int) / ((1 - rho Fdr_int) pi (1 - E_avg))
  float diffuse_albedo_mean_;    ///< mean of rho (1 - Fdr_int) / (1 - rho Fdr_int)
  std::vector<float> e_table_;   ///< E(mu) at mu = (j + 0.5) / size, rough coat only
};

}  // namespace pbls::render
