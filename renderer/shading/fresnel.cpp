#include "render/shading/fresnel.h"

#include <complex>

namespace pbls::render {

Spectrum fresnel_conductor(float cos_i, const Spectrum& eta, const Spectrum& k) {
  using C = std::complex<float>;
  cos_i = std::clamp(cos_i, 0.0f, 1.0f);
  const float sin2_i = 1.0f - cos_i * cos_i;
  Spectrum result;
  for (int c = 0; c < 3; ++c) {
    const C n(eta[c], k[c]);
    // Snell with a complex index: cos_t = sqrt(1 - sin_i^2 / n^2), the
    // principal root (non-negative real part: the wave decays inwards).
    const C cos_t = std::sqrt(C(1.0f) - sin2_i / (n * n));
    const C rs = (C(cos_i) - n * cos_t) / (C(cos_i) + n * cos_t);
    const C rp = (n * cos_i - cos_t) / (n * cos_i + cos_t);
    result[c] = std::clamp(0.5f * (std::norm(rs) + std::norm(rp)), 0.0f, 1.0f);
  }
  return result;
}

float fresnel_diffuse_reflectance(float eta) {
  // Simpson's rule on 2 F(mu) mu over [0, 1]. F is smooth except for the
  // square-root kink at the critical angle when eta < 1; 4096 intervals put
  // the error below 1e-6 either way, far below float resolution of its uses.
  constexpr int kIntervals = 4096;
  const double h = 1.0 / kIntervals;
  double sum = 0.0;
  for (int i = 0; i <= kIntervals; ++i) {
    const double mu = i * h;
    const double f = 2.0 * fresnel_dielectric(static_cast<float>(mu), eta).reflectance * mu;
    const double w = (i == 0 || i == kIntervals) ? 1.0 : (i % 2 == 1 ? 4.0 : 2.0);
    sum += w * f;
  }
  return static_cast<float>(sum * h / 3.0);
}

}  // namespace pbls::render
