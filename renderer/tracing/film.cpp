#include "render/tracing/film.h"

#include "pbls/base/error.h"

#include <algorithm>
#include <cmath>

namespace pbls::render {

namespace {

// Inverse error function, single precision: Giles 2012, "Approximating the
// erfinv function" (GPU Computing Gems Jade, ch. 10), the two-branch
// polynomial fit in w = -log(1 - x^2), relative error below 4e-7.
float erfinv(float x) {
  float w = -std::log((1.0f - x) * (1.0f + x));
  float p;
  if (w < 5.0f) {
    w -= 2.5f;
    p = 2.81022636e-08f;
    p = 3.43273939e-07f + p * w;
    p = -3.5233877e-06f + p * w;
    p = -4.39150654e-06f + p * w;
    p = 0.00021858087f + p * w;
    p = -0.00125372503f + p * w;
    p = -0.00417768164f + p * w;
    p = 0.246640727f + p * w;
    p = 1.50140941f + p * w;
  } else {
    w = std::sqrt(w) - 3.0f;
    p = -0.000200214257f;
    p = 0.000100950558f + p * w;
    p = 0.00134934322f + p * w;
    p = -0.00367342844f + p * w;
    p = 0.00573950773f + p * w;
    p = -0.0076224613f + p * w;
    p = 0.00943887047f + p * w;
    p = 1.00167406f + p * w;
    p = 2.83297682f + p * w;
  }
  return p * x;
}

}  // namespace

Filter::Filter(const FilterParams& params) : p_(params) {
  if (!(p_.radius > 0.0f) || !std::isfinite(p_.radius)) throw Error("filter: radius must be positive");
  if (p_.type == FilterType::Gaussian) {
    if (!(p_.sigma > 0.0f) || !std::isfinite(p_.sigma)) throw Error("filter: sigma must be positive");
    erf_r_ = std::erf(p_.radius / (p_.sigma * std::sqrt(2.0f)));
  }
}

float Filter::sample_1d(float u) const {
  switch (p_.type) {
    case FilterType::Box:
      return (2.0f * u - 1.0f) * p_.radius;
    case FilterType::Tent:
      // Inverse CDF of the triangle (1 - |x| / r) / r on [-r, r].
      return u < 0.5f ? p_.radius * (std::sqrt(2.0f * u) - 1.0f) : p_.radius * (1.0f - std::sqrt(2.0f - 2.0f * u));
    case FilterType::Gaussian: {
      // Truncated to [-r, r]: x = sigma sqrt 2 erfinv(erf(r / (sigma sqrt 2)) (2u - 1)).
      const float x = p_.sigma * std::sqrt(2.0f) * erfinv(erf_r_ * (2.0f * u - 1.0f));
      return std::clamp(x, -p_.radius, p_.radius);
    }
  }
  return 0.0f;
}

Vec2f Filter::sample(const Vec2f& u) const { return Vec2f(sample_1d(u.x()), sample_1d(u.y())); }

}  // namespace pbls::render
