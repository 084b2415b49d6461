// The particle fluid in a periodic box (fluid_solver_impl.h; docs/fluids.md
// sec. 3, end, and sec. 5, the Taylor-Green vortex): every step starts with
// the particles remeshed onto the lattice with M4', then an incremental
// pressure projection (ISPH) whose Poisson equation is solved by conjugate
// gradients with serial dot products (the same result for any thread count).
#include "fluid_solver_impl.h"

#include "pbls/base/error.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace pbls {

using namespace fluid_detail;

/// M4' (Monaghan 1985): the interpolating B-spline kernel of remeshed
/// particle methods, exact for quadratics (third-order interpolation) with
/// a support of 2 spacings; sum_i M4'(s - i) = 1 for every s, so a remesh
/// conserves momentum exactly.
template <int D>
double FluidSolver<D>::Impl::m4prime(double s) {
  s = std::abs(s);
  if (s < 1.0) return 1.0 - 2.5 * s * s + 1.5 * s * s * s;
  if (s < 2.0) return 0.5 * (2.0 - s) * (2.0 - s) * (1.0 - s);
  return 0.0;
}

/// Remeshing (Koumoutsakos 1997; Chaniotis, Poulikakos and Koumoutsakos
/// 2002 for SPH): the particles' velocity and pressure are interpolated
/// with M4' onto the lattice of `spacing` (cell centres of the box) and the
/// lattice nodes become the particles. Each node gathers from the 3^D
/// cells around it (cells are at least H = 2 spacings wide, the M4'
/// support per axis), so the result does not depend on the thread count.
/// Why (docs/fluids.md sec. 5): left Lagrangian, the particles of the
/// Taylor-Green vortex are stretched by the flow's hyperbolic points into
/// an anisotropic arrangement (the SPH density sum off by 20% at t = 0.18
/// at 32^2 and 64^2, the velocity off by 21%), a disorder in units of h
/// that no refinement removes; on the lattice every operator is the
/// calibrated, symmetric one, exact for quadratics.
template <int D>
void FluidSolver<D>::Impl::periodic_remesh() {
  const size_t n = x.size();
  std::vector<uint32_t> start;
  const std::vector<uint32_t> perm = sort_by_cell(x, start);
  std::vector<VecD<D>> xs(n), vs(n);
  std::vector<double> ps(n);
  for (size_t i = 0; i < n; ++i) xs[i] = x[perm[i]], vs[i] = v[perm[i]], ps[i] = pres[perm[i]];
  std::array<int, D> cells;
  size_t m = 1;
  for (int k = 0; k < D; ++k) {
    cells[k] = int(std::llround((p.domain_hi[k] - p.domain_lo[k]) / h));
    m *= size_t(cells[k]);
  }
  std::vector<VecD<D>> xn(m), vn(m);
  std::vector<double> pn(m);
  parallel(m, [&](size_t node) {
    VecD<D> q;
    size_t rest = node;
    for (int k = 0; k < D; ++k) {
      q[k] = p.domain_lo[k] + (double(rest % size_t(cells[k])) + 0.5) * h;
      rest /= size_t(cells[k]);
    }
    const std::array<int, D> c = cell_of(q);
    std::array<int, D> o;
    o.fill(-1);
    VecD<D> u = VecD<D>::Zero();
    double pr = 0.0;
    while (true) {
      std::array<int, D> nc;
      for (int k = 0; k < D; ++k) nc[k] = (c[k] + o[k] + dims[k]) % dims[k];
      const size_t id = cell_id(nc);
      for (uint32_t j = start[id]; j < start[id + 1]; ++j) {
        const VecD<D> r = displacement(q, xs[j]);
        double w = 1.0;
        for (int k = 0; k < D && w != 0.0; ++k) w *= m4prime(r[k] / h);
        if (w != 0.0) u += w * vs[j], pr += w * ps[j];
      }
      int k = 0;
      while (k < D && ++o[k] > 1) o[k++] = -1;
      if (k == D) break;
    }
    xn[node] = q;
    vn[node] = u;
    pn[node] = pr;
  });
  x.swap(xn);
  v.swap(vn);
  pres.swap(pn);
  rho.assign(m, p.density);
  lists_valid = false;
}

/// The periodic box's step (docs/fluids.md sec. 5): an incremental
/// pressure projection (ISPH, Cummins and Rudman 1999; the incremental form
/// of Goda 1979) on the lattice the remesh put the particles on. Fills acc
/// with the viscous and pressure accelerations; returns the CG iterations.
///   v* = v^n + dt (nu lap v^n - grad p^n / rho0)
///   lap phi = rho0 div v* / dt,  v^n+1 = v* - dt grad phi / rho0,
///   p^n+1 = p^n + phi.
/// Projecting the increment phi = O(dt) instead of the whole pressure
/// loses dt^2 |grad phi|^2 of kinetic energy per step instead of dt^2
/// |grad p|^2 (measured: 1.25% -> 1.15% at 32^2, dt = 4e-3). The step is
/// still first order in dt: the divergence each projection removes is the
/// one the previous step's motion made, so the pressure lags by one step
/// (measured self-convergence order 0.98 to 0.99, sec. 5).
template <int D>
int FluidSolver<D>::Impl::periodic_projection(double dt, double& mean_err) {
  const size_t n = x.size();
  const double rho0 = p.density;
  const double eta2 = 0.01 * h * h;
  // The symmetric SPH pressure gradient, divided by its lattice moment
  // (grad_scale: exact for linear p on the lattice, init()):
  //   grad p_i / rho0 = grad_scale sum_j m (p_i + p_j) / rho0^2 grad_i W_ij;
  // it is minus the adjoint of the divergence below, so the projection
  // never adds kinetic energy (the test "projection is idempotent").
  auto pressure_gradient = [&](const std::vector<double>& q, size_t i) {
    VecD<D> g = VecD<D>::Zero();
    for (uint32_t e = nstart[i]; e < nstart[i + 1]; ++e) g += (q[i] + q[nidx[e]]) * ngrad[e];
    return VecD<D>((grad_scale * mass / (rho0 * rho0)) * g);
  };
  std::vector<VecD<D>> vstar(n);
  std::vector<double> aii(n), lapc(nidx.size()), src(n);
  in_inflow.assign(n, 0);
  parallel(n, [&](size_t i) {
    // Morris et al. 1997: nu lap(u)_i = sum_j 2 nu V_j (r_ij . grad W_ij)
    // / (r_ij^2 + eta^2) (u_i - u_j), scaled by visc_scale (exact for
    // quadratics on the lattice, init(): without it the viscosity is off
    // by a fixed ratio that no refinement removes).
    VecD<D> lap = VecD<D>::Zero();
    for (uint32_t e = nstart[i]; e < nstart[i + 1]; ++e) {
      const uint32_t j = nidx[e];
      const VecD<D> r = displacement(x[i], x[j]);
      lap += (2.0 * mass / rsum[j]) * r.dot(ngrad[e]) / (r.squaredNorm() + eta2) * (v[i] - v[j]);
    }
    vstar[i] = v[i] + dt * (p.gravity + p.viscosity * visc_scale * lap - pressure_gradient(pres, i));
  });
  // The pressure Poisson equation lap phi_i = rho0 div v*_i / dt with the
  // Laplacian of Cummins and Rudman / Morris:
  //   lap phi_i = -sum_j c_ij (phi_i - phi_j),
  //   c_ij = visc_scale 2 V_j (-(r_ij . grad W_ij)) / (r_ij^2 + eta^2) >= 0,
  // V_j = m / rho0: symmetric, an M-matrix (no checkerboard mode: the
  // composed div(grad) of IISPH, tried first, has one; sec. 4), rows
  // summing to 0. The divergence is the SPH difference form divided by its
  // lattice moment: div u_i = -grad_scale sum_j V_j (u_i - u_j) . grad_i W_ij.
  parallel(n, [&](size_t i) {
    double diag = 0.0, div = 0.0;
    for (uint32_t e = nstart[i]; e < nstart[i + 1]; ++e) {
      const uint32_t j = nidx[e];
      const VecD<D> r = displacement(x[i], x[j]);
      const double c = visc_scale * 2.0 * mass / rho0 * -r.dot(ngrad[e]) / (r.squaredNorm() + eta2);
      lapc[e] = c;
      diag += c;
      div -= (vstar[i] - vstar[j]).dot(ngrad[e]);
    }
    aii[i] = diag;
    src[i] = rho0 * (grad_scale * mass / rho0) * div / dt;
  });
  // A periodic box cannot change its volume: the mean of the source is
  // outside the range of the Laplacian (whose rows sum to zero); phi is
  // fixed up to a constant, its mean set to 0 below.
  double mean = 0.0;
  for (size_t i = 0; i < n; ++i) mean += src[i];
  mean /= double(std::max<size_t>(n, 1));
  for (size_t i = 0; i < n; ++i) src[i] -= mean;
  // Conjugate gradients with a Jacobi preconditioner on A phi = -src,
  // A u_i = sum_j c_ij (u_i - u_j) (symmetric positive semi-definite, the
  // source in its range), from phi = 0. Dot products are summed serially,
  // so the result is the same for any thread count. It stops at a
  // relative residual of 0.1 density_tolerance: an absolute test in
  // density units (residual dt^2 / rho0, as the walls' solver had) loosens
  // as dt shrinks and stopped after one iteration at dt = 1e-3, 64^2,
  // which spoiled the dt study.
  std::vector<double> phi(n, 0.0), rvec(n), z(n), dir(n), Ad(n);
  auto apply = [&](const std::vector<double>& u, std::vector<double>& out_) {
    parallel(n, [&](size_t i) {
      double sum = aii[i] * u[i];
      for (uint32_t e = nstart[i]; e < nstart[i + 1]; ++e) sum -= lapc[e] * u[nidx[e]];
      out_[i] = sum;
    });
  };
  auto dot = [&](const std::vector<double>& u, const std::vector<double>& w) {
    double sum = 0.0;
    for (size_t i = 0; i < n; ++i) sum += u[i] * w[i];
    return sum;
  };
  for (size_t i = 0; i < n; ++i) {
    rvec[i] = -src[i];
    z[i] = aii[i] > 0.0 ? rvec[i] / aii[i] : rvec[i];
  }
  dir = z;
  double rz = dot(rvec, z);
  const double b2 = dot(rvec, rvec), tol = 0.1 * p.density_tolerance;
  int it = 0;
  bool converged = false;
  for (it = 0; it <= p.max_iterations; ++it) {
    const double r2 = dot(rvec, rvec);
    mean_err = b2 > 0.0 ? std::sqrt(r2 / b2) : 0.0;  // FluidStats: the relative residual
    if (r2 <= tol * tol * b2) {
      converged = true;
      break;
    }
    if (it == p.max_iterations) break;
    apply(dir, Ad);
    const double dAd = dot(dir, Ad);
    if (!(dAd > 0.0)) break;
    const double alpha = rz / dAd;
    for (size_t i = 0; i < n; ++i) {
      phi[i] += alpha * dir[i];
      rvec[i] -= alpha * Ad[i];
      z[i] = aii[i] > 0.0 ? rvec[i] / aii[i] : rvec[i];
    }
    const double rz2 = dot(rvec, z);
    if (!(rz > 0.0) || !std::isfinite(rz2)) break;
    const double beta = rz2 / rz;
    rz = rz2;
    for (size_t i = 0; i < n; ++i) dir[i] = z[i] + beta * dir[i];
  }
  // A solve that does not converge is an error, not a silently wrong
  // step: before the remesh the 64^2 vortex's particles clumped (SPH
  // density up to 1.6 rho0), CG ran out of iterations, the speed grew
  // fourfold per step, and the CFL step shrank towards 0 (the benchmark
  // that never printed).
  if (!converged)
    throw Error("fluid: the periodic pressure solve did not converge at t = " + format_number(t) + " s (step " +
                std::to_string(stats.steps + 1) + "): relative residual " + format_number(mean_err) + " after " +
                std::to_string(it) + " iterations (FluidParams.max_iterations " +
                std::to_string(p.max_iterations) + ", density_tolerance " + format_number(p.density_tolerance) +
                ")");
  double pmean = 0.0;
  for (size_t i = 0; i < n; ++i) pmean += phi[i];
  pmean /= double(std::max<size_t>(n, 1));
  for (size_t i = 0; i < n; ++i) phi[i] -= pmean;
  acc.resize(n);
  parallel(n, [&](size_t i) { acc[i] = (vstar[i] - v[i]) / dt - pressure_gradient(phi, i); });
  for (size_t i = 0; i < n; ++i) pres[i] += phi[i];
  return it;
}

template double FluidSolver<2>::Impl::m4prime(double);
template void FluidSolver<2>::Impl::periodic_remesh();
template int FluidSolver<2>::Impl::periodic_projection(double, double&);
template double FluidSolver<3>::Impl::m4prime(double);
template void FluidSolver<3>::Impl::periodic_remesh();
template int FluidSolver<3>::Impl::periodic_projection(double, double&);

}  // namespace pbls
