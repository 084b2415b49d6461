// The particle fluid of fluid_solver.h: weakly compressible SPH (WCSPH).
// Density by the SPH summation over fluid and wall particles, Tait's
// equation of state with a sound speed of 10 times the flow's largest
// speed (so the density varies by about 1%), the symmetric SPH pressure
// force, Monaghan's artificial viscosity, walls and obstacles of dummy
// particles whose pressure is extrapolated from the fluid with the
// hydrostatic term (Adami, Hu and Adams 2012), symplectic Euler. Why this
// replaced the pressure-projection (ISPH) solver that stood here before,
// and the measurements, are in docs/fluids.md; the section numbers below
// are that page's.
//
// This file holds the public FluidSolver (construction, advance_to,
// restore), the calibration on the initial lattice (the mass, the
// Laplacian's and gradient's lattice factors) and the automatic sound
// speed (sec. 2), and sample_fluid_region. The solver's state and the other
// parts of the method, one translation unit each, are listed in
// fluid_solver_impl.h.
#include "fluid_solver_impl.h"

#include "pbls/base/error.h"
#include "pbls/base/timing.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

namespace pbls {

using namespace fluid_detail;

namespace {

/// Lattice offsets k with |k| spacing < H: the neighbourhood of a particle
/// of the initial lattice, over which the mass and the viscosity scale are
/// calibrated (sec. 2).
template <int D>
std::vector<VecD<D>> lattice_offsets(double h, double H) {
  std::vector<VecD<D>> out;
  const int n = int(std::ceil(H / h)) + 1;
  std::array<int, D> k;
  k.fill(-n);
  while (true) {
    VecD<D> r;
    for (int a = 0; a < D; ++a) r[a] = k[a] * h;
    if (r.norm() < H) out.push_back(r);
    int a = 0;
    while (a < D && ++k[a] > n) k[a++] = -n;
    if (a == D) break;
  }
  return out;
}

/// The flow's speed scale u for the automatic sound speed c0 = 10 u (sec.
/// 2): c0 >= 10 u_max keeps the density within (u_max / c0)^2 ~ 1% of rest
/// in the flow. With gravity g (|g| = g, "up" = -g / g, heights z along up):
///   - a column of height Hc collapses with a front no faster than the
///     shallow-water (Ritter) front 2 sqrt(g Hc); Hc is the tallest
///     unbroken vertical run of the initial particles (gaps under 1.5
///     spacings), a pool and a drop resting on it counting as one;
///   - a particle falling from the highest fluid height z_max to the
///     domain's lowest point z_lo reaches sqrt(2 g (z_max - z_lo)), the
///     bound of its own potential energy;
///   - an inflow's particles at most sqrt(|v|^2 + 2 g (top - z_lo)).
/// u is the largest of these. Without gravity, the inflows' speeds. Without
/// any fluid given (a solver built to be restored) and no inflow, the
/// domain's height stands for the fluid's: u = 2 sqrt(g Z), Z the domain's
/// extent along g, the bound this replaced (conservative: splash.json's
/// 0.4 m domain gave c0 = 39.6 m/s where its fluid gives 23.9).
template <int D>
double automatic_speed(const FluidParams<D>& p, const std::vector<VecD<D>>& fluid) {
  const double g = p.gravity.norm();
  double u = 0.0;
  for (const FluidInflow<D>& in : p.inflows) u = std::max(u, in.velocity.norm());
  if (!(g > 0.0)) return u;
  const VecD<D> up = -p.gravity / g;
  double z_lo = 0.0;  // the domain's lowest height: its lowest corner
  for (int k = 0; k < D; ++k) z_lo += up[k] * (up[k] > 0.0 ? p.domain_lo[k] : p.domain_hi[k]);
  for (const FluidInflow<D>& in : p.inflows) {
    double top = 0.0;
    for (int k = 0; k < D; ++k) top += up[k] * (up[k] > 0.0 ? in.hi[k] : in.lo[k]);
    u = std::max(u, std::sqrt(in.velocity.squaredNorm() + 2.0 * g * std::max(0.0, top - z_lo)));
  }
  if (fluid.empty()) {
    if (!p.inflows.empty()) return u;
    double z = 0.0;
    for (int k = 0; k < D; ++k) z += std::abs(up[k]) * (p.domain_hi[k] - p.domain_lo[k]);
    return std::max(u, 2.0 * std::sqrt(g * z));
  }
  const double h = p.spacing;
  // Columns: the particles keyed by their position across g on a grid of
  // the spacing, sorted by key then height.
  struct Item {
    std::array<long long, D> key;
    double z;
  };
  std::vector<Item> items(fluid.size());
  double z_max = -std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < fluid.size(); ++i) {
    const double z = up.dot(fluid[i]);
    const VecD<D> across = fluid[i] - z * up;
    for (int k = 0; k < D; ++k) items[i].key[k] = std::llround(across[k] / h);
    items[i].z = z;
    z_max = std::max(z_max, z);
  }
  std::sort(items.begin(), items.end(), [](const Item& a, const Item& b) {
    return a.key != b.key ? a.key < b.key : a.z < b.z;
  });
  double column = 0.0;
  for (size_t i = 0; i < items.size();) {
    size_t j = i;
    while (j + 1 < items.size() && items[j + 1].key == items[i].key && items[j + 1].z - items[j].z < 1.5 * h) ++j;
    column = std::max(column, items[j].z - items[i].z + h);  // a particle stands for a layer h thick
    i = j + 1;
  }
  u = std::max(u, 2.0 * std::sqrt(g * column));
  u = std::max(u, std::sqrt(2.0 * g * std::max(0.0, z_max - z_lo)));
  return u;
}

}  // namespace

template <int D>
void FluidSolver<D>::Impl::init(const FluidParams<D>& params, const std::vector<VecD<D>>& fluid) {
  p = params;
  validate_params();
  h = p.spacing;
  H = 2.0 * h;  // support radius: 2 spacings (sec. 2)
  // A skin of 0.3 h: at the acoustic time step a particle moves about
  // 0.02 h per step (cfl 0.25, |v| <= c0 / 10), so the lists last some 7
  // steps, for ((2.3 / 2)^D - 1) = 32% (2D) to 52% (3D) more pairs.
  skin = p.periodic ? 0.0 : 0.3 * h;
  Rs = H + skin;
  ker = CubicKernel<D>(H);
  // The mass that gives rest density exactly on the initial lattice, and
  // the factor that makes the Morris Laplacian exact for quadratics there
  // (sec. 2: without it the effective viscosity is off by a fixed ratio
  // that no refinement removes).
  double wsum = 0.0, lap = 0.0;
  const double eta2 = 0.01 * h * h;
  for (const VecD<D>& r : lattice_offsets<D>(h, H)) {
    const double len = r.norm();
    wsum += ker.W(len);
    if (len > 0.0) lap += -r.dot(ker.grad(r, len)) * len * len / (len * len + eta2);
  }
  mass = p.density / wsum;
  // lap = -sum_j V (r . grad W) r^2 / (r^2 + eta^2) with V = 1 / wsum.
  visc_scale = double(D) / (lap / wsum);
  // The SPH gradient and divergence on the lattice: for f = x_0 both give
  // M = -sum_j V dW(r) r_x^2 / r instead of 1; dividing by M makes them
  // exact for linear fields there, as the scaled Laplacian is for
  // quadratics, so that the pressure the Poisson solve returns is the one
  // the force needs (sec. 3).
  double M = 0.0;
  for (const VecD<D>& r : lattice_offsets<D>(h, H)) {
    const double len = r.norm();
    if (len > 0.0) M += -ker.dW(len) * r[0] * r[0] / len / wsum;
  }
  grad_scale = 1.0 / M;
  // The sound speed (sec. 2): given, or automatic (automatic_speed).
  // Fixed for the solver's life, so that a restore gives the same steps
  // as the run it resumes (the scene plumbing stores it in the caches).
  c0 = p.sound_speed;
  if (!(c0 > 0.0)) {
    c0 = 10.0 * automatic_speed<D>(p, fluid);
    if (!(c0 > 0.0) && !p.periodic)
      throw Error("fluid: FluidParams.sound_speed must be given (> 0) when no gravity or inflow sets the flow's "
                  "speed scale");
  }
  if (p.periodic) c0 = 0.0;  // the projection (sec. 5) has no sound speed
  tait_B = p.density * c0 * c0 / 7.0;
  setup_grid();
  sample_boundary();
}

template <int D>
void FluidSolver<D>::Impl::sync_out() {
  const size_t n = x.size();
  out.position = x;
  for (int k = 0; k < D; ++k) {
    out.velocity[k].resize(n);
    for (size_t i = 0; i < n; ++i) out.velocity[k][i] = v[i][k];
  }
  if (rho.size() != n) rho.assign(n, p.density);
  out.density = rho;
  out.pressure = pres;
  out.radius.assign(n, H);
}

template <int D>
FluidSolver<D>::FluidSolver(const FluidParams<D>& params, std::vector<VecD<D>> fluid_positions)
    : impl_(new Impl) {
  try {
    impl_->init(params, fluid_positions);
    impl_->check_placement(fluid_positions, "fluid");
    impl_->x = std::move(fluid_positions);
    impl_->v.assign(impl_->x.size(), VecD<D>::Zero());
    impl_->pres.assign(impl_->x.size(), 0.0);
    impl_->sync_out();
  } catch (...) {
    delete impl_;
    throw;
  }
}

template <int D>
FluidSolver<D>::~FluidSolver() {
  delete impl_;
}

template <int D>
FluidSolver<D>::FluidSolver(FluidSolver&& o) noexcept : impl_(o.impl_) {
  o.impl_ = nullptr;
}

template <int D>
FluidSolver<D>& FluidSolver<D>::operator=(FluidSolver&& o) noexcept {
  std::swap(impl_, o.impl_);
  return *this;
}

template <int D>
void FluidSolver<D>::advance_to(double t) {
  Impl& s = *impl_;
  if (!std::isfinite(t) || t < s.t)
    throw Error("fluid: advance_to(" + format_number(t) + ") is before the current time " + format_number(s.t) +
                " s or not finite");
  const Clock::time_point t0 = Clock::now();
  while (s.t < t) {
    const double dt = s.choose_dt(t - s.t);
    s.step(dt);
    if (t - s.t < 1e-12 * std::max(1.0, std::abs(t))) s.t = t;
  }
  s.t = t;
  s.sync_out();
  s.stats.seconds_total += seconds_since(t0);
}

template <int D>
double FluidSolver<D>::time() const {
  return impl_->t;
}
template <int D>
const FluidParams<D>& FluidSolver<D>::params() const {
  return impl_->p;
}
template <int D>
const FluidParticles<D>& FluidSolver<D>::particles() const {
  return impl_->out;
}
template <int D>
const FluidStats& FluidSolver<D>::stats() const {
  return impl_->stats;
}

template <int D>
void FluidSolver<D>::restore(double time, const std::vector<VecD<D>>& positions,
                             const std::vector<VecD<D>>& velocities) {
  Impl& s = *impl_;
  if (!std::isfinite(time)) throw Error("fluid restore: time is not finite");
  if (positions.size() != velocities.size())
    throw Error("fluid restore: " + std::to_string(positions.size()) + " positions but " +
                std::to_string(velocities.size()) + " velocities");
  for (size_t i = 0; i < velocities.size(); ++i)
    if (!velocities[i].allFinite())
      throw Error("fluid restore: velocity of particle " + std::to_string(i) + " is not finite");
  s.check_placement(positions, "fluid restore");
  s.t = time;
  s.x = positions;
  s.v = velocities;
  s.pres.assign(positions.size(), 0.0);
  s.rho.assign(positions.size(), s.p.density);
  s.density_fresh = false;  // recomputed from the positions at the next step
  s.lists_valid = false;
  s.sync_out();
}

template <int D>
void FluidSolver<D>::restore(double time, const std::vector<VecD<D>>& positions,
                             const std::vector<VecD<D>>& velocities, const std::vector<double>& densities) {
  if (densities.size() != positions.size())
    throw Error("fluid restore: " + std::to_string(positions.size()) + " positions but " +
                std::to_string(densities.size()) + " densities");
  for (size_t i = 0; i < densities.size(); ++i)
    if (!(densities[i] > 0.0) || !std::isfinite(densities[i]))
      throw Error("fluid restore: density of particle " + std::to_string(i) + " is " +
                  format_number(densities[i]) + ", not positive and finite");
  restore(time, positions, velocities);
  Impl& s = *impl_;
  s.rho = densities;
  // The periodic projection's density is the summation, recomputed at
  // every step; the weakly compressible one continues from this.
  s.density_fresh = !s.p.periodic;
  s.sync_out();
}

template <int D>
double FluidSolver<D>::automatic_sound_speed(const FluidParams<D>& params,
                                             const std::vector<VecD<D>>& fluid_positions) {
  return 10.0 * automatic_speed<D>(params, fluid_positions);
}

template <int D>
double FluidSolver<D>::sound_speed() const {
  return impl_->c0;
}

template <int D>
double FluidSolver<D>::cfl_limit() {
  // Measured with the weakly compressible step (dt <= cfl h / (c0 + v)):
  // the 2D dam break at a/20 with cfl 0.5 gives the same front as with 0.25
  // (largest difference from Martin and Moyce 18.93% against 18.93%, Z
  // within 0.01 at every T), in half the steps. Higher values were not
  // measured.
  return 0.5;
}

template <int D>
std::vector<VecD<D>> sample_fluid_region(const FluidParams<D>& params,
                                         const std::function<bool(const VecD<D>&)>& inside) {
  const double h = params.spacing;
  if (!(h > 0.0) || !std::isfinite(h))
    throw Error("fluid: FluidParams.spacing must be positive and finite, got " + format_number(h));
  std::array<int, D> n, idx{};
  size_t total = 1;
  for (int k = 0; k < D; ++k) {
    const double L = params.domain_hi[k] - params.domain_lo[k];
    if (!(L > 0.0) || !std::isfinite(L)) throw Error("fluid: FluidParams.domain_hi must exceed domain_lo");
    n[k] = int(std::floor(L / h + 1e-9));
    if (n[k] <= 0) return {};
    total *= size_t(n[k]);
  }
  if (total > (size_t(1) << 31))
    throw Error("fluid: FluidParams.spacing " + format_number(h) + " gives " + std::to_string(total) +
                " lattice cells, more than 2^31");
  std::vector<VecD<D>> out;
  while (true) {
    VecD<D> q;
    for (int k = 0; k < D; ++k) q[k] = params.domain_lo[k] + (idx[k] + 0.5) * h;
    bool ok = inside(q);
    for (size_t o = 0; ok && o < params.obstacles.size(); ++o)
      ok = params.obstacles[o].distance(q) >= 0.5 * h * (1.0 - 1e-9);
    if (ok) out.push_back(q);
    int k = 0;
    while (k < D && ++idx[k] >= n[k]) idx[k++] = 0;
    if (k == D) break;
  }
  return out;
}

// These also instantiate the members of FluidSolver<D>::Impl defined here
// (init, sync_out); the other files instantiate their own.
template class FluidSolver<2>;
template class FluidSolver<3>;
template std::vector<VecD<2>> sample_fluid_region(const FluidParams<2>&, const std::function<bool(const VecD<2>&)>&);
template std::vector<VecD<3>> sample_fluid_region(const FluidParams<3>&, const std::function<bool(const VecD<3>&)>&);

}  // namespace pbls
