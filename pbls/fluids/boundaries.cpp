// Walls by ghost points, Dirichlet points and the two-phase blend (thesis
// sec. 7.7.4); the equations are in boundaries.h.
#include "pbls/fluids/boundaries.h"
#include "pbls/base/format.h"

#include "pbls/base/error.h"

#include <Eigen/SparseLU>

#include <cmath>
#include <sstream>
#include <string>

namespace pbls {

namespace {

using Trip = Eigen::Triplet<double>;

}  // namespace

// ------------------------------------------------------- LevelSetShape ----

template <int D>
LevelSetShape<D>::LevelSetShape(std::shared_ptr<const LevelSet<D>> level_set) : ls_(std::move(level_set)) {
  if (!ls_ || ls_->empty()) throw Error("level-set wall: empty level set");
}

template <int D>
double LevelSetShape<D>::sdf(const VecD<D>& x) const {
  const DolbowSample<D> s = ls_->template dolbow<kValue>(x.template cast<float>());
  if (!s.valid()) {
    std::ostringstream m;
    m << "level-set wall: no point's kernel reaches (" << x.transpose() << ")";
    throw Error(m.str());
  }
  return double(s.value);
}

template <int D>
VecD<D> LevelSetShape<D>::gradient(const VecD<D>& x) const {
  const DolbowSample<D> s = ls_->template dolbow<kGradient>(x.template cast<float>());
  if (!s.valid()) return VecD<D>::Zero();
  return s.gradient.template cast<double>();
}

template <int D>
Box<D> LevelSetShape<D>::bounds() const {
  return ls_->bounds();
}

// ------------------------------------------------------------- ghosts ----

template <int D>
WallGhosts<D> reflect_across_wall(const std::vector<VecD<D>>& particles, const Shape<D>& wall, double radius) {
  WallGhosts<D> g;
  for (size_t i = 0; i < particles.size(); ++i) {
    const double s = wall.sdf(particles[i]);
    if (!std::isfinite(s))
      throw Error("wall: signed distance at particle " + std::to_string(i) + " is not finite");
    if (s >= 0.0)
      throw Error("wall: particle " + std::to_string(i) + " lies on or inside the wall (signed distance " + format_number(s) +
                  " >= 0); particles must be strictly inside the fluid");
    const double psi = -s;
    if (psi >= radius) continue;
    const VecD<D> grad = wall.gradient(particles[i]);
    const double len = grad.norm();
    if (!(len > 1e-6) || !std::isfinite(len))
      throw Error("wall: the signed distance gradient vanishes at particle " + std::to_string(i) +
                  ": no wall normal");
    const VecD<D> n = grad / len;
    g.position.push_back(particles[i] + 2.0 * psi * n);  // eq. 7.19 with s = 2
    g.source.push_back(uint32_t(i));
    g.psi.push_back(psi);
    g.normal.push_back(n);
  }
  return g;
}

double pair_density(double phi_i, double rho_i, double phi_j, double rho_j) {
  const bool inside_i = phi_i <= 0.0, inside_j = phi_j <= 0.0;
  if (inside_i == inside_j) return rho_i;  // same side: one phase, rho_i = rho_j
  // Opposite sides, so phi_i - phi_j != 0 (eq. 7.22).
  return phi_i / (phi_i - phi_j) * rho_i - phi_j / (phi_i - phi_j) * rho_j;
}

// ---------------------------------------------------------- operators ----

namespace {

// Applies the pair-density fit of eq. 7.22 to the rows of an operator built
// on all nodes: entry (j, c), c != j, becomes a / rho_jc and the diagonal
// minus the sum of the new off-diagonals (the fit is to (p_c - p_j) / rho_jc,
// whose value at the centre is 0). With one density this is a / rho.
SparseRowMatrix blend_rows(const SparseRowMatrix& a, const std::vector<double>& phi,
                           const std::vector<double>& rho) {
  std::vector<Trip> t;
  t.reserve(size_t(a.nonZeros()));
  for (Eigen::Index j = 0; j < a.rows(); ++j) {
    double diag = 0.0;
    for (SparseRowMatrix::InnerIterator it(a, j); it; ++it) {
      const Eigen::Index c = it.col();
      if (c == j) continue;
      const double v = it.value() / pair_density(phi[size_t(j)], rho[size_t(j)], phi[size_t(c)], rho[size_t(c)]);
      t.emplace_back(int(j), int(c), v);
      diag -= v;
    }
    t.emplace_back(int(j), int(j), diag);
  }
  SparseRowMatrix out(a.rows(), a.cols());
  out.setFromTriplets(t.begin(), t.end());
  return out;
}

// Splits an operator over [particles | ghosts | dirichlet] columns into the
// particle part (ghost columns folded onto their sources with weight 1),
// the ghost-datum part (weight 2 psi, eq. 7.20) and the Dirichlet part.
template <int D>
void fold(const SparseRowMatrix& a, size_t n, const WallGhosts<D>& g, size_t nd, SparseRowMatrix& particle,
          SparseRowMatrix& ghost, SparseRowMatrix& dirichlet) {
  std::vector<Trip> tp, tg, td;
  const size_t ng = g.size();
  for (Eigen::Index j = 0; j < Eigen::Index(n); ++j)
    for (SparseRowMatrix::InnerIterator it(a, j); it; ++it) {
      const size_t c = size_t(it.col());
      if (c < n) {
        tp.emplace_back(int(j), int(c), it.value());
      } else if (c < n + ng) {
        const size_t k = c - n;
        tp.emplace_back(int(j), int(g.source[k]), it.value());
        tg.emplace_back(int(j), int(k), 2.0 * g.psi[k] * it.value());
      } else {
        td.emplace_back(int(j), int(c - n - ng), it.value());
      }
    }
  particle.resize(Eigen::Index(n), Eigen::Index(n));
  particle.setFromTriplets(tp.begin(), tp.end());
  ghost.resize(Eigen::Index(n), Eigen::Index(ng));
  ghost.setFromTriplets(tg.begin(), tg.end());
  dirichlet.resize(Eigen::Index(n), Eigen::Index(nd));
  dirichlet.setFromTriplets(td.begin(), td.end());
}

// Adds a * (velocity component k at node c) to triplets over the stacked
// particle velocity, with a ghost's velocity from the GhostVelocity rule.
template <int D>
void add_velocity(std::vector<Trip>& t, int row, size_t c, int k, double a, size_t n, const WallGhosts<D>& g,
                  GhostVelocity rule) {
  if (c < n) {
    t.emplace_back(row, int(size_t(k) * n + c), a);
    return;
  }
  const size_t gi = c - n, s = g.source[gi];
  if (rule == GhostVelocity::Copied) {
    t.emplace_back(row, int(size_t(k) * n + s), a);
    return;
  }
  // u^G_k = u_k - 2 n_k (n . u): reflect the normal component.
  const VecD<D>& nv = g.normal[gi];
  for (int l = 0; l < D; ++l) {
    const double m = (k == l ? 1.0 : 0.0) - 2.0 * nv[k] * nv[l];
    if (m != 0.0) t.emplace_back(row, int(size_t(l) * n + s), a * m);
  }
}

}  // namespace

template <int D>
BoundedOperators<D> build_bounded_operators(const std::vector<VecD<D>>& particles, const BoundaryDomain<D>& dom) {
  const size_t n = particles.size();
  if (n == 0) throw Error("bounded operators: no particles");
  if (dom.wall && dom.mls.periodic) throw Error("bounded operators: a wall in a periodic box is not supported");
  if (!(dom.density_inside > 0.0) || !(dom.density_outside > 0.0) || !std::isfinite(dom.density_inside) ||
      !std::isfinite(dom.density_outside))
    throw Error("bounded operators: densities must be positive and finite");
  for (size_t i = 0; i < n; ++i)
    if (!particles[i].allFinite())
      throw Error("bounded operators: particle " + std::to_string(i) + " has a non-finite position");
  for (size_t i = 0; i < dom.dirichlet_points.size(); ++i)
    if (!dom.dirichlet_points[i].allFinite())
      throw Error("bounded operators: Dirichlet point " + std::to_string(i) + " has a non-finite position");

  BoundedOperators<D> ops;
  ops.particles = n;
  if (dom.wall) ops.ghosts = reflect_across_wall<D>(particles, *dom.wall, dom.mls.radius);
  const size_t nd = dom.dirichlet_points.size();

  // Nodes: [particles | ghosts | Dirichlet points]; only particles are fitted.
  std::vector<VecD<D>> nodes(particles);
  nodes.insert(nodes.end(), ops.ghosts.position.begin(), ops.ghosts.position.end());
  const size_t nv = nodes.size();  // velocity nodes end here
  nodes.insert(nodes.end(), dom.dirichlet_points.begin(), dom.dirichlet_points.end());
  std::vector<bool> fit(nodes.size(), false);
  std::fill(fit.begin(), fit.begin() + Eigen::Index(n), true);

  std::vector<double> phi(nodes.size(), 0.0), rho(nodes.size(), dom.density_inside);
  if (dom.phase)
    for (size_t i = 0; i < nodes.size(); ++i) {
      phi[i] = dom.phase->sdf(nodes[i]);
      if (!std::isfinite(phi[i]))
        throw Error("bounded operators: phase level set is not finite at " +
                    std::string(i < n ? "particle " + std::to_string(i) : "node " + std::to_string(i)));
      rho[i] = phi[i] <= 0.0 ? dom.density_inside : dom.density_outside;
    }
  ops.density.assign(rho.begin(), rho.begin() + Eigen::Index(n));
  ops.phi.assign(phi.begin(), phi.begin() + Eigen::Index(n));

  // Pressure side: all nodes, density-weighted rows, folded.
  // Only particles are fitted and they come first, so a fit error's "point
  // i" is particle i; say so in the message.
  auto build = [&](const std::vector<VecD<D>>& pts, const std::vector<bool>& f) {
    try {
      return build_mls_operators<D>(pts, dom.mls, f);
    } catch (const Error& e) {
      throw Error(std::string(e.what()) + " (point i is particle i; ghosts and Dirichlet points follow the " +
                  std::to_string(n) + " particles)");
    }
  };
  const MlsOperators<D> pm = build(nodes, fit);
  ops.max_neighbors = pm.max_neighbors;
  fold<D>(blend_rows(pm.laplacian, phi, rho), n, ops.ghosts, nd, ops.lap, ops.lap_ghost, ops.lap_dirichlet);
  for (int k = 0; k < D; ++k)
    fold<D>(blend_rows(pm.gradient[k], phi, rho), n, ops.ghosts, nd, ops.grad[k], ops.grad_ghost[k],
            ops.grad_dirichlet[k]);

  // Velocity side: particles and ghosts only.
  const std::vector<VecD<D>> vnodes(nodes.begin(), nodes.begin() + Eigen::Index(nv));
  const std::vector<bool> vfit(fit.begin(), fit.begin() + Eigen::Index(nv));
  const MlsOperators<D> vm = nd == 0 ? pm : build(vnodes, vfit);
  std::vector<Trip> td, ts;
  for (Eigen::Index j = 0; j < Eigen::Index(n); ++j) {
    for (int k = 0; k < D; ++k)
      for (SparseRowMatrix::InnerIterator it(vm.gradient[k], j); it; ++it)
        add_velocity<D>(td, int(j), size_t(it.col()), k, it.value(), n, ops.ghosts, dom.ghost_velocity);
    for (SparseRowMatrix::InnerIterator it(vm.smoothing, j); it; ++it)
      for (int k = 0; k < D; ++k)
        add_velocity<D>(ts, int(size_t(k) * n + size_t(j)), size_t(it.col()), k, it.value(), n, ops.ghosts,
                        dom.ghost_velocity);
  }
  ops.div.resize(Eigen::Index(n), Eigen::Index(D * n));
  ops.div.setFromTriplets(td.begin(), td.end());
  ops.smooth.resize(Eigen::Index(D * n), Eigen::Index(D * n));
  ops.smooth.setFromTriplets(ts.begin(), ts.end());
  return ops;
}

// ------------------------------------------------------------- solves ----

struct PressureSystem::Impl {
  Eigen::SparseLU<Eigen::SparseMatrix<double>, Eigen::COLAMDOrdering<int>> lu;
  double scale = 1.0;
};

PressureSystem::PressureSystem(const SparseRowMatrix& a, bool fix_mean)
    : impl_(std::make_unique<Impl>()), fix_mean_(fix_mean), n_(size_t(a.rows())) {
  if (a.rows() != a.cols()) throw Error("pressure system: matrix is not square");
  Eigen::SparseMatrix<double> m;
  if (fix_mean) {
    const Eigen::Index n = a.rows();
    double scale = 0.0;
    for (Eigen::Index r = 0; r < n; ++r) scale = std::max(scale, std::abs(a.coeff(r, r)));
    if (!(scale > 0.0)) scale = 1.0;
    impl_->scale = scale;
    std::vector<Trip> t;
    t.reserve(size_t(a.nonZeros() + 2 * n));
    for (Eigen::Index r = 0; r < n; ++r)
      for (SparseRowMatrix::InnerIterator it(a, r); it; ++it) t.emplace_back(int(r), int(it.col()), it.value());
    for (Eigen::Index r = 0; r < n; ++r) {
      t.emplace_back(int(r), int(n), scale);
      t.emplace_back(int(n), int(r), scale);
    }
    m.resize(n + 1, n + 1);
    m.setFromTriplets(t.begin(), t.end());
  } else {
    m = a;
  }
  impl_->lu.analyzePattern(m);
  impl_->lu.factorize(m);
  if (impl_->lu.info() != Eigen::Success)
    throw Error("pressure system: LU factorisation failed (singular system?): " + impl_->lu.lastErrorMessage());
}

PressureSystem::~PressureSystem() = default;
PressureSystem::PressureSystem(PressureSystem&&) noexcept = default;
PressureSystem& PressureSystem::operator=(PressureSystem&&) noexcept = default;

std::vector<double> PressureSystem::solve(const std::vector<double>& b, double mean) const {
  if (b.size() != n_) throw Error("pressure system: right-hand side size mismatch");
  Eigen::VectorXd rhs(Eigen::Index(n_ + (fix_mean_ ? 1 : 0)));
  for (size_t i = 0; i < n_; ++i) rhs[Eigen::Index(i)] = b[i];
  if (fix_mean_) rhs[Eigen::Index(n_)] = impl_->scale * double(n_) * mean;
  const Eigen::VectorXd x = impl_->lu.solve(rhs);
  if (!x.allFinite()) throw Error("pressure system: non-finite solution");
  return std::vector<double>(x.data(), x.data() + Eigen::Index(n_));
}

template <int D>
std::vector<double> solve_poisson_bounded(const BoundedOperators<D>& ops, const std::vector<double>& f,
                                          const std::vector<double>& q, const std::vector<double>& d, double mean) {
  const size_t n = ops.particles;
  if (f.size() != n || q.size() != ops.ghosts.size() || d.size() != size_t(ops.lap_dirichlet.cols()))
    throw Error("bounded Poisson: expected " + std::to_string(n) + " right-hand sides, " +
                std::to_string(ops.ghosts.size()) + " ghost data and " + std::to_string(ops.lap_dirichlet.cols()) +
                " Dirichlet values");
  for (size_t i = 0; i < n; ++i)
    if (!std::isfinite(f[i])) throw Error("bounded Poisson: right-hand side at particle " + std::to_string(i) + " is not finite");
  for (size_t i = 0; i < q.size(); ++i)
    if (!std::isfinite(q[i]))
      throw Error("bounded Poisson: normal derivative at the ghost of particle " +
                  std::to_string(ops.ghosts.source[i]) + " is not finite");
  for (size_t i = 0; i < d.size(); ++i)
    if (!std::isfinite(d[i])) throw Error("bounded Poisson: Dirichlet value " + std::to_string(i) + " is not finite");
  using MapC = Eigen::Map<const Eigen::VectorXd>;
  Eigen::VectorXd b = MapC(f.data(), Eigen::Index(n));
  if (!q.empty()) b -= ops.lap_ghost * MapC(q.data(), Eigen::Index(q.size()));
  if (!d.empty()) b -= ops.lap_dirichlet * MapC(d.data(), Eigen::Index(d.size()));
  const PressureSystem sys(ops.lap, d.empty());
  return sys.solve(std::vector<double>(b.data(), b.data() + b.size()), mean);
}

template class LevelSetShape<1>;
template class LevelSetShape<2>;
template class LevelSetShape<3>;

#define PBLS_BOUNDARIES_INSTANTIATE(D)                                                                         \
  template WallGhosts<D> reflect_across_wall<D>(const std::vector<VecD<D>>&, const Shape<D>&, double);         \
  template BoundedOperators<D> build_bounded_operators<D>(const std::vector<VecD<D>>&, const BoundaryDomain<D>&); \
  template std::vector<double> solve_poisson_bounded<D>(const BoundedOperators<D>&, const std::vector<double>&, \
                                                        const std::vector<double>&, const std::vector<double>&, \
                                                        double);

PBLS_BOUNDARIES_INSTANTIATE(1)
PBLS_BOUNDARIES_INSTANTIATE(2)
PBLS_BOUNDARIES_INSTANTIATE(3)

}  // namespace pbls
