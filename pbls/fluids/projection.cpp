// The approximate projection with walls and two phases and the spectrum of
// its dense map; the steps are in projection.h.
#include "pbls/fluids/projection.h"

#include "pbls/base/error.h"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <numeric>

namespace pbls {

namespace {

template <int D>
BoundedOperators<D> build_checked(const std::vector<VecD<D>>& x, const BoundaryDomain<D>& dom, double dt) {
  if (!(dt > 0.0) || !std::isfinite(dt)) throw Error("projection: time step must be positive and finite");
  return build_bounded_operators<D>(x, dom);
}

}  // namespace

template <int D>
Projection<D>::Projection(std::vector<VecD<D>> particles, const BoundaryDomain<D>& domain, double dt, bool smooth)
    : x_(std::move(particles)),
      ops_(build_checked<D>(x_, domain, dt)),
      system_(ops_.lap, domain.dirichlet_points.empty()),
      dt_(dt),
      smooth_(smooth) {}

template <int D>
Eigen::VectorXd Projection<D>::apply_stacked(const Eigen::VectorXd& u, const Eigen::VectorXd& d,
                                             Eigen::VectorXd* p_out) const {
  const Eigen::Index n = Eigen::Index(ops_.particles);
  const Eigen::VectorXd us = smooth_ ? Eigen::VectorXd(ops_.smooth * u) : u;
  // Step 2: q_g = rho_s (u~_s . n_g) / dt.
  const auto& g = ops_.ghosts;
  Eigen::VectorXd q(Eigen::Index(g.size()));
  for (size_t i = 0; i < g.size(); ++i) {
    const Eigen::Index s = g.source[i];
    double un = 0.0;
    for (int k = 0; k < D; ++k) un += us[k * n + s] * g.normal[i][k];
    q[Eigen::Index(i)] = ops_.density[size_t(s)] * un / dt_;
  }
  // Step 3: lap p = div u~ / dt - (ghost and Dirichlet parts).
  Eigen::VectorXd b = ops_.div * us / dt_;
  if (q.size() > 0) b -= ops_.lap_ghost * q;
  if (d.size() > 0) b -= ops_.lap_dirichlet * d;
  const std::vector<double> pv = system_.solve(std::vector<double>(b.data(), b.data() + n));
  const Eigen::Map<const Eigen::VectorXd> p(pv.data(), n);
  // Step 4: u = u~ - dt (1/rho) grad p.
  Eigen::VectorXd out = us;
  for (int k = 0; k < D; ++k) {
    Eigen::VectorXd gp = ops_.grad[size_t(k)] * p;
    if (q.size() > 0) gp += ops_.grad_ghost[size_t(k)] * q;
    if (d.size() > 0) gp += ops_.grad_dirichlet[size_t(k)] * d;
    out.segment(k * n, n) -= dt_ * gp;
  }
  if (p_out) *p_out = p;
  return out;
}

template <int D>
std::array<std::vector<double>, D> Projection<D>::apply(const std::array<std::vector<double>, D>& u_star,
                                                        const std::vector<double>& dirichlet_pressure,
                                                        std::vector<double>* pressure) const {
  const size_t n = ops_.particles;
  const size_t nd = size_t(ops_.lap_dirichlet.cols());
  Eigen::VectorXd u(Eigen::Index(D * n));
  for (int k = 0; k < D; ++k) {
    if (u_star[size_t(k)].size() != n)
      throw Error("projection: velocity component " + std::to_string(k) + " has " +
                  std::to_string(u_star[size_t(k)].size()) + " entries for " + std::to_string(n) + " particles");
    for (size_t i = 0; i < n; ++i) {
      if (!std::isfinite(u_star[size_t(k)][i]))
        throw Error("projection: velocity of particle " + std::to_string(i) + " is not finite");
      u[Eigen::Index(size_t(k) * n + i)] = u_star[size_t(k)][i];
    }
  }
  if (!dirichlet_pressure.empty() && dirichlet_pressure.size() != nd)
    throw Error("projection: " + std::to_string(dirichlet_pressure.size()) + " Dirichlet pressures for " +
                std::to_string(nd) + " Dirichlet points");
  Eigen::VectorXd d = Eigen::VectorXd::Zero(Eigen::Index(nd));
  for (size_t i = 0; i < dirichlet_pressure.size(); ++i) {
    if (!std::isfinite(dirichlet_pressure[i]))
      throw Error("projection: pressure at Dirichlet point " + std::to_string(i) + " is not finite");
    d[Eigen::Index(i)] = dirichlet_pressure[i];
  }
  Eigen::VectorXd p;
  const Eigen::VectorXd out = apply_stacked(u, d, &p);
  std::array<std::vector<double>, D> r;
  for (int k = 0; k < D; ++k)
    r[size_t(k)].assign(out.data() + Eigen::Index(size_t(k) * n), out.data() + Eigen::Index(size_t(k + 1) * n));
  if (pressure) pressure->assign(p.data(), p.data() + p.size());
  return r;
}

template <int D>
Eigen::MatrixXd Projection<D>::matrix() const {
  const Eigen::Index m = Eigen::Index(D * ops_.particles);
  const Eigen::VectorXd d = Eigen::VectorXd::Zero(ops_.lap_dirichlet.cols());
  Eigen::MatrixXd a(m, m);
  Eigen::VectorXd e = Eigen::VectorXd::Zero(m);
  for (Eigen::Index c = 0; c < m; ++c) {
    e[c] = 1.0;
    a.col(c) = apply_stacked(e, d, nullptr);
    e[c] = 0.0;
  }
  return a;
}

Tank make_tank(int nx, int ny, double h, double jitter, uint64_t seed, double radius) {
  if (nx < 2 || ny < 2 || !(h > 0.0) || !(radius > 0.0)) throw Error("tank: needs nx, ny >= 2, h > 0, radius > 0");
  Tank t;
  t.h = h;
  t.width = nx * h;
  t.height = ny * h;
  t.particles = jittered_lattice<2>(VecD<2>(0.5 * h, 0.5 * h), h, Eigen::Matrix<int, 2, 1>(nx, ny), jitter, seed,
                                    true, false);
  const int layers = int(std::ceil(radius / h)) + 1;
  for (int k = 0; k < layers; ++k)
    for (int i = 0; i < nx; ++i) t.air.push_back(VecD<2>((i + 0.5) * h, t.height + (k + 0.5) * h));
  t.wall = std::make_shared<BoxShape<2>>(VecD<2>(0.5 * t.width, t.height), VecD<2>(0.5 * t.width, t.height));
  return t;
}

size_t Spectrum::growing(double tol) const {
  return size_t(std::count_if(eigenvalues.begin(), eigenvalues.end(),
                              [&](const std::complex<double>& l) { return std::abs(l) > 1.0 + tol; }));
}

Spectrum spectrum(const Eigen::MatrixXd& m) {
  if (m.rows() != m.cols() || m.rows() == 0) throw Error("spectrum: matrix must be square and non-empty");
  Eigen::EigenSolver<Eigen::MatrixXd> es(m, true);
  if (es.info() != Eigen::Success) throw Error("spectrum: the eigenvalue iteration did not converge");
  const Eigen::VectorXcd ev = es.eigenvalues();
  std::vector<Eigen::Index> order(size_t(ev.size()));
  std::iota(order.begin(), order.end(), Eigen::Index(0));
  std::stable_sort(order.begin(), order.end(),
                   [&](Eigen::Index a, Eigen::Index b) { return std::abs(ev[a]) > std::abs(ev[b]); });
  Spectrum s;
  for (const Eigen::Index i : order) s.eigenvalues.push_back(ev[i]);
  Eigen::VectorXd v = es.eigenvectors().col(order.front()).real();
  if (v.norm() < 1e-12) v = es.eigenvectors().col(order.front()).imag();
  s.worst_mode = v / v.norm();
  return s;
}

template class Projection<1>;
template class Projection<2>;
template class Projection<3>;

}  // namespace pbls
