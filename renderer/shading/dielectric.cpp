#include "render/shading/fresnel.h"
#include "render/shading/materials.h"
#include "validate.h"

namespace pbls::render {

Dielectric::Dielectric(const DielectricParams& params) : ior_(params.ior), transmittance_(params.transmittance) {
  detail::check_positive("dielectric", "ior", params.ior);
  detail::check_unit_spectrum("dielectric", "transmittance", params.transmittance);
}

std::optional<BsdfSample> Dielectric::sample(const Vec3f& wo, float u_lobe, const Vec2f&) const {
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

}  // namespace pbls::render
