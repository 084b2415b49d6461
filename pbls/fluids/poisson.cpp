// MLS operators, Poisson solve and approximate projection (thesis sec. 7.7).
// The equations are in poisson.h; this file keeps the neighbour search, the
// per-point fit and the assembly of the sparse systems.
#include "pbls/fluids/poisson.h"
#include "pbls/base/format.h"
#include "pbls/base/timing.h"

#include "pbls/base/error.h"
#include "pbls/core/kernel.h"
#include "pbls/base/rng.h"

#include <Eigen/Cholesky>
#include <Eigen/IterativeLinearSolvers>
#include <Eigen/SparseLU>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <mutex>
#include <sstream>
#include <string>

namespace pbls {

namespace {


// Uniform cell list with cells at least R wide, so the points within R of a
// point lie in its own and the 3^D surrounding cells. In the periodic case
// the cells tile the box exactly and indices wrap; with only two cells on an
// axis the -1 and +1 neighbours are the same cell and are visited once.
template <int D>
class CellList {
 public:
  CellList(const std::vector<VecD<D>>& pts, const MlsOperatorParams<D>& p) : pts_(pts), p_(p) {
    if (p.periodic) {
      lo_ = p.box.lo;
      for (int k = 0; k < D; ++k) {
        dims_[k] = std::max(1, int(std::floor(p.box.length[k] / p.radius)));
        cell_[k] = p.box.length[k] / dims_[k];
      }
    } else {
      VecD<D> hi = pts[0];
      lo_ = pts[0];
      for (const auto& x : pts) {
        lo_ = lo_.cwiseMin(x);
        hi = hi.cwiseMax(x);
      }
      for (int k = 0; k < D; ++k) {
        cell_[k] = p.radius;
        const double cells = std::floor((hi[k] - lo_[k]) / p.radius) + 1.0;
        if (cells > 1e6) throw Error("MLS operators: kernel radius " + format_number(p.radius) + " is too small for the extent");
        dims_[k] = int(cells);
      }
    }
    size_t total = 1;
    for (int k = 0; k < D; ++k) total *= size_t(dims_[k]);
    if (total > (size_t(1) << 26)) throw Error("MLS operators: more than 2^26 cells; kernel radius too small");
    start_.assign(total + 1, 0);
    cell_of_.resize(pts.size());
    for (size_t i = 0; i < pts.size(); ++i) {
      cell_of_[i] = linear(index_of(pts[i]));
      ++start_[cell_of_[i] + 1];
    }
    for (size_t c = 0; c < total; ++c) start_[c + 1] += start_[c];
    order_.resize(pts.size());
    std::vector<uint32_t> fill(start_.begin(), start_.end() - 1);
    for (size_t i = 0; i < pts.size(); ++i) order_[fill[cell_of_[i]]++] = uint32_t(i);
  }

  /// Offset x_i - x_j, minimum image when periodic.
  VecD<D> offset(size_t i, size_t j) const {
    VecD<D> d = pts_[i] - pts_[j];
    if (p_.periodic)
      for (int k = 0; k < D; ++k) d[k] -= p_.box.length[k] * std::round(d[k] / p_.box.length[k]);
    return d;
  }

  /// Largest radius / cell-size ratio a query may have (see poisson.h).
  static constexpr int kMaxSpan = 16;

  /// Calls f(i, d) for every point i with |d| < r, d = x_i - x_j. The cells
  /// within ceil(r / cell) of x_j's cell hold every such point.
  template <class F>
  void neighbors(size_t j, double r, F&& f) const {
    const auto c = index_of(pts_[j]);
    // Distinct cell indices per axis among c-span .. c+span.
    std::array<std::array<int, 2 * kMaxSpan + 1>, D> axis;
    std::array<int, D> count;
    for (int k = 0; k < D; ++k) {
      count[k] = 0;
      const int span = std::clamp(int(std::ceil(r / cell_[k] - 1e-12)), 1, kMaxSpan);
      for (int o = -span; o <= span; ++o) {
        int v = c[k] + o;
        if (p_.periodic) {
          v = (v % dims_[k] + dims_[k]) % dims_[k];
        } else if (v < 0 || v >= dims_[k]) {
          continue;
        }
        bool seen = false;
        for (int m = 0; m < count[k]; ++m) seen |= axis[k][m] == v;
        if (!seen) axis[k][count[k]++] = v;
      }
    }
    const double r2 = r * r;
    std::array<int, D> it{};
    for (;;) {
      std::array<int, D> cell;
      for (int k = 0; k < D; ++k) cell[k] = axis[k][it[k]];
      const size_t l = linear(cell);
      for (uint32_t s = start_[l]; s < start_[l + 1]; ++s) {
        const uint32_t i = order_[s];
        const VecD<D> d = offset(i, j);
        if (d.squaredNorm() < r2) f(i, d);
      }
      int k = 0;
      for (; k < D; ++k) {
        if (++it[k] < count[k]) break;
        it[k] = 0;
      }
      if (k == D) break;
    }
  }

 private:
  std::array<int, D> index_of(const VecD<D>& x) const {
    std::array<int, D> c;
    for (int k = 0; k < D; ++k) {
      const double f = std::floor((x[k] - lo_[k]) / cell_[k]);
      c[k] = std::clamp(int(std::clamp(f, -1.0, double(dims_[k]))), 0, dims_[k] - 1);
    }
    return c;
  }
  size_t linear(const std::array<int, D>& c) const {
    size_t l = 0;
    for (int k = D - 1; k >= 0; --k) l = l * size_t(dims_[k]) + size_t(c[k]);
    return l;
  }

  const std::vector<VecD<D>>& pts_;
  const MlsOperatorParams<D>& p_;
  VecD<D> lo_;

 public:
  std::array<double, D> cell_{};

 private:
  std::array<int, D> dims_{};
  std::vector<uint32_t> start_, order_;
  std::vector<size_t> cell_of_;
};

// Quadratic basis in the scaled offset u: 1, u_0 .. u_{D-1}, then u_k u_l
// for k <= l (k outer). diag_index(k) is the position of u_k^2.
template <int D>
constexpr int diag_index(int k) {
  int m = 1 + D;
  for (int a = 0; a < k; ++a) m += D - a;
  return m;
}

template <int D>
void basis(const VecD<D>& u, double* phi) {
  phi[0] = 1.0;
  for (int k = 0; k < D; ++k) phi[1 + k] = u[k];
  int m = 1 + D;
  for (int k = 0; k < D; ++k)
    for (int l = k; l < D; ++l) phi[m++] = u[k] * u[l];
}

// One point's operator rows: neighbour indices, Laplacian and gradient weights.
template <int D>
struct Rows {
  std::vector<uint32_t> cols;
  std::vector<double> lap;
  std::vector<double> smooth;  // Wendland weights / their sum
  double radius = 0.0;
  bool widened = false;
  std::array<std::vector<double>, D> grad;
};

// Failure with the smallest point index wins, so the message does not
// depend on the thread schedule.
struct FirstError {
  std::mutex m;
  size_t index = size_t(-1);
  std::string message;
  void report(size_t i, std::string msg) {
    std::lock_guard<std::mutex> lock(m);
    if (i < index) {
      index = i;
      message = std::move(msg);
    }
  }
  void rethrow() const {
    if (index != size_t(-1)) throw Error(message);
  }
};

template <int D>
void check_params(const MlsOperatorParams<D>& p) {
  if (!(p.radius > 0.0) || !std::isfinite(p.radius))
    throw Error("MLS operators: kernel radius must be positive and finite, got " + format_number(p.radius));
  if (p.min_neighbors < 0) throw Error("MLS operators: min_neighbors must be >= 0");
  if (!(p.max_widening >= 1.0) || !std::isfinite(p.max_widening))
    throw Error("MLS operators: max_widening must be >= 1 and finite, got " + format_number(p.max_widening));
  if (p.periodic)
    for (int k = 0; k < D; ++k) {
      if (!(p.box.length[k] > 0.0) || !std::isfinite(p.box.length[k]) || !std::isfinite(p.box.lo[k]))
        throw Error("MLS operators: periodic box length on axis " + std::to_string(k) + " must be positive");
      // The minimum image sees each neighbour once only if R < L/2.
      if (!(p.radius < 0.5 * p.box.length[k]))
        throw Error("MLS operators: kernel radius " + format_number(p.radius) + " must be below half the period " +
                    format_number(p.box.length[k]) + " on axis " + std::to_string(k));
    }
}

}  // namespace

template <int D>
MlsOperators<D> build_mls_operators(const std::vector<VecD<D>>& points, const MlsOperatorParams<D>& params,
                                    const std::vector<bool>& fit) {
  check_params(params);
  const size_t n = points.size();
  if (n == 0) throw Error("MLS operators: no points");
  if (!fit.empty() && fit.size() != n)
    throw Error("MLS operators: fit mask has " + std::to_string(fit.size()) + " entries for " + std::to_string(n) +
                " points");
  if (!params.point_radius.empty() && params.point_radius.size() != n)
    throw Error("MLS operators: point_radius has " + std::to_string(params.point_radius.size()) + " entries for " +
                std::to_string(n) + " points");
  for (size_t i = 0; i < n; ++i) {
    if (!points[i].allFinite()) throw Error("MLS operators: point " + std::to_string(i) + " has a non-finite position");
    if (!params.point_radius.empty()) {
      const double r = params.point_radius[i];
      if (!(r > 0.0) || !std::isfinite(r))
        throw Error("MLS operators: kernel radius of point " + std::to_string(i) + " must be positive and finite, got " +
                    format_number(r));
    }
    if (params.periodic)
      for (int k = 0; k < D; ++k)
        if (points[i][k] < params.box.lo[k] || points[i][k] >= params.box.lo[k] + params.box.length[k])
          throw Error("MLS operators: point " + std::to_string(i) + " lies outside the periodic box on axis " +
                      std::to_string(k));
  }
  constexpr int Q = quadratic_size(D);
  const int min_nb = params.min_neighbors > 0 ? params.min_neighbors : 2 * Q;
  const CellList<D> cells(points, params);
  // Largest radius a query may use: the grid's span limit and, periodic,
  // half the period (a neighbour must be seen once).
  double r_cap = CellList<D>::kMaxSpan * *std::min_element(cells.cell_.begin(), cells.cell_.end());
  if (params.periodic) r_cap = std::min(r_cap, 0.5 * params.box.length.minCoeff() * (1.0 - 1e-12));

  std::vector<Rows<D>> rows(n);
  FirstError err;
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 64), [&](const tbb::blocked_range<size_t>& range) {
    std::vector<uint32_t> idx;
    std::vector<double> w;
    std::vector<VecD<D>> u;
    for (size_t j = range.begin(); j != range.end(); ++j) {
      if (!fit.empty() && !fit[j]) continue;
      const double r0 = params.point_radius.empty() ? params.radius : params.point_radius[j];
      const double r_max = std::min(r0 * params.max_widening, r_cap);
      if (r0 > r_cap) {
        err.report(j, "MLS operators: kernel radius " + format_number(r0) + " of point " + std::to_string(j) +
                          (params.periodic ? " must be below half the period"
                                           : " exceeds 16 neighbour-grid cells (raise params.radius)"));
        continue;
      }
      double R = r0;
      bool widened = false;
      Eigen::Matrix<double, Q, Q> S;
      Eigen::Matrix<double, Q, Eigen::Dynamic> T;
      Eigen::LLT<Eigen::Matrix<double, Q, Q>> llt;
      std::string failure;
      for (;;) {
        idx.clear();
        w.clear();
        u.clear();
        cells.neighbors(j, R, [&](uint32_t i, const VecD<D>& d) {
          idx.push_back(i);
          u.push_back(d / R);
          w.push_back(wendland_q(u.back().norm()));
        });
        const int m = int(idx.size());
        failure.clear();
        if (m < min_nb) {
          failure = "MLS operators: point " + std::to_string(j) + " has " + std::to_string(m) +
                    " neighbours within the kernel radius " + format_number(R) + " (centre included), needs " +
                    std::to_string(min_nb);
        } else {
          // S = sum_i w_i phi_i phi_i^T, T = [w_i phi_i] (eq. 7.14, 7.15).
          S.setZero();
          T.resize(Q, m);
          for (int i = 0; i < m; ++i) {
            Eigen::Matrix<double, Q, 1> phi;
            basis<D>(u[i], phi.data());
            S.noalias() += w[i] * phi * phi.transpose();
            T.col(i) = w[i] * phi;
          }
          llt.compute(S);
          const double rc = llt.info() == Eigen::Success ? llt.rcond() : 0.0;
          if (!(rc >= params.min_rcond))
            failure = "MLS operators: point " + std::to_string(j) + " has a singular quadratic fit (rcond " +
                      format_number(rc) + " < " + format_number(params.min_rcond) + "): neighbours coincident or collinear";
        }
        if (failure.empty()) break;
        // Widen by 1.25x (sec. 2.3) while the cap allows; a last step lands on it.
        if (R >= r_max * (1.0 - 1e-12)) break;
        R = std::min(1.25 * R, r_max);
        widened = true;
      }
      if (!failure.empty()) {
        if (widened) failure += " (after widening to " + format_number(R) + ")";
        err.report(j, failure);
        continue;
      }
      const int m = int(idx.size());
      // Rows of S^-1 T (eq. 7.16): coefficient a of the fit = row a . p.
      const Eigen::Matrix<double, Q, Eigen::Dynamic> X = llt.solve(T);
      Rows<D>& r = rows[j];
      r.cols = idx;
      r.radius = R;
      r.widened = widened;
      // Sec. 7.7.3: the filter row, w_i / sum w (the centre has w = 1 > 0).
      double wsum = 0.0;
      for (double wi : w) wsum += wi;
      r.smooth.resize(size_t(m));
      for (int i = 0; i < m; ++i) r.smooth[size_t(i)] = w[size_t(i)] / wsum;
      r.lap.assign(size_t(m), 0.0);
      for (int k = 0; k < D; ++k) {
        r.grad[k].resize(size_t(m));
        for (int i = 0; i < m; ++i) {
          // c_{u_k u_k} u_k^2 = c_{u_k u_k} d_k^2 / R^2: lap = sum 2 c / R^2.
          r.lap[size_t(i)] += 2.0 * X(diag_index<D>(k), i) / (R * R);
          r.grad[k][size_t(i)] = X(1 + k, i) / R;
        }
      }
    }
  });
  err.rethrow();

  MlsOperators<D> ops;
  using Trip = Eigen::Triplet<double>;
  std::vector<Trip> tl, ts;
  std::array<std::vector<Trip>, D> tg;
  size_t total = 0;
  for (const auto& r : rows) {
    total += r.cols.size();
    ops.max_neighbors = std::max(ops.max_neighbors, r.cols.size());
  }
  tl.reserve(total);
  ts.reserve(total + n);
  for (auto& t : tg) t.reserve(total);
  ops.radius_used.assign(n, 0.0);
  for (size_t j = 0; j < n; ++j) {
    ops.radius_used[j] = rows[j].radius;
    ops.widened_points += rows[j].widened ? 1 : 0;
    if (rows[j].cols.empty()) ts.emplace_back(int(j), int(j), 1.0);  // unfitted: the filter keeps the value
    for (size_t a = 0; a < rows[j].cols.size(); ++a) {
      const int c = int(rows[j].cols[a]);
      tl.emplace_back(int(j), c, rows[j].lap[a]);
      ts.emplace_back(int(j), c, rows[j].smooth[a]);
      for (int k = 0; k < D; ++k) tg[k].emplace_back(int(j), c, rows[j].grad[k][a]);
    }
  }
  ops.laplacian.resize(Eigen::Index(n), Eigen::Index(n));
  ops.laplacian.setFromTriplets(tl.begin(), tl.end());
  ops.smoothing.resize(Eigen::Index(n), Eigen::Index(n));
  ops.smoothing.setFromTriplets(ts.begin(), ts.end());
  for (int k = 0; k < D; ++k) {
    ops.gradient[k].resize(Eigen::Index(n), Eigen::Index(n));
    ops.gradient[k].setFromTriplets(tg[k].begin(), tg[k].end());
  }
  ops.nonzeros = size_t(ops.laplacian.nonZeros());
  return ops;
}

std::vector<double> solve_sparse(const SparseRowMatrix& a, const std::vector<double>& b, const SolverParams& solver,
                                 PoissonStats* stats) {
  if (a.rows() != a.cols() || size_t(a.rows()) != b.size()) throw Error("sparse solve: size mismatch");
  const auto t0 = Clock::now();
  const Eigen::Map<const Eigen::VectorXd> bv(b.data(), Eigen::Index(b.size()));
  Eigen::VectorXd x;
  int iterations = 0;
  if (solver.method == SolverParams::Method::SparseLU) {
    const Eigen::SparseMatrix<double> ac = a;  // SparseLU wants column-major
    Eigen::SparseLU<Eigen::SparseMatrix<double>, Eigen::COLAMDOrdering<int>> lu;
    lu.analyzePattern(ac);
    lu.factorize(ac);
    if (lu.info() != Eigen::Success) throw Error("sparse solve: LU factorisation failed: " + lu.lastErrorMessage());
    x = lu.solve(bv);
  } else if (solver.method == SolverParams::Method::BiCGSTABJacobi) {
    if (!(solver.tolerance > 0.0) || solver.max_iterations < 1) throw Error("sparse solve: bad BiCGSTAB settings");
    Eigen::BiCGSTAB<SparseRowMatrix, Eigen::DiagonalPreconditioner<double>> it;
    it.setTolerance(solver.tolerance);
    it.setMaxIterations(solver.max_iterations);
    it.compute(a);
    x = it.solve(bv);
    iterations = int(it.iterations());
    if (it.info() != Eigen::Success)
      throw Error("sparse solve: BiCGSTAB (Jacobi) did not reach tolerance " + format_number(solver.tolerance) + " in " +
                  std::to_string(iterations) + " iterations (error " + format_number(it.error()) + ")");
  } else {
    if (!(solver.tolerance > 0.0) || solver.max_iterations < 1) throw Error("sparse solve: bad BiCGSTAB settings");
    Eigen::BiCGSTAB<SparseRowMatrix, Eigen::IncompleteLUT<double>> it;
    it.setTolerance(solver.tolerance);
    it.setMaxIterations(solver.max_iterations);
    it.compute(a);
    if (it.info() != Eigen::Success) throw Error("sparse solve: incomplete LU preconditioner failed");
    x = it.solve(bv);
    iterations = int(it.iterations());
    if (it.info() != Eigen::Success)
      throw Error("sparse solve: BiCGSTAB did not reach tolerance " + format_number(solver.tolerance) + " in " +
                  std::to_string(iterations) + " iterations (error " + format_number(it.error()) + ")");
  }
  const double bn = bv.norm();
  const double res = (a * x - bv).norm() / (bn > 0.0 ? bn : 1.0);
  if (!std::isfinite(res)) throw Error("sparse solve: non-finite solution");
  if (stats) {
    stats->solve_seconds = seconds_since(t0);
    stats->iterations = iterations;
    stats->residual = res;
  }
  return std::vector<double>(x.data(), x.data() + x.size());
}

namespace {

// Bordered periodic system [L 1; 1^T 0] [u; l] = [f; n mean] (see poisson.h).
// stats->assembly_seconds is set to the time since t0 once the system is built.
std::vector<double> solve_bordered(const SparseRowMatrix& lap, const std::vector<double>& f, double mean,
                                   const SolverParams& solver, PoissonStats* stats, Clock::time_point t0) {
  const Eigen::Index n = lap.rows();
  using Trip = Eigen::Triplet<double>;
  std::vector<Trip> t;
  t.reserve(size_t(lap.nonZeros() + 2 * n));
  for (Eigen::Index r = 0; r < n; ++r)
    for (SparseRowMatrix::InnerIterator it(lap, r); it; ++it) t.emplace_back(int(r), int(it.col()), it.value());
  // The border is scaled to the size of the L entries (~1/h^2) so that the
  // pivots of the bordered system stay on the same scale.
  double scale = 0.0;
  for (Eigen::Index r = 0; r < n; ++r) scale = std::max(scale, std::abs(lap.coeff(r, r)));
  if (!(scale > 0.0)) scale = 1.0;
  for (Eigen::Index r = 0; r < n; ++r) {
    t.emplace_back(int(r), int(n), scale);
    t.emplace_back(int(n), int(r), scale);
  }
  SparseRowMatrix a(n + 1, n + 1);
  a.setFromTriplets(t.begin(), t.end());
  std::vector<double> b(f);
  b.push_back(scale * double(n) * mean);
  if (stats) stats->assembly_seconds = seconds_since(t0);
  std::vector<double> x = solve_sparse(a, b, solver, stats);
  x.pop_back();
  return x;
}

}  // namespace

template <int D>
std::vector<double> solve_poisson(const PoissonProblem<D>& pr, const SolverParams& solver, PoissonStats* stats) {
  const size_t n = pr.points.size();
  if (pr.rhs.size() != n)
    throw Error("Poisson: rhs has " + std::to_string(pr.rhs.size()) + " entries for " + std::to_string(n) + " points");
  const bool periodic = pr.mls.periodic;
  if (!periodic) {
    if (pr.boundary.size() != n || pr.boundary_value.size() != n)
      throw Error("Poisson: Dirichlet problem needs boundary flags and values for all " + std::to_string(n) +
                  " points");
    if (std::none_of(pr.boundary.begin(), pr.boundary.end(), [](bool b) { return b; }))
      throw Error("Poisson: Dirichlet problem without boundary points (the solution is not unique)");
  } else if (!std::isfinite(pr.mean)) {
    throw Error("Poisson: non-finite mean");
  }
  for (size_t i = 0; i < n; ++i) {
    const bool bnd = !periodic && pr.boundary[i];
    if (bnd && !std::isfinite(pr.boundary_value[i]))
      throw Error("Poisson: boundary value at point " + std::to_string(i) + " is not finite");
    if (!bnd && !std::isfinite(pr.rhs[i]))
      throw Error("Poisson: right-hand side at point " + std::to_string(i) + " is not finite");
  }
  const auto t0 = Clock::now();
  std::vector<bool> fit;
  if (!periodic) {
    fit.resize(n);
    for (size_t i = 0; i < n; ++i) fit[i] = !pr.boundary[i];
  }
  const MlsOperators<D> ops = build_mls_operators<D>(pr.points, pr.mls, fit);
  PoissonStats local;
  PoissonStats& st = stats ? *stats : local;
  st.max_neighbors = ops.max_neighbors;
  st.nonzeros = ops.nonzeros;
  if (periodic) {
    return solve_bordered(ops.laplacian, pr.rhs, pr.mean, solver, &st, t0);
  }
  // Dirichlet: L rows at interior points, identity rows at boundary points.
  using Trip = Eigen::Triplet<double>;
  std::vector<Trip> t;
  t.reserve(size_t(ops.laplacian.nonZeros()) + n);
  std::vector<double> b(n);
  for (size_t r = 0; r < n; ++r) {
    if (pr.boundary[r]) {
      t.emplace_back(int(r), int(r), 1.0);
      b[r] = pr.boundary_value[r];
    } else {
      for (SparseRowMatrix::InnerIterator it(ops.laplacian, Eigen::Index(r)); it; ++it)
        t.emplace_back(int(r), int(it.col()), it.value());
      b[r] = pr.rhs[r];
    }
  }
  SparseRowMatrix a{Eigen::Index(n), Eigen::Index(n)};
  a.setFromTriplets(t.begin(), t.end());
  st.assembly_seconds = seconds_since(t0);
  return solve_sparse(a, b, solver, &st);
}

template <int D>
std::vector<double> mls_divergence(const MlsOperators<D>& ops, const std::array<std::vector<double>, D>& v) {
  const Eigen::Index n = ops.laplacian.rows();
  Eigen::VectorXd div = Eigen::VectorXd::Zero(n);
  for (int k = 0; k < D; ++k) {
    if (Eigen::Index(v[k].size()) != n) throw Error("MLS divergence: velocity component size mismatch");
    div += ops.gradient[k] * Eigen::Map<const Eigen::VectorXd>(v[k].data(), n);
  }
  return std::vector<double>(div.data(), div.data() + n);
}

namespace {
double rms(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v) s += x * x;
  return v.empty() ? 0.0 : std::sqrt(s / double(v.size()));
}
}  // namespace

template <int D>
std::array<std::vector<double>, D> project_velocity(const std::vector<VecD<D>>& points,
                                                    const std::array<std::vector<double>, D>& velocity,
                                                    const MlsOperatorParams<D>& params, const SolverParams& solver,
                                                    ProjectionStats* stats, std::vector<double>* pressure) {
  if (!params.periodic)
    throw Error("projection: only periodic boundaries are supported (thesis sec. 7.7.5: walls were unstable)");
  const size_t n = points.size();
  for (int k = 0; k < D; ++k) {
    if (velocity[k].size() != n) throw Error("projection: velocity component " + std::to_string(k) + " size mismatch");
    for (size_t i = 0; i < n; ++i)
      if (!std::isfinite(velocity[k][i]))
        throw Error("projection: velocity at point " + std::to_string(i) + " is not finite");
  }
  const auto t0 = Clock::now();
  const MlsOperators<D> ops = build_mls_operators<D>(points, params);
  ProjectionStats local;
  ProjectionStats& st = stats ? *stats : local;
  st.poisson.max_neighbors = ops.max_neighbors;
  st.poisson.nonzeros = ops.nonzeros;
  // Eq. 7.12 with rho = 1: L p = div u*.
  const std::vector<double> div = mls_divergence<D>(ops, velocity);
  st.divergence_rms_before = rms(div);
  std::vector<double> p = solve_bordered(ops.laplacian, div, 0.0, solver, &st.poisson, t0);
  // Eq. 7.13: u = u* - grad p.
  std::array<std::vector<double>, D> out;
  const Eigen::Map<const Eigen::VectorXd> pv(p.data(), Eigen::Index(n));
  for (int k = 0; k < D; ++k) {
    const Eigen::VectorXd g = ops.gradient[k] * pv;
    out[k].resize(n);
    for (size_t i = 0; i < n; ++i) out[k][i] = velocity[k][i] - g[Eigen::Index(i)];
  }
  st.divergence_rms_after = rms(mls_divergence<D>(ops, out));
  if (pressure) *pressure = std::move(p);
  return out;
}

template <int D>
std::vector<VecD<D>> jittered_lattice(const VecD<D>& lo, double h, const Eigen::Matrix<int, D, 1>& counts,
                                      double jitter, uint64_t seed, bool jitter_edges, bool wrap) {
  if (!(h > 0.0) || !(jitter >= 0.0 && jitter < 0.5) || (counts.array() < 1).any())
    throw Error("jittered_lattice: needs h > 0, 0 <= jitter < 0.5 and positive counts");
  size_t total = 1;
  for (int k = 0; k < D; ++k) total *= size_t(counts[k]);
  std::vector<VecD<D>> out;
  out.reserve(total);
  Rng rng(seed, 0x9077u);
  for (size_t l = 0; l < total; ++l) {
    size_t r = l;
    VecD<D> x;
    bool edge = false;
    for (int k = 0; k < D; ++k) {
      const int i = int(r % size_t(counts[k]));
      r /= size_t(counts[k]);
      edge |= i == 0 || i == counts[k] - 1;
      x[k] = lo[k] + h * i;
    }
    // Draw the offsets for every point so that the sequence does not depend
    // on jitter_edges.
    VecD<D> o;
    for (int k = 0; k < D; ++k) o[k] = (2.0 * rng.uniform_double() - 1.0) * jitter * h;
    if (!edge || jitter_edges) x += o;
    if (wrap)
      for (int k = 0; k < D; ++k) {
        const double len = h * counts[k];
        x[k] = lo[k] + (x[k] - lo[k]) - len * std::floor((x[k] - lo[k]) / len);
        if (x[k] >= lo[k] + len) x[k] = lo[k];  // rounding of floor at the top edge
      }
    out.push_back(x);
  }
  return out;
}

#define PBLS_POISSON_INSTANTIATE(D)                                                                             \
  template MlsOperators<D> build_mls_operators<D>(const std::vector<VecD<D>>&, const MlsOperatorParams<D>&,     \
                                                  const std::vector<bool>&);                                   \
  template std::vector<double> solve_poisson<D>(const PoissonProblem<D>&, const SolverParams&, PoissonStats*); \
  template std::vector<double> mls_divergence<D>(const MlsOperators<D>&, const std::array<std::vector<double>, D>&); \
  template std::array<std::vector<double>, D> project_velocity<D>(                                              \
      const std::vector<VecD<D>>&, const std::array<std::vector<double>, D>&, const MlsOperatorParams<D>&,      \
      const SolverParams&, ProjectionStats*, std::vector<double>*);                                          \
  template std::vector<VecD<D>> jittered_lattice<D>(const VecD<D>&, double, const Eigen::Matrix<int, D, 1>&,    \
                                                    double, uint64_t, bool, bool);

PBLS_POISSON_INSTANTIATE(1)
PBLS_POISSON_INSTANTIATE(2)
PBLS_POISSON_INSTANTIATE(3)

}  // namespace pbls
