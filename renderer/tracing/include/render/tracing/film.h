/// @file film.h
/// @brief Pixel reconstruction filters, used by filter importance sampling.
///
/// Each camera sample's position in its pixel is drawn from the filter's
/// own density and the sample counts with weight 1 in that pixel alone
/// (Ernst et al. 2006, "Filter Importance Sampling"). Pixels stay
/// independent: a pixel's value is the plain mean of its samples, the
/// variance of that mean is estimated from the same samples, and the image
/// depends only on (pixel, sample index, seed), not on how pixels are
/// scheduled. The filter is separable; its footprint is a square of half
/// width `radius` pixels around the pixel centre.
#pragma once

#include "render/shading/math.h"

#include <string>

namespace pbls::render {

enum class FilterType { Box, Tent, Gaussian };

struct FilterParams {
  FilterType type = FilterType::Gaussian;
  /// Half width in pixels. Box: 0.5 is the pixel itself. Tent: 1.
  /// Gaussian: 1.5, which is 3 sigma at the default sigma.
  float radius = 1.5f;
  float sigma = 0.5f;  ///< Gaussian standard deviation in pixels
};

class Filter {
 public:
  /// Throws pbls::Error for a non-positive radius or sigma.
  explicit Filter(const FilterParams& params = {});
  /// Offset from the pixel centre, in pixels, distributed with the filter's
  /// normalised density; u in [0, 1)^2.
  Vec2f sample(const Vec2f& u) const;
  const FilterParams& params() const { return p_; }

 private:
  float sample_1d(float u) const;
  FilterParams p_;
  float erf_r_ = 0.0f;  // Gaussian: erf(radius / (sigma sqrt 2))
};

}  // namespace pbls::render
