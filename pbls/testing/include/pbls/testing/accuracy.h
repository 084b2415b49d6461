/// @file accuracy.h
/// @brief Error of a level set against an analytic shape, and convergence
/// studies over several spacings. Used by the tests (asserted) and by
/// `pbls bench core` (printed).
#pragma once

#include "pbls/core/level_set.h"
#include "pbls/core/sampling.h"
#include "pbls/core/shapes.h"

#include <vector>

namespace pbls {

struct ErrorStats {
  double max = 0.0;
  double rms = 0.0;
};

struct AccuracyReport {
  size_t probes = 0;
  ErrorStats value;      ///< |phi - sdf|
  ErrorStats gradient;   ///< |grad phi - grad sdf|
  ErrorStats curvature;  ///< |kappa - kappa_exact|
};

/// Dolbow errors at `probes` random points with |sdf| < near (rejection
/// sampling in the shape's bounds grown by `near`; the stream is keyed by seed).
template <int D>
AccuracyReport measure_accuracy(const LevelSet<D>& ls, const Shape<D>& shape, size_t probes, float near,
                                uint64_t seed = 7);

struct ConvergenceLevel {
  double spacing = 0.0;
  size_t points = 0;
  AccuracyReport accuracy;
};

struct ConvergenceStudy {
  std::vector<ConvergenceLevel> levels;
  /// Observed orders: least-squares slopes of log(max error) against log(h).
  double value_order = 0.0, gradient_order = 0.0, curvature_order = 0.0;
};

struct ConvergenceParams {
  std::vector<double> spacings{0.1, 0.05, 0.025};
  double radius_factor = 2.0;  ///< kernel radius R = radius_factor * h
  double band_factor = 3.0;    ///< sampled band half-width = band_factor * R
  double near_factor = 1.0;    ///< probes lie within near_factor * h of the surface
  float jitter = 0.5f;
  size_t probes = 4000;
  uint64_t seed = 1;
};

/// Samples the shape at each spacing, builds the level set, and measures it.
template <int D>
ConvergenceStudy convergence_study(const Shape<D>& shape, const ConvergenceParams& params);

/// Least-squares slope of log(y) against log(x).
double observed_order(const std::vector<double>& x, const std::vector<double>& y);

extern template AccuracyReport measure_accuracy(const LevelSet<2>&, const Shape<2>&, size_t, float, uint64_t);
extern template AccuracyReport measure_accuracy(const LevelSet<3>&, const Shape<3>&, size_t, float, uint64_t);
extern template ConvergenceStudy convergence_study(const Shape<2>&, const ConvergenceParams&);
extern template ConvergenceStudy convergence_study(const Shape<3>&, const ConvergenceParams&);

}  // namespace pbls
