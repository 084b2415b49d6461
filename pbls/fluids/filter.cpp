// The post-solve filter and the fig. 7.1 experiment (filter.h).
#include "pbls/fluids/filter.h"

#include "pbls/base/error.h"
#include "pbls/base/rng.h"

#include <algorithm>
#include <cmath>

namespace pbls {

std::vector<double> wendland_filter(const SparseRowMatrix& w, const std::vector<double>& v) {
  if (size_t(w.cols()) != v.size() || w.rows() != w.cols())
    throw Error("filter: " + std::to_string(v.size()) + " values for a " + std::to_string(w.rows()) + " x " +
                std::to_string(w.cols()) + " smoothing matrix");
  for (size_t i = 0; i < v.size(); ++i)
    if (!std::isfinite(v[i])) throw Error("filter: value at point " + std::to_string(i) + " is not finite");
  std::vector<double> out(v.size(), 0.0);
  for (Eigen::Index r = 0; r < w.rows(); ++r)
    for (SparseRowMatrix::InnerIterator it(w, r); it; ++it) out[size_t(r)] += it.value() * v[size_t(it.col())];
  return out;
}

double discontinuous_poisson_exact(double x) { return x < 1.0 ? x * x + x : -x * x + 5.0 * x - 2.0; }

DiscontinuousPoissonResult solve_discontinuous_poisson_1d(const DiscontinuousPoissonParams& p,
                                                          const SolverParams& solver) {
  if (p.points < 4 || p.outside_points < 1 || p.neighbors < 2 || !(p.radius_factor > 1.0) ||
      p.neighbors + 1 > p.points + 2 * p.outside_points)
    throw Error("fig. 7.1 experiment: needs >= 4 points, >= 1 outside point per end, >= 2 neighbours and a radius "
                "factor > 1");
  constexpr double lo = 0.0, hi = 2.0;
  const double s = (hi - lo) / p.points;
  Rng rng(p.seed, 0x71u);
  std::vector<double> xs;
  for (int i = 0; i < p.points; ++i) xs.push_back(lo + (hi - lo) * rng.uniform_double());
  for (int k = 1; k <= p.outside_points; ++k) {
    xs.push_back(lo - k * s);
    xs.push_back(hi + k * s);
  }
  std::sort(xs.begin(), xs.end());
  const size_t n = xs.size();

  DiscontinuousPoissonResult r;
  PoissonProblem<1> pr;
  for (double x : xs) {
    const bool out = x < lo || x > hi;
    pr.points.push_back(VecD<1>(x));
    pr.boundary.push_back(out);
    pr.boundary_value.push_back(out ? discontinuous_poisson_exact(x) : 0.0);
    pr.rhs.push_back(x < 1.0 ? 2.0 : -2.0);  // eq. 7.18
    r.x.push_back(x);
    r.exact.push_back(discontinuous_poisson_exact(x));
    r.outside.push_back(out);
  }
  // Distance from each point to its k-th nearest other point (sorted 1D:
  // the k nearest lie among the k on either side).
  const size_t k = size_t(p.neighbors);
  std::vector<double> dk(n);
  for (size_t j = 0; j < n; ++j) {
    std::vector<double> d;
    for (size_t i = j >= k ? j - k : 0; i <= std::min(n - 1, j + k); ++i)
      if (i != j) d.push_back(std::abs(xs[i] - xs[j]));
    std::nth_element(d.begin(), d.begin() + std::ptrdiff_t(k - 1), d.end());
    dk[j] = d[k - 1];
  }
  double global = 0.0;
  for (size_t j = 0; j < n; ++j)
    if (!r.outside[j]) global = std::max(global, dk[j]);
  r.radius.assign(n, 0.0);
  pr.mls.point_radius.assign(n, p.radius_factor * global);
  for (size_t j = 0; j < n; ++j) {
    if (p.rule == DiscontinuousPoissonParams::RadiusRule::PerPoint) pr.mls.point_radius[j] = p.radius_factor * dk[j];
    if (!r.outside[j]) r.radius[j] = pr.mls.point_radius[j];
  }
  pr.mls.radius = p.radius_factor * global;  // the neighbour grid's cell
  pr.mls.min_neighbors = p.neighbors + 1;
  size_t fitted = 0;
  for (size_t j = 0; j < n; ++j)
    if (!r.outside[j]) {
      r.mean_radius += r.radius[j];
      ++fitted;
    }
  r.mean_radius /= double(fitted);
  r.near_band = p.near_band_over_radius * r.mean_radius;
  // Grounding: a fitted point whose row references only points whose rows
  // never lead, row by row, to an outside (Dirichlet) point belongs to a
  // closed set of rows with constants in their null space: L is singular.
  // Search from the outside points backwards along "j's row references i".
  {
    std::vector<std::vector<size_t>> referenced_by(n);
    for (size_t j = 0; j < n; ++j) {
      if (r.outside[j]) continue;
      for (size_t i = 0; i < n; ++i)
        if (std::abs(xs[i] - xs[j]) < r.radius[j]) referenced_by[i].push_back(j);
    }
    std::vector<bool> grounded(n, false);
    std::vector<size_t> stack;
    for (size_t i = 0; i < n; ++i)
      if (r.outside[i]) {
        grounded[i] = true;
        stack.push_back(i);
      }
    while (!stack.empty()) {
      const size_t i = stack.back();
      stack.pop_back();
      for (size_t j : referenced_by[i])
        if (!grounded[j]) {
          grounded[j] = true;
          stack.push_back(j);
        }
    }
    r.disconnected = std::find(grounded.begin(), grounded.end(), false) != grounded.end();
    if (r.disconnected) return r;
  }
  r.raw = solve_poisson<1>(pr, solver);
  // The same operators again for the filter rows (solve_poisson keeps
  // only the Laplacian); the outside points keep their values.
  std::vector<bool> fit(n);
  for (size_t i = 0; i < n; ++i) fit[i] = !pr.boundary[i];
  const MlsOperators<1> ops = build_mls_operators<1>(pr.points, pr.mls, fit);
  r.filtered = wendland_filter(ops.smoothing, r.raw);

  std::vector<double> raw_near_err, filt_near_err;
  for (size_t i = 0; i < xs.size(); ++i) {
    if (r.outside[i]) continue;
    const double er = std::abs(r.raw[i] - r.exact[i]), ef = std::abs(r.filtered[i] - r.exact[i]);
    if (std::abs(xs[i] - 1.0) < r.near_band) {
      ++r.near_count;
      r.raw_near_max = std::max(r.raw_near_max, er);
      r.filtered_near_max = std::max(r.filtered_near_max, ef);
      r.raw_near_rms += er * er;
      r.filtered_near_rms += ef * ef;
      raw_near_err.push_back(r.raw[i] - r.exact[i]);
      filt_near_err.push_back(r.filtered[i] - r.exact[i]);
    } else {
      ++r.far_count;
      r.raw_far_max = std::max(r.raw_far_max, er);
      r.filtered_far_max = std::max(r.filtered_far_max, ef);
      r.raw_far_rms += er * er;
      r.filtered_far_rms += ef * ef;
    }
  }
  auto finish = [](double& sum, size_t n) { sum = n > 0 ? std::sqrt(sum / double(n)) : 0.0; };
  finish(r.raw_near_rms, r.near_count);
  finish(r.filtered_near_rms, r.near_count);
  finish(r.raw_far_rms, r.far_count);
  finish(r.filtered_far_rms, r.far_count);
  auto roughness = [](const std::vector<double>& e) {
    double s2 = 0.0;
    size_t m = 0;
    for (size_t i = 1; i + 1 < e.size(); ++i, ++m) {
      const double d = e[i - 1] - 2.0 * e[i] + e[i + 1];
      s2 += d * d;
    }
    return m > 0 ? std::sqrt(s2 / double(m)) : 0.0;
  };
  r.raw_near_roughness = roughness(raw_near_err);
  r.filtered_near_roughness = roughness(filt_near_err);
  return r;
}

}  // namespace pbls
