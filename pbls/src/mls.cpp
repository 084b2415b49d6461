#include "pbls/mls.h"

#include "pbls/kernel.h"

#include <algorithm>
#include <cmath>

namespace pbls {

const char* to_string(FitKind k) {
  switch (k) {
    case FitKind::Quadratic: return "quadratic";
    case FitKind::Widened: return "widened";
    case FitKind::Linear: return "linear";
    case FitKind::Degenerate: return "degenerate";
  }
  return "?";
}

template <int D>
Fitter<D>::Fitter(const PointCloud<D>& cloud, const NeighborGrid<D>& grid, const FitParams& params)
    : cloud_(cloud), grid_(grid), params_(params) {
  min_neighbors_ = params.min_neighbors > 0 ? params.min_neighbors : default_min_neighbors(D);
  for (auto& u : u_) u.reserve(128);
  s_.reserve(128);
  w_.reserve(128);
}

template <int D>
int Fitter<D>::gather(const Vec<D>& x, float r, const float* values) {
  for (auto& u : u_) u.clear();
  s_.clear();
  w_.clear();
  const float r2 = r * r;
  const double inv_r = 1.0 / double(r);
  grid_.for_each_range(x, r, [&](uint32_t b, uint32_t e) {
    for (uint32_t i = b; i < e; ++i) {
      const float d2 = dist2_to(cloud_, i, x);
      if (d2 >= r2) continue;
      for (int k = 0; k < D; ++k) u_[k].push_back((double(cloud_.pos[k][i]) - double(x[k])) * inv_r);
      s_.push_back(values[i]);
      w_.push_back(wendland_q(std::sqrt(double(d2)) * inv_r));
    }
  });
  return int(s_.size());
}

namespace {

// Scaled monomial basis in the Quadratic layout: 1, u_k, u_k^2, u_a u_b.
template <int D>
inline void basis(const double* u, double* p) {
  p[0] = 1.0;
  for (int k = 0; k < D; ++k) p[1 + k] = u[k];
  for (int k = 0; k < D; ++k) p[1 + D + k] = u[k] * u[k];
  for (int m = 0; m < sym_size(D) - D; ++m)
    p[1 + 2 * D + m] = u[Quadratic<D>::off_a(m)] * u[Quadratic<D>::off_b(m)];
}

}  // namespace

// Cholesky factorisation of the leading nterms x nterms block of M_ with a
// pivot test, then the solve. Terms are taken in order; a term whose pivot
// d_k = M_kk - sum_m L_km^2 is below pivot_tolerance * M_kk (or whose M_kk
// is numerically zero against M_00) is undetermined by the data. With
// all_or_nothing the solve fails on the first such term; otherwise the term
// is dropped (its coefficient set to 0) and the rest is solved.
template <int D>
bool Fitter<D>::solve(int nterms, bool all_or_nothing, double* beta, int* rank) const {
  constexpr int N = quadratic_size(D);
  double L[N][N];
  bool keep[N];
  const double tol = params_.pivot_tolerance;
  const double m00 = M_[0][0];
  for (int k = 0; k < nterms; ++k) {
    keep[k] = false;
    double d = M_[k][k];
    for (int m = 0; m < k; ++m)
      if (keep[m]) d -= L[k][m] * L[k][m];
    const bool ok = M_[k][k] > 1e-8 * m00 && d > tol * M_[k][k];
    if (!ok) {
      if (all_or_nothing) return false;
      for (int i = k; i < nterms; ++i) L[i][k] = 0.0;
      continue;
    }
    keep[k] = true;
    const double lkk = std::sqrt(d);
    L[k][k] = lkk;
    for (int i = k + 1; i < nterms; ++i) {
      double v = M_[i][k];
      for (int m = 0; m < k; ++m)
        if (keep[m]) v -= L[i][m] * L[k][m];
      L[i][k] = v / lkk;
    }
  }
  // Forward substitution L y = b, then back substitution L^T beta = y.
  double y[N];
  for (int i = 0; i < nterms; ++i) {
    if (!keep[i]) {
      y[i] = 0.0;
      continue;
    }
    double v = b_[i];
    for (int m = 0; m < i; ++m)
      if (keep[m]) v -= L[i][m] * y[m];
    y[i] = v / L[i][i];
  }
  int rk = 0;
  for (int i = nterms - 1; i >= 0; --i) {
    if (!keep[i]) {
      beta[i] = 0.0;
      continue;
    }
    ++rk;
    double v = y[i];
    for (int m = i + 1; m < nterms; ++m)
      if (keep[m]) v -= L[m][i] * beta[m];
    beta[i] = v / L[i][i];
  }
  for (int i = nterms; i < N; ++i) beta[i] = 0.0;
  *rank = rk;
  return true;
}

template <int D>
FitResult<D> Fitter<D>::fit_at(const Vec<D>& x, float r0, const float* values) {
  constexpr int N = quadratic_size(D);
  const float rmax = r0 * params_.max_radius_factor;
  float r = r0;
  int n = gather(x, r, values);
  if (n < min_neighbors_ && rmax > r0) {
    grid_.knn(cloud_, x, min_neighbors_, knn_idx_, knn_d2_);
    if (!knn_d2_.empty()) {
      // 1.1: the k-th neighbour must fall strictly inside the support.
      const float rk = 1.1f * std::sqrt(knn_d2_.back());
      if (rk > r) {
        r = std::min(rk, rmax);
        n = gather(x, r, values);
      }
    }
  }

  FitResult<D> res;
  double beta[N];
  int rank = 0;
  bool quadratic = false;
  for (;;) {
    // Normal equations M beta = b with M = sum w p p^T, b = sum w s p.
    for (int a = 0; a < N; ++a) {
      b_[a] = 0.0;
      for (int c = 0; c < N; ++c) M_[a][c] = 0.0;
    }
    double p[N], u[D];
    for (int i = 0; i < n; ++i) {
      for (int k = 0; k < D; ++k) u[k] = u_[k][i];
      basis<D>(u, p);
      const double w = w_[i];
      const double ws = w * s_[i];
      for (int a = 0; a < N; ++a) {
        const double wp = w * p[a];
        b_[a] += ws * p[a];
        for (int c = a; c < N; ++c) M_[a][c] += wp * p[c];
      }
    }
    for (int a = 0; a < N; ++a)
      for (int c = 0; c < a; ++c) M_[a][c] = M_[c][a];

    if (n >= N && solve(N, true, beta, &rank)) {
      quadratic = true;
      break;
    }
    if (r >= rmax) break;
    r = std::min(r * params_.growth, rmax);
    n = gather(x, r, values);
  }

  if (!quadratic) {
    // Linear fallback on the moments already assembled at the cap radius;
    // the leading (1 + D) block of M is the linear system.
    solve(linear_size(D), false, beta, &rank);
    res.kind = rank == linear_size(D) ? FitKind::Linear : FitKind::Degenerate;
  } else {
    res.kind = r > r0 ? FitKind::Widened : FitKind::Quadratic;
  }
  res.radius = r;
  res.neighbors = n;

  // Back to world units: S(d) = sum beta_k p_k(d / r).
  const double ir = 1.0 / double(r), ir2 = ir * ir;
  res.q.c[0] = float(beta[0]);
  for (int k = 0; k < D; ++k) res.q.c[1 + k] = float(beta[1 + k] * ir);
  for (int k = 0; k < D; ++k) res.q.c[1 + D + k] = float(2.0 * beta[1 + D + k] * ir2);
  for (int m = 0; m < sym_size(D) - D; ++m) res.q.c[1 + 2 * D + m] = float(beta[1 + 2 * D + m] * ir2);
  return res;
}

template class Fitter<1>;
template class Fitter<2>;
template class Fitter<3>;

}  // namespace pbls
