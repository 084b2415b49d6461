#include "render/shading/distribution.h"

#include "pbls/base/error.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace pbls::render {

namespace {

std::vector<float> row_integrals(const std::vector<float>& f, int width, int height) {
  if (width < 1 || height < 1 || f.size() != static_cast<size_t>(width) * static_cast<size_t>(height)) {
    throw Error("Distribution2D: " + std::to_string(f.size()) + " values do not fill a " +
                std::to_string(width) + " x " + std::to_string(height) + " grid");
  }
  std::vector<float> rows(static_cast<size_t>(height));
  for (int v = 0; v < height; ++v) {
    double sum = 0.0;
    for (int u = 0; u < width; ++u) sum += f[static_cast<size_t>(v) * width + u];
    rows[v] = static_cast<float>(sum / width);
  }
  return rows;
}

}  // namespace

Distribution1D::Distribution1D(std::vector<float> f) : f_(std::move(f)) {
  if (f_.empty()) throw Error("Distribution1D: no values");
  const size_t n = f_.size();
  cdf_.assign(n + 1, 0.0);
  for (size_t i = 0; i < n; ++i) {
    if (!(f_[i] >= 0.0f) || !std::isfinite(f_[i])) {
      throw Error("Distribution1D: value " + std::to_string(i) + " is negative or not finite (" +
                  std::to_string(f_[i]) + ")");
    }
    cdf_[i + 1] = cdf_[i] + static_cast<double>(f_[i]);
  }
  const double total = cdf_[n];
  integral_ = static_cast<float>(total / static_cast<double>(n));
  for (size_t i = 1; i <= n; ++i) {
    cdf_[i] = total > 0.0 ? cdf_[i] / total : static_cast<double>(i) / static_cast<double>(n);
  }
  cdf_[n] = 1.0;
}

int Distribution1D::cell(float x) const {
  const int n = size();
  return std::clamp(static_cast<int>(x * static_cast<float>(n)), 0, n - 1);
}

float Distribution1D::cell_probability(int i) const { return static_cast<float>(cdf_[i + 1] - cdf_[i]); }

float Distribution1D::pdf(float x) const {
  if (!(x >= 0.0f && x < 1.0f)) return 0.0f;
  // Density of cell i is P(i) n; from the CDF so that an all-zero function
  // (sampled uniformly) still reports the density it is sampled with.
  return cell_probability(cell(x)) * static_cast<float>(size());
}

Distribution1D::Sample Distribution1D::sample(float u) const {
  const int n = size();
  // The last i with cdf_[i] <= u; cells of zero probability have
  // cdf_[i] == cdf_[i + 1] and are never chosen.
  const auto it = std::upper_bound(cdf_.begin(), cdf_.end(), static_cast<double>(u));
  const int i = std::clamp(static_cast<int>(it - cdf_.begin()) - 1, 0, n - 1);
  const double width = cdf_[i + 1] - cdf_[i];
  const double du = width > 0.0 ? (static_cast<double>(u) - cdf_[i]) / width : 0.0;
  // Keep x inside cell i despite rounding, so that pdf(x) uses the same cell.
  const double lo = static_cast<double>(i) / n;
  const double hi = static_cast<double>(i + 1) / n;
  float x = static_cast<float>(lo + std::clamp(du, 0.0, 1.0) * (hi - lo));
  if (cell(x) != i) x = std::nextafter(static_cast<float>(hi), 0.0f);
  if (cell(x) != i) x = static_cast<float>(lo);
  return {x, static_cast<float>(width) * static_cast<float>(n), i};
}

Distribution2D::Distribution2D(const std::vector<float>& f, int width, int height)
    : marginal_(row_integrals(f, width, height)) {
  conditional_.reserve(static_cast<size_t>(height));
  for (int v = 0; v < height; ++v) {
    const auto first = f.begin() + static_cast<std::ptrdiff_t>(v) * width;
    conditional_.emplace_back(std::vector<float>(first, first + width));
  }
}

Distribution2D::Sample Distribution2D::sample(const Vec2f& u) const {
  const Distribution1D::Sample row = marginal_.sample(u.y());
  const Distribution1D::Sample col = conditional_[row.index].sample(u.x());
  return {Vec2f(col.x, row.x), row.pdf * col.pdf, Vec2i(col.index, row.index)};
}

float Distribution2D::pdf(const Vec2f& uv) const {
  const float pv = marginal_.pdf(uv.y());
  if (pv == 0.0f) return 0.0f;
  return pv * conditional_[marginal_.cell(uv.y())].pdf(uv.x());
}

}  // namespace pbls::render
