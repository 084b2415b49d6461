// Pearson chi-square goodness-of-fit test of a sampling routine against its
// claimed density, in the manner of Mitsuba's test suite: sampled points are
// histogrammed on a 2D parameter grid, the expected count of every cell is
// the sample count times the density integrated over that cell by nested
// adaptive Simpson quadrature, cells expecting fewer than 5 samples are
// pooled, and the statistic's p-value is the regularised upper incomplete
// gamma function Q(dof / 2, chi2 / 2).
//
// Besides the grid there are discrete outcomes (delta lobes, with given
// probabilities) and one "miss" outcome: no sample, or a point outside the
// grid, expected with the probability left over by the grid and the
// discrete outcomes.
#pragma once

#include "pbls/base/rng.h"
#include "render/shading/math.h"

#include <cmath>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace pbls::render::test {

/// Number of chi-square test cases in the suite, for the Sidak correction:
/// each is tested at 1 - (1 - 0.01)^(1 / kChi2Cases). Update it when adding
/// cases (ctest runs every TEST_CASE in its own process, so the count
/// cannot be taken at run time).
constexpr int kChi2Cases = 57;
double chi2_significance();

/// A seed from a test case's description (64-bit FNV-1a), so that a case
/// draws the same numbers whether it runs alone or with the whole suite, and
/// different cases draw independent streams.
inline uint64_t seed_from(const std::string& text) {
  uint64_t h = 0xcbf29ce484222325ull;
  for (const char c : text) h = (h ^ static_cast<unsigned char>(c)) * 0x100000001b3ull;
  return h;
}

/// The unit vector at polar angle theta from +z and azimuth phi.
inline Vec3f spherical(double theta, double phi) {
  return Vec3f(static_cast<float>(std::sin(theta) * std::cos(phi)),
               static_cast<float>(std::sin(theta) * std::sin(phi)), static_cast<float>(std::cos(theta)));
}

struct Draw {
  enum Kind { kMiss, kPoint, kDiscrete } kind = kMiss;
  double x = 0.0, y = 0.0;
  int label = 0;
  static Draw miss() { return {}; }
  static Draw point(double x, double y) { return {kPoint, x, y, 0}; }
  static Draw discrete(int label) { return {kDiscrete, 0.0, 0.0, label}; }
};

struct Chi2Setup {
  double x0 = 0.0, x1 = 1.0, y0 = 0.0, y1 = 1.0;
  int nx = 10, ny = 10;
  /// Density of the grid's points with respect to dx dy.
  std::function<double(double, double)> density;
  std::vector<double> discrete_probabilities;
  int samples = 200000;
  uint64_t seed = 1;
  /// 0: each cell's expectation by adaptive Simpson to 1e-9. n > 0: by the
  /// midpoint rule on n x n points per cell, for densities whose float
  /// rounding keeps the adaptive rule from ever meeting 1e-9 (it then
  /// subdivides to its depth limit everywhere, for minutes per case).
  int cell_points = 0;
};

struct Chi2Result {
  double chi2 = 0.0;
  int dof = 0;
  double p_value = 0.0;
  /// A sample fell in a cell (or discrete outcome) whose expectation is 0.
  bool support_violation = false;
  double integral = 0.0;  ///< of the density over the grid
  std::string summary;
};

Chi2Result chi2_test(const Chi2Setup& setup, const std::function<Draw(Rng&)>& draw);

/// A grid on the sphere in (theta, phi) in [0, pi] x [0, 2 pi) about +z,
/// with density pdf(omega) sin(theta); sphere_draw() files a direction.
Chi2Setup sphere_setup(std::function<double(const Vec3f&)> pdf_dir, int n_theta = 20, int n_phi = 40);
Draw sphere_draw(const Vec3f& w);

/// Directions on the sphere as (theta, phi) in [0, pi] x [0, 2 pi) about the
/// frame's n; the density is pdf(omega) sin(theta).
Chi2Result chi2_sphere(const std::function<std::optional<Vec3f>(Rng&)>& sample_dir,
                       const std::function<double(const Vec3f&)>& pdf_dir, const Frame& frame = Frame(),
                       int n_theta = 20, int n_phi = 40, int samples = 200000, uint64_t seed = 1);

/// Regularised upper incomplete gamma function Q(a, x) = Gamma(a, x) / Gamma(a).
double gamma_q(double a, double x);

/// Nested adaptive Simpson integral of f over [x0, x1] x [y0, y1].
double integrate_2d(const std::function<double(double, double)>& f, double x0, double x1, double y0, double y1,
                    double tolerance);

}  // namespace pbls::render::test
