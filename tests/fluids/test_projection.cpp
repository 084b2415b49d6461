// Approximate projection (thesis sec. 7.7.1, 7.7.5) on the periodic
// Taylor-Green vortex with a gradient added: the projection should remove
// the gradient and leave the divergence-free vortex.
#include "pbls/base/error.h"
#include "pbls/fluids/poisson.h"
#include "pbls/fluids/stepper.h"

#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <tuple>

using namespace pbls;

namespace {

constexpr double kPi = std::numbers::pi;
using V2 = VecD<2>;
using I2 = Eigen::Matrix<int, 2, 1>;

struct Result {
  double max_error = 0.0;  // max |u - u_tg| over points and components
  double div_before = 0.0, div_after = 0.0;
  double perturbation = 0.0;  // max |grad phi|, to compare with the error
};

// u_tg = (sin 2pi x cos 2pi y, -cos 2pi x sin 2pi y) is divergence free;
// grad phi with phi = sin(2pi x) cos(4pi y) / (2 pi) is curl free, so the
// exact projection of u_tg + grad phi is u_tg.
Result project_taylor_green(int n, bool perturb = true) {
  const double h = 1.0 / n;
  const std::vector<V2> pts = jittered_lattice<2>(V2::Zero(), h, I2(n, n), 0.3, 3, true, true);
  std::array<std::vector<double>, 2> v, tg;
  Result r;
  for (const V2& x : pts) {
    const double sx = std::sin(2 * kPi * x[0]), cx = std::cos(2 * kPi * x[0]);
    const double sy = std::sin(2 * kPi * x[1]), cy = std::cos(2 * kPi * x[1]);
    tg[0].push_back(sx * cy);
    tg[1].push_back(-cx * sy);
    const double gx = cx * std::cos(4 * kPi * x[1]), gy = -2.0 * sx * std::sin(4 * kPi * x[1]);
    r.perturbation = std::max({r.perturbation, std::abs(gx), std::abs(gy)});
    v[0].push_back(tg[0].back() + (perturb ? gx : 0.0));
    v[1].push_back(tg[1].back() + (perturb ? gy : 0.0));
  }
  MlsOperatorParams<2> mp;
  mp.radius = 2.5 * h;
  mp.periodic = true;
  ProjectionStats st;
  const auto u = project_velocity<2>(pts, v, mp, {}, &st);
  for (int k = 0; k < 2; ++k)
    for (size_t i = 0; i < pts.size(); ++i) r.max_error = std::max(r.max_error, std::abs(u[k][i] - tg[k][i]));
  r.div_before = st.divergence_rms_before;
  r.div_after = st.divergence_rms_after;
  return r;
}

}  // namespace

TEST_CASE("projection: Taylor-Green plus a gradient: the gradient is removed at order >= 1.5, divergence cut 50x at h = 1/64") {
  const Result r16 = project_taylor_green(16), r32 = project_taylor_green(32), r64 = project_taylor_green(64);
  const double o1 = std::log2(r16.max_error / r32.max_error), o2 = std::log2(r32.max_error / r64.max_error);
  MESSAGE("projection max error ", r16.max_error, " ", r32.max_error, " ", r64.max_error, " orders ", o1, " ", o2,
          " (perturbation ", r64.perturbation, ")");
  MESSAGE("divergence rms before/after ", r16.div_before, "/", r16.div_after, " ", r32.div_before, "/",
          r32.div_after, " ", r64.div_before, "/", r64.div_after);
  // Measured (jitter 0.3 h, R = 2.5 h, seed 3): max error 0.415, 0.111,
  // 0.0337 against a perturbation of max 2.0, orders 1.91 and 1.72. The
  // cos(4 pi y) part has only 8 points per wavelength at h = 1/16, so the
  // first step is still pre-asymptotic. 1.5 is the brief's floor and sits
  // under both; a projection that did not subtract the gradient (or
  // subtracted a first-order one) fails it.
  CHECK(o1 >= 1.5);
  CHECK(o2 >= 1.5);
  CHECK(r64.max_error < 0.02 * r64.perturbation);  // measured 1.7%
  // RMS MLS divergence before / after, measured 13.5/2.54, 15.1/0.748,
  // 15.6/0.215: factors 5.3, 20 and 72. The projection is approximate
  // (L is not D G), so the divergence left is (L - D G) p = O(h^1.8) p: the
  // factor grows about 3.5x per halving of h.
  CHECK(r16.div_before / r16.div_after > 4.0);
  CHECK(r64.div_before / r64.div_after > 50.0);
  CHECK((r64.div_before / r64.div_after) / (r16.div_before / r16.div_after) > 8.0);
}

TEST_CASE("projection: a field that is already divergence free is left nearly unchanged") {
  const Result r = project_taylor_green(32, false);
  MESSAGE("unperturbed: max change ", r.max_error, " divergence ", r.div_before, " -> ", r.div_after);
  // Measured 5.1e-4: the pressure solves to the MLS divergence of u_tg,
  // which is only the O(h^2) truncation error (8e-3 RMS against 15 above).
  CHECK(r.max_error < 2e-3);
}

TEST_CASE("projection: bad input") {
  const std::vector<V2> pts = jittered_lattice<2>(V2::Zero(), 0.125, I2(8, 8), 0.3, 3, true, true);
  std::array<std::vector<double>, 2> v{std::vector<double>(pts.size(), 0.0), std::vector<double>(pts.size(), 0.0)};
  MlsOperatorParams<2> mp;
  mp.radius = 0.3;
  CHECK_THROWS_WITH_AS(project_velocity<2>(pts, v, mp), doctest::Contains("only periodic"), Error);
  mp.periodic = true;
  v[1][17] = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH_AS(project_velocity<2>(pts, v, mp), doctest::Contains("velocity at point 17"), Error);
}

struct Decay {
  double rate = 0.0, exact_rate = 0.0, worst_div = 0.0;
};
Decay taylor_green_decay(int n, double dt, int steps, double radius) {
  // The library's stepper (stepper.h) on the periodic unit box, velocity
  // carried by the points, so advection adds no dissipation:
  //   u* = u + dt nu L u          viscosity, explicit (dt nu |L| ~ 0.01 * 0.01 * 1e4: stable)
  //   u  = project(u*)            sec. 7.7.1, eq. 7.11 to 7.13 (periodic_projection_step)
  //   x  = x + dt u, wrapped into the box (PeriodicBoundary)
  // u_tg = (sin kx cos ky, -cos kx sin ky), k = 2 pi, solves Navier-Stokes
  // with lap u = -2 k^2 u, so |u| decays as exp(-2 nu k^2 t) and the kinetic
  // energy as exp(-4 nu k^2 t). The mean of |u|^2 over the points stands
  // for the energy integral: the flow is incompressible, so the points stay
  // evenly spread.
  const double h = 1.0 / n, nu = 0.01, k = 2 * kPi;
  FluidParticles<2> f =
      make_fluid_particles<2>(jittered_lattice<2>(V2::Zero(), h, I2(n, n), 0.3, 5, true, true), 1.0, radius * h);
  for (size_t i = 0; i < f.size(); ++i) {
    const V2& x = f.position[i];
    f.set_velocity(i, V2(std::sin(k * x[0]) * std::cos(k * x[1]), -std::cos(k * x[0]) * std::sin(k * x[1])));
  }
  auto energy = [&] {
    double e = 0.0;
    for (size_t i = 0; i < f.size(); ++i) e += 0.5 * f.velocity_of(i).squaredNorm();
    return e / double(f.size());
  };
  FluidStepParams<2> sp;
  sp.dt = dt;
  sp.viscosity = nu;
  sp.mls.radius = radius * h;
  sp.mls.periodic = true;
  // BiCGSTAB: the bordered periodic system's dense row and column make
  // SparseLU fill in (0.4 s at n = 64 against 0.2 s).
  SolverParams solver;
  solver.method = SolverParams::Method::BiCGSTAB;
  solver.tolerance = 1e-10;
  const PeriodicBoundary<2> box(sp.mls.box);
  const PressureStep<2> project = periodic_projection_step<2>(sp.mls, solver);
  double worst_div = 0.0;
  const double e0 = energy();
  for (int s = 0; s < steps; ++s) {
    // The divergence left by the projection, measured on the projected
    // velocity at the positions it was projected at (before the move).
    const PressureStep<2> measured = [&](FluidParticles<2>& g, const StepContext<2>& ctx) {
      project(g, ctx);
      const MlsOperators<2> ops = build_mls_operators<2>(g.position, sp.mls);
      double d2 = 0.0;
      for (double d : mls_divergence<2>(ops, g.velocity)) d2 += d * d;
      worst_div = std::max(worst_div, std::sqrt(d2 / double(g.size())));
    };
    fluid_step<2>(f, sp, measured, &box);
  }
  const double t = steps * dt, e1 = energy();
  return {-std::log(e1 / e0) / t, 4 * nu * k * k, worst_div};
}

TEST_CASE("projection: viscous Taylor-Green on moving points decays at the analytic rate, first order in dt") {
  // Up to t = 0.1 only: the vortex's strain (rate k = 2 pi at its
  // stagnation points) stretches the point spacing by exp(k t) along one
  // axis. At t = 0.2 (dt = 0.005, R = 2.5 h) a point was left with 9
  // neighbours (< 12) and the fit failed: longer runs need particle
  // shifting or adaptive radii (docs/method.md sec. 5). R = 3 h leaves margin.
  // Measured at n = 32: energy decay rate 1.7236 (dt = 0.01), 1.6397
  // (0.005), 1.5928 (0.0025) against 4 nu k^2 = 1.5791: errors 9.1%, 3.8%,
  // 0.9%, shrinking 2.4x and 4.4x per halving (first order or better: the
  // forward Euler point motion). At n = 64, dt = 0.0025: 1.6125 (2.1%).
  const Decay a = taylor_green_decay(32, 0.01, 10, 3.0), b = taylor_green_decay(32, 0.005, 20, 3.0);
  MESSAGE("decay rate ", a.rate, " (dt 0.01), ", b.rate, " (dt 0.005) vs ", b.exact_rate, "; divergence rms <= ",
          a.worst_div, ", ", b.worst_div);
  CHECK(std::abs(b.rate - b.exact_rate) < 0.06 * b.exact_rate);
  CHECK(std::abs(a.rate - a.exact_rate) > 1.8 * std::abs(b.rate - b.exact_rate));
  // Against 15 for the perturbed field above: the steps stay projected.
  CHECK(b.worst_div < 0.05);
}
