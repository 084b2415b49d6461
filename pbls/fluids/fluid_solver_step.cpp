// The particle fluid's time step (fluid_solver_impl.h; docs/fluids.md
// sec. 3): the step's size (the acoustic CFL bound, the body-force and
// viscous bounds, landing on the target time) and the weakly compressible
// step with walls and a free surface: Tait's equation of state, the
// symmetric pressure force with Monaghan's artificial viscosity and the
// Morris viscosity, the continuity equation with delta-SPH diffusion, XSPH,
// symplectic Euler, then the walls' safety net, the non-finite check and
// the removal of particles that left through an open face. The periodic
// box's step branches to fluid_solver_periodic.cpp.
#include "fluid_solver_impl.h"

#include "pbls/base/timing.h"

#include <algorithm>
#include <chrono>
#include <cmath>

namespace pbls {

using namespace fluid_detail;

namespace {

/// delta of delta-SPH (Molteni and Colagrossi 2009; Antuono et al. 2010
/// recommend 0.1): the density diffusion's strength.
constexpr double kDelta = 0.1;

}  // namespace

template <int D>
double FluidSolver<D>::Impl::choose_dt(double remaining) const {
  double vmax = 0.0;
  for (const VecD<D>& w : v) vmax = std::max(vmax, w.norm());
  // The acoustic CFL bound of weakly compressible SPH (sec. 3): a signal
  // crosses at most cfl spacings per step, at the sound speed plus the
  // flow speed.
  // The periodic box's projection has no sound speed: dt <= cfl h / v_max.
  double dt = p.max_dt;
  if (c0 + vmax > 0.0 && !(p.periodic && vmax == 0.0))
    dt = std::min(dt, p.cfl * h / ((p.periodic ? 0.0 : c0) + vmax));
  // Two more bounds of explicit SPH: the body force, dt <= 0.25 sqrt(h /
  // |g|), and the explicit viscosity, dt <= 0.125 h^2 / nu.
  const double g = p.gravity.norm();
  if (g > 0.0) dt = std::min(dt, 0.25 * std::sqrt(h / g));
  if (p.viscosity > 0.0) dt = std::min(dt, 0.125 * h * h / (p.viscosity * visc_scale));
  // Land on the target: one step if it fits, two equal ones if the
  // remainder would be a sliver.
  if (remaining <= dt * (1.0 + 1e-12)) return remaining;
  if (remaining < 2.0 * dt) return 0.5 * remaining;
  return dt;
}

template <int D>
void FluidSolver<D>::Impl::step(double dt) {
  const Clock::time_point t0 = Clock::now();
  emit_inflows();
  if (p.periodic) periodic_remesh();  // sec. 5: every step starts on the lattice
  sort_and_search();
  const Clock::time_point t1 = Clock::now();
  const size_t n = x.size();
  const double rho0 = p.density;
  const double eta2 = 0.01 * h * h;
  p_rho2.resize(n);
  pres.resize(n);

  // delta-SPH (Molteni and Colagrossi 2009) with the hydrostatic part
  // taken out (Fourtakis; as DualSPHysics' "DDT"): the diffusion acts on
  // rho - rho_H, rho_H,j - rho_H,i = rho0 g . (x_j - x_i) / c0^2 (Tait
  // linearised: the column's own density gradient is not smoothed away,
  // which would pull a tank at rest off its hydrostatic state).
  const double ddt = 2.0 * kDelta * h * c0;
  int iterations = 0;
  double mean_err = 0.0;
  Clock::time_point t2, t3;
  if (p.periodic) {
    t2 = Clock::now();
    iterations = periodic_projection(dt, mean_err);
    vadv.resize(n);
    t3 = Clock::now();
  } else {
  // Tait's equation of state (Monaghan 1994; Becker and Teschner 2007):
  // p = B ((rho / rho0)^7 - 1), B = rho0 c0^2 / 7, so dp/drho = c0^2 at
  // rho0. Clipped at 0: the summation density of a
  // particle at the free surface is short of rho0 (its support is cut),
  // and p = 0 there is the free-surface condition; a negative pressure
  // would also pull particles together (SPH's tensile instability).
  if (!density_fresh) {
    // The start and a restore without densities: the summation density,
    // raised to rho0 where it is short of it off the periodic case (a
    // particle near the free surface, whose support is cut, is at rest
    // density, not expanded). A column given at rest in its compressed
    // state (fluid_validation.cpp) starts with its hydrostatic pressure.
    // A restore with densities (the scenes' per-frame restore and their
    // resumes) skips this: the density is state (docs/fluids.md sec. 3).
    parallel(n, [&](size_t i) { rho[i] = p.periodic ? rsum[i] : std::max(rsum[i], rho0); });
    density_fresh = true;
  }
  parallel(n, [&](size_t i) {
    const double q = rho[i] / rho0, q2 = q * q, q3 = q2 * q;
    const double pr = tait_B * (q3 * q3 * q - 1.0);
    pres[i] = std::max(0.0, pr);
    p_rho2[i] = pres[i] / (rho[i] * rho[i]);
  });
  // The walls' and obstacles' dummy particles' pressure (sec. 3, item 4).
  boundary_pressure();
  t2 = Clock::now();

  // The accelerations (sec. 3):
  //   a_i = g - grad_scale sum_j m (p_i / rho_i^2 + p_j / rho_j^2) grad W_ij
  //         - sum_j m Pi_ij grad W_ij + nu lap(u)_i,
  // over fluid and wall neighbours for the pressure, fluid ones for the
  // viscous terms (the walls are free-slip). Pi_ij is Monaghan's (1992)
  // artificial viscosity, -alpha h c0 (v_ij . r_ij) / (rhobar_ij (r_ij^2 +
  // eta^2)) for approaching pairs, 0 otherwise: it damps the acoustic
  // noise of the weak compressibility; its shear viscosity is about
  // alpha h c0 / (2 (D + 2)) (sec. 3).
  acc.resize(n);
  vadv.resize(n);
  in_inflow.assign(n, 0);
  const double av = p.artificial_viscosity * h * c0;
  parallel(n, [&](size_t i) {
    VecD<D> ap = VecD<D>::Zero(), lap = VecD<D>::Zero(), pi = VecD<D>::Zero();
    for (uint32_t e = nstart[i]; e < nstart[i + 1]; ++e) {
      const uint32_t j = nidx[e];
      ap -= (p_rho2[i] + p_rho2[j]) * ngrad[e];
      const VecD<D> r = displacement(x[i], x[j]);
      const VecD<D> vij = v[i] - v[j];
      const double r2e = r.squaredNorm() + eta2;
      if (p.viscosity > 0.0) lap += (2.0 / rho[j]) * r.dot(ngrad[e]) / r2e * vij;
      const double vr = vij.dot(r);
      if (vr < 0.0 && av > 0.0) pi -= (-av * vr / (0.5 * (rho[i] + rho[j]) * r2e)) * ngrad[e];
    }
    for (uint32_t e = bstart[i]; e < bstart[i + 1]; ++e) ap -= (p_rho2[i] + brho2[bidx[e]]) * bgrad[e];
    VecD<D> a = p.gravity + (grad_scale * mass) * ap + mass * pi;
    if (p.viscosity > 0.0) a += (p.viscosity * visc_scale * mass) * lap;  // Morris et al. 1997, scaled as in init()
    acc[i] = a;
    VecD<D> vin;
    if (!p.inflows.empty() && inside_active_inflow(x[i], vin)) {
      vadv[i] = vin;
      in_inflow[i] = 1;
    }
  });
  t3 = Clock::now();
  }

  // Symplectic Euler, then the walls' and obstacles' safety net (sec. 3, item 4).
  std::vector<char> keep(n, 1);
  parallel(n, [&](size_t i) { vadv[i] = in_inflow[i] ? vadv[i] : VecD<D>(v[i] + dt * acc[i]); });
  // Continuity with the new velocities (symplectic in (rho, v): with the
  // old ones the acoustic pair rho_t = -rho0 div u, u_t = -c0^2 grad rho /
  // rho0 is forward Euler, which amplifies every acoustic mode by
  // sqrt(1 + (omega dt)^2) per step; measured: the tank at rest reached a
  // 35% pressure error in 0.3 s that way, docs/fluids.md sec. 4):
  //   drho_i/dt = sum_j m (v_i - v_j) . grad W_ij + sum_b m v_i . grad W_ib
  //               + delta-SPH diffusion (over the fluid neighbours).
  drho.resize(n);
  if (!p.periodic)
  parallel(n, [&](size_t i) {
    double cont = 0.0, diff = 0.0;
    for (uint32_t e = nstart[i]; e < nstart[i + 1]; ++e) {
      const uint32_t j = nidx[e];
      const VecD<D> r = displacement(x[i], x[j]);
      const double rg = -r.dot(ngrad[e]);  // (x_j - x_i) . grad_i W_ij >= 0
      cont += (vadv[i] - vadv[j]).dot(ngrad[e]);
      diff += (rho[j] - rho[i] + rho0 * p.gravity.dot(r) / (c0 * c0)) * rg / ((r.squaredNorm() + eta2) * rho[j]);
    }
    for (uint32_t e = bstart[i]; e < bstart[i + 1]; ++e) cont += vadv[i].dot(bgrad[e]);  // the wall at rest
    drho[i] = mass * (cont + ddt * diff);
  });
  if (p.periodic) {
    rho = rsum;  // the projection's density is the summation
  } else {
    parallel(n, [&](size_t i) { rho[i] += dt * drho[i]; });
    for (size_t i = 0; i < n; ++i) {
      mean_err = std::max(mean_err, rho[i] / rho0 - 1.0);
      stats.max_compression = std::max(stats.max_compression, rho[i] / rho0 - 1.0);
      stats.max_expansion = std::max(stats.max_expansion, 1.0 - rho[i] / rho0);
    }
  }
  parallel(n, [&](size_t i) {
    v[i] = vadv[i];
    if (p.xsph > 0.0 && !in_inflow[i]) {
      // XSPH (Monaghan 1989): v_i += eps sum_j 2 m / (rho_i + rho_j)
      // (v_j - v_i) W_ij, a velocity filter that damps the particles'
      // relative jitter (sec. 3).
      VecD<D> dv = VecD<D>::Zero();
      for (uint32_t e = nstart[i]; e < nstart[i + 1]; ++e) {
        const uint32_t j = nidx[e];
        dv += (2.0 * mass / (rho[i] + rho[j]) * ker.W(displacement(x[i], x[j]).norm())) * (vadv[j] - vadv[i]);
      }
      v[i] += p.xsph * dv;
    }
    x[i] += dt * v[i];
    if (p.periodic) {
      for (int k = 0; k < D; ++k) {
        const double L = p.domain_hi[k] - p.domain_lo[k];
        x[i][k] -= L * std::floor((x[i][k] - p.domain_lo[k]) / L);
        if (x[i][k] >= p.domain_hi[k]) x[i][k] = p.domain_lo[k];
      }
      return;
    }
    wall_net(i, keep[i]);
  });
  t += dt;
  check_finite();
  size_t m = 0;
  for (size_t i = 0; i < n; ++i)
    if (keep[i]) {
      x[m] = x[i];
      v[m] = v[i];
      pres[m] = pres[i];
      rho[m] = rho[i];
      ++m;
    }
  stats.removed += n - m;
  if (m != n) lists_valid = false;
  x.resize(m);
  v.resize(m);
  pres.resize(m);
  rho.resize(m);

  ++stats.steps;
  stats.last_dt = dt;
  stats.iterations += size_t(iterations);
  stats.last_iterations = iterations;
  stats.last_density_error = mean_err;
  double vmax = 0.0;
  for (const VecD<D>& w : v) vmax = std::max(vmax, w.norm());
  stats.max_speed = vmax;
  stats.seconds_neighbors += std::chrono::duration<double>(t1 - t0).count();
  stats.seconds_assembly += std::chrono::duration<double>(t2 - t1).count();
  stats.seconds_solve += std::chrono::duration<double>(t3 - t2).count();
}

template double FluidSolver<2>::Impl::choose_dt(double) const;
template void FluidSolver<2>::Impl::step(double);
template double FluidSolver<3>::Impl::choose_dt(double) const;
template void FluidSolver<3>::Impl::step(double);

}  // namespace pbls
