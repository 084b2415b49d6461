/// @file distribution.h
/// @brief Piecewise-constant densities on [0,1) and [0,1)^2, sampled by
/// inverting their cumulative distribution (for environment maps).
#pragma once

#include "render/shading/math.h"

#include <cstddef>
#include <vector>

namespace pbls::render {

/// The density proportional to n non-negative values on n equal cells of
/// [0, 1): p(x) = f[floor(x n)] / integral, integral = sum(f) / n. A function
/// that is zero everywhere is kept (integral() == 0) and sampled uniformly,
/// so the caller can tell "nothing to sample" from the integral.
class Distribution1D {
 public:
  /// Throws pbls::Error for an empty list or a negative or non-finite value.
  explicit Distribution1D(std::vector<float> f);

  struct Sample {
    float x = 0.0f;   ///< in [0, 1)
    float pdf = 0.0f; ///< density at x
    int index = 0;    ///< the cell x lies in
  };
  /// Inverts the piecewise-linear CDF: u in [0, 1) to x with density p(x).
  Sample sample(float u) const;
  /// Density at x (the cell's value over the integral); 0 outside [0, 1).
  float pdf(float x) const;
  /// The probability of cell i: f[i] / sum(f).
  float cell_probability(int i) const;
  float integral() const { return integral_; }
  int size() const { return static_cast<int>(f_.size()); }
  int cell(float x) const;

 private:
  std::vector<float> f_;
  std::vector<double> cdf_;  ///< size n + 1, cdf_[0] = 0, cdf_[n] = 1
  float integral_ = 0.0f;
};

/// p(u, v) = f(u, v) / integral on a width x height grid over [0, 1)^2: the
/// marginal density of the row v, then the conditional density of u in the
/// row (rows are v, columns u; f is row-major, f[v * width + u]).
class Distribution2D {
 public:
  Distribution2D(const std::vector<float>& f, int width, int height);

  struct Sample {
    Vec2f uv = Vec2f::Zero();
    float pdf = 0.0f;
    Vec2i cell = Vec2i::Zero();
  };
  /// u.x() picks the column within the row that u.y() picks.
  Sample sample(const Vec2f& u) const;
  float pdf(const Vec2f& uv) const;
  float integral() const { return marginal_.integral(); }

 private:
  std::vector<Distribution1D> conditional_;
  Distribution1D marginal_;
};

}  // namespace pbls::render
