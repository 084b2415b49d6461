// The particle fluid (pbls/fluids/fluid_solver.h, docs/fluids.md): bad
// input, the Taylor-Green vortex's energy decay against exp(-4 nu k^2 t), a
// hydrostatic tank for 10 s, Martin and Moyce's dam break in 2D and 3D, a 3D
// dam break sloshing against the far wall (energy, density, time step), and
// bit-identity over thread counts and restores.
#include "pbls/fluids/fluid_validation.h"

#include "pbls/base/error.h"

#include <doctest/doctest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

using namespace pbls;

namespace {

FluidParams<2> tank() {
  FluidParams<2> p;
  p.spacing = 0.05;
  p.domain_hi = VecD<2>(1.0, 1.0);
  p.gravity = VecD<2>(0.0, -9.81);
  return p;
}

std::vector<VecD<2>> column(const FluidParams<2>& p) {
  return sample_fluid_region<2>(p, [](const VecD<2>& x) { return x[0] < 0.3 && x[1] < 0.5; });
}

std::string error_of(const FluidParams<2>& p, std::vector<VecD<2>> pos) {
  try {
    FluidSolver<2> s(p, std::move(pos));
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("fluid solver: bad parameters name the field") {
  const FluidParams<2> good = tank();
  const auto pos = column(good);
  REQUIRE(error_of(good, pos).empty());
  auto with = [&](auto edit) {
    FluidParams<2> p = good;
    edit(p);
    return error_of(p, pos);
  };
  CHECK(with([](auto& p) { p.spacing = 0.0; }).find("FluidParams.spacing") != std::string::npos);
  CHECK(with([](auto& p) { p.spacing = -0.1; }).find("FluidParams.spacing") != std::string::npos);
  CHECK(with([](auto& p) { p.density = 0.0; }).find("FluidParams.density") != std::string::npos);
  CHECK(with([](auto& p) { p.density = -1.0; }).find("FluidParams.density") != std::string::npos);
  CHECK(with([](auto& p) { p.cfl = FluidSolver<2>::cfl_limit() * 1.01; }).find("FluidParams.cfl") !=
        std::string::npos);
  CHECK(with([](auto& p) { p.max_dt = 0.0; }).find("FluidParams.max_dt") != std::string::npos);
  CHECK(with([](auto& p) { p.viscosity = std::nan(""); }).find("FluidParams.viscosity") != std::string::npos);
  CHECK(with([](auto& p) { p.sound_speed = -1.0; }).find("FluidParams.sound_speed") != std::string::npos);
  CHECK(with([](auto& p) { p.artificial_viscosity = 2.0; }).find("FluidParams.artificial_viscosity") !=
        std::string::npos);
  // Nothing sets the speed scale: no gravity, no inflow, no sound speed.
  CHECK(with([](auto& p) { p.gravity = VecD<2>::Zero(); }).find("FluidParams.sound_speed must be given") !=
        std::string::npos);
}

TEST_CASE("fluid solver: fluid outside the domain or inside an obstacle names the particle") {
  FluidParams<2> p = tank();
  auto pos = column(p);
  pos[7] = VecD<2>(1.2, 0.5);
  const std::string out = error_of(p, pos);
  CHECK(out.find("fluid particle 7") != std::string::npos);
  CHECK(out.find("outside the domain") != std::string::npos);

  FluidObstacle<2> ball{"sequence.fluid.obstacles[0]", [](const VecD<2>& x) { return (x - VecD<2>(0.1, 0.1)).norm() - 0.08; },
                        {}};
  p.obstacles.push_back(ball);
  pos = column(tank());  // lattice points inside the ball
  const std::string in = error_of(p, pos);
  CHECK(in.find("inside obstacle 0 (sequence.fluid.obstacles[0])") != std::string::npos);
  // sample_fluid_region keeps spacing / 2 away from the obstacle, so its
  // output is accepted.
  CHECK(error_of(p, column(p)).empty());
}

TEST_CASE("fluid solver: a NaN during the run names the particle and the time") {
  // An obstacle whose normal is NaN: the first particle that touches it
  // gets a NaN position.
  FluidParams<2> p = tank();
  p.obstacles.push_back({"floor bump", [](const VecD<2>& x) { return x[1] - 0.1; },
                         [](const VecD<2>&) { return VecD<2>(std::nan(""), 1.0); }});
  FluidSolver<2> s(p, sample_fluid_region<2>(p, [](const VecD<2>& x) { return x[0] < 0.3 && x[1] < 0.4; }));
  std::string msg;
  try {
    s.advance_to(1.0);
  } catch (const Error& e) {
    msg = e.what();
  }
  CHECK(msg.find("of particle ") != std::string::npos);
  CHECK(msg.find("is not finite at t = ") != std::string::npos);
}

// The Taylor-Green vortex (Re = 100, nu = 0.01, k = 2 pi, t = 0.2, E/E0 =
// exp(-4 nu k^2 t) = 0.729). The step is first order in dt and second order
// in h, and the two errors have opposite signs (docs/fluids.md sec. 5), so
// each order is measured with the other error taken out.
TEST_CASE("fluid solver: Taylor-Green vortex, order in h (16, 32, 64 per side)") {
  // The spatial error with the time error removed by Richardson in dt
  // (2 E(dt/2) - E(dt), dt = 1e-3). Theory 2: on the remeshed lattice the
  // Morris Laplacian and the SPH gradient are calibrated exact for
  // quadratics and symmetric, so their error is O((kh)^2), and M4' remeshing
  // is exact for quadratics. Bound 1.5: measured 1.98 and 2.0, and a
  // regression to first order (remeshing dropped, a calibration lost) gives
  // at most 1.0.
  double e[3];
  const int cells[3] = {16, 32, 64};
  for (int k = 0; k < 3; ++k) e[k] = taylor_green_spatial_error(cells[k], 100.0, 0.2, 1e-3);
  INFO("spatial errors " << e[0] << " " << e[1] << " " << e[2]);
  const double o1 = std::log2(std::abs(e[0] / e[1])), o2 = std::log2(std::abs(e[1] / e[2]));
  INFO("orders " << o1 << " " << o2);
  CHECK(o1 > 1.5);
  CHECK(o2 > 1.5);
  // And small: below 1% at 16^2 (measured 0.79%), 0.1% at 64^2 (0.05%).
  CHECK(std::abs(e[0]) < 0.01);
  CHECK(std::abs(e[2]) < 0.001);
}

TEST_CASE("fluid solver: Taylor-Green vortex, order in dt (32 per side)") {
  // Self-convergence: log2 |E(4d) - E(2d)| / |E(2d) - E(d)|, d = 5e-4, free
  // of the spatial error. Theory 1 (the pressure lags one step, symplectic
  // Euler); bound 0.8, measured 0.98. Then the whole error at dt = 5e-4
  // against the analytic decay: below 0.5% (measured 0.02%, where the two
  // errors nearly cancel; 0.13% at 64^2).
  double E[3];
  const double dts[3] = {2e-3, 1e-3, 5e-4};
  TaylorGreenResult last;
  for (int k = 0; k < 3; ++k) {
    last = run_taylor_green(32, 100.0, 0.2, dts[k]);
    E[k] = last.energy_ratio.back();
  }
  const double order = std::log2(std::abs(E[0] - E[1]) / std::abs(E[1] - E[2]));
  INFO("E/E0 " << E[0] << " " << E[1] << " " << E[2] << ", exact " << last.exact_ratio.back() << ", order " << order);
  CHECK(order > 0.8);
  CHECK(order < 2.5);  // not a cancellation of nearly equal runs
  CHECK(last.max_rel_error < 0.005);
  CHECK(E[2] < 0.8);  // it decays at all
  // A fixed dt the solver must cut (here the CFL bound, 0.031 at 16^2)
  // would spoil the study: the harness refuses it.
  CHECK_THROWS_WITH_AS(run_taylor_green(16, 100.0, 0.2, 0.05), doctest::Contains("exceeds the solver's step bound"),
                       Error);
}

TEST_CASE("fluid solver: the periodic projection is idempotent and never adds kinetic energy") {
  // One step of 1e-9 s with nu = 0 from a restore (pressure 0) is the
  // projection P alone: the motion (1e-9 of a spacing) and the remesh back
  // onto the lattice change v by about 1e-9. Field: the Taylor-Green vortex
  // plus a gradient grad psi, psi = 0.05 sin(2 pi x) sin(4 pi y), and a
  // lattice-scale checkerboard of 0.05.
  // - Energy: E(P v) <= E(v) and E(P P v) <= E(P v): the pressure gradient
  //   is minus the adjoint of the divergence and the Morris Laplacian
  //   dominates their composition on the lattice, so no mode gains energy.
  // - Idempotence: the approximate projection (the Laplacian is not div
  //   grad) is not exactly idempotent; |P P v - P v| / |v - P v| is below
  //   5% at 32^2 (measured 1.5%; 4.8% at 16^2) and falls with h at order
  //   > 1 (measured 1.7; the gap between the compact Laplacian and div grad
  //   is O(h^2) on the smooth part). Seen failing: the pressure gradient
  //   taken 2.5 times (E rises 321.7 -> 379.3 -> 489.4).
  auto defect = [](int cells, double& e0, double& e1, double& e2) {
    FluidParams<2> p;
    p.spacing = 1.0 / cells;
    p.periodic = true;
    p.viscosity = 0.0;
    p.density_tolerance = 1e-6;
    p.max_iterations = 2000;
    const auto pos = sample_fluid_region<2>(p, [](const VecD<2>&) { return true; });
    const double k = 2.0 * std::acos(-1.0);
    std::vector<VecD<2>> v(pos.size());
    for (size_t i = 0; i < pos.size(); ++i) {
      const double x = pos[i][0], y = pos[i][1];
      const int parity = (int(std::floor(x * cells)) + int(std::floor(y * cells))) % 2;
      v[i] = VecD<2>(std::sin(k * x) * std::cos(k * y), -std::cos(k * x) * std::sin(k * y)) +
             0.05 * k * VecD<2>(std::cos(k * x) * std::sin(2 * k * y), 2.0 * std::sin(k * x) * std::cos(2 * k * y)) +
             VecD<2>::Constant(parity ? 0.05 : -0.05);
    }
    auto project = [&](const std::vector<VecD<2>>& x0, const std::vector<VecD<2>>& u, std::vector<VecD<2>>& x1) {
      FluidSolver<2> s(p, x0);
      s.restore(0.0, x0, u);
      s.advance_to(1e-9);
      const FluidParticles<2>& f = s.particles();
      std::vector<VecD<2>> out(f.size());
      for (size_t i = 0; i < f.size(); ++i) out[i] = f.velocity_of(i);
      x1 = f.position;
      return out;
    };
    auto energy = [](const std::vector<VecD<2>>& u) {
      double e = 0.0;
      for (const auto& w : u) e += 0.5 * w.squaredNorm();
      return e;
    };
    std::vector<VecD<2>> x1, x2;
    const auto v1 = project(pos, v, x1);
    const auto v2 = project(x1, v1, x2);
    REQUIRE(v1.size() == v.size());
    REQUIRE(v2.size() == v.size());
    double d21 = 0.0, d10 = 0.0;
    for (size_t i = 0; i < v.size(); ++i) {
      d21 += (v2[i] - v1[i]).squaredNorm();
      d10 += (v1[i] - v[i]).squaredNorm();
    }
    e0 = energy(v), e1 = energy(v1), e2 = energy(v2);
    return std::sqrt(d21 / d10);
  };
  double e0, e1, e2, f0, f1, f2;
  const double d16 = defect(16, f0, f1, f2);
  const double d32 = defect(32, e0, e1, e2);
  INFO("idempotence defect " << d16 << " (16^2), " << d32 << " (32^2); E " << e0 << " -> " << e1 << " -> " << e2);
  CHECK(e1 < e0);
  CHECK(e2 <= e1 * (1.0 + 1e-9));
  CHECK(f1 < f0);
  CHECK(f2 <= f1 * (1.0 + 1e-9));
  CHECK(d32 < 0.05);
  CHECK(std::log2(d16 / d32) > 1.0);
}

TEST_CASE("fluid solver: bit-identical for 1 and 2 threads, and after a restore") {
  auto run = [](int threads) {
    tbb::global_control gc(tbb::global_control::max_allowed_parallelism, size_t(threads));
    FluidParams<2> p;
    p.spacing = 1.0 / 24;
    p.periodic = true;
    p.viscosity = 0.01;
    const auto pos = sample_fluid_region<2>(p, [](const VecD<2>&) { return true; });
    std::vector<VecD<2>> vel(pos.size());
    for (size_t i = 0; i < pos.size(); ++i)
      vel[i] = VecD<2>(std::sin(6.283 * pos[i][0]) * std::cos(6.283 * pos[i][1]), 0.3);
    FluidSolver<2> s(p, pos);
    s.restore(0.0, pos, vel);
    s.advance_to(0.05);
    FluidSolver<2> t(p, pos);
    t.restore(0.0, pos, vel);
    t.advance_to(0.05);
    CHECK(s.particles().position == t.particles().position);
    return s.particles().position;
  };
  const auto a = run(1), b = run(2);
  REQUIRE(a.size() == b.size());
  CHECK(a == b);
}

TEST_CASE("fluid solver: a restore with the densities continues the run, without them a column in motion jumps") {
  // A 2D dam break (a = 0.2 m, h = a/10) run to t1 = 0.1 s, then continued
  // to t2 = 0.15 s three ways: straight on; restored from its own state
  // with its densities; restored without them (the summation density,
  // raised to rho0). The restore re-sorts the particles and rebuilds the
  // lists, which changes the order of the sums, so the first two agree to
  // rounding amplified over the 0.05 s (bound 1e-6 of the spacing;
  // measured 3e-16 m); the third has its pressure reset and misses by far
  // more (bound: half a spacing; measured 0.12 m, 6 spacings).
  FluidParams<2> p;
  const double a = 0.2;
  p.spacing = a / 10;
  p.domain_hi = VecD<2>(4.0 * a, 3.0 * a);
  p.gravity = VecD<2>(0.0, -9.81);
  p.viscosity = 1e-6;
  const auto pos = sample_fluid_region<2>(p, [&](const VecD<2>& x) { return x[0] < a && x[1] < 2.0 * a; });
  FluidSolver<2> s(p, pos);
  s.advance_to(0.1);
  const FluidParticles<2> mid = s.particles();
  std::vector<VecD<2>> v(mid.size());
  for (size_t i = 0; i < mid.size(); ++i) v[i] = mid.velocity_of(i);
  s.advance_to(0.15);
  auto continued = [&](bool with_density) {
    FluidParams<2> q = p;
    q.sound_speed = s.sound_speed();  // the run's, as the scene caches keep it
    FluidSolver<2> t(q, {});
    if (with_density) t.restore(0.1, mid.position, v, mid.density);
    else t.restore(0.1, mid.position, v);
    t.advance_to(0.15);
    // The particles are in cell order in both; match them by sorting.
    std::vector<VecD<2>> a1 = s.particles().position, a2 = t.particles().position;
    auto lex = [](const VecD<2>& x, const VecD<2>& y) { return x[0] != y[0] ? x[0] < y[0] : x[1] < y[1]; };
    std::sort(a1.begin(), a1.end(), lex);
    std::sort(a2.begin(), a2.end(), lex);
    REQUIRE(a1.size() == a2.size());
    double miss = 0.0;
    for (size_t i = 0; i < a1.size(); ++i) miss = std::max(miss, (a1[i] - a2[i]).norm());
    return miss;
  };
  const double with = continued(true), without = continued(false);
  MESSAGE("largest position miss at t2 with the densities " << with << " m, without " << without << " m");
  CHECK(with < 1e-6 * p.spacing);
  CHECK(without > 0.5 * p.spacing);
  // A density that is not positive and finite names the particle.
  std::vector<double> bad = mid.density;
  bad[5] = 0.0;
  FluidSolver<2> t(p, {});
  std::string msg;
  try {
    t.restore(0.1, mid.position, v, bad);
  } catch (const Error& e) {
    msg = e.what();
  }
  CHECK(msg.find("density of particle 5 is 0") != std::string::npos);
}

TEST_CASE("fluid solver: the automatic sound speed comes from the fluid's columns and falls, not the domain") {
  // A column of height 0.5 m (10 layers of 0.05) in a 1 m tank: its front
  // speed 2 sqrt(g 0.5) = 4.43 m/s beats its fall sqrt(2 g 0.5) = 3.13, so
  // c0 = 44.3 m/s (the domain's height gave 2 sqrt(g 1) 10 = 62.6). A drop
  // 0.1 m thick beside it, its top lattice row at 0.775 m, falls to the
  // floor at 10 sqrt(2 g 0.775) = 39.0 m/s, below the column's. The drop
  // alone: its fall decides (its own column gives 19.8). Exact formulas
  // on exact lattice heights: tolerance 1e-12 relative (rounding).
  const FluidParams<2> p = tank();
  const double g = 9.81;
  const auto col = column(p);
  CHECK(FluidSolver<2>::automatic_sound_speed(p, col) == doctest::Approx(20.0 * std::sqrt(g * 0.5)).epsilon(1e-12));
  auto with_drop = col;
  for (const VecD<2>& x : sample_fluid_region<2>(p, [](const VecD<2>& x) { return x[1] > 0.7 && x[1] < 0.8 && x[0] > 0.5; }))
    with_drop.push_back(x);
  CHECK(FluidSolver<2>::automatic_sound_speed(p, with_drop) ==
        doctest::Approx(20.0 * std::sqrt(g * 0.5)).epsilon(1e-12));
  const auto drop = sample_fluid_region<2>(p, [](const VecD<2>& x) { return x[1] > 0.7 && x[1] < 0.8 && x[0] > 0.5; });
  CHECK(FluidSolver<2>::automatic_sound_speed(p, drop) == doctest::Approx(10.0 * std::sqrt(2.0 * g * 0.775)).epsilon(1e-12));
  // A solver built with the fluid uses it; one built empty falls back to
  // the domain's height (20 sqrt(g 1)).
  CHECK(FluidSolver<2>(p, col).sound_speed() == doctest::Approx(20.0 * std::sqrt(g * 0.5)).epsilon(1e-12));
  CHECK(FluidSolver<2>(p, {}).sound_speed() == doctest::Approx(20.0 * std::sqrt(g * 1.0)).epsilon(1e-12));
}

TEST_CASE("fluid solver: hydrostatic tank at rest for 10 s (2D)") {
  // H = 1 m, 10 layers (h = 0.1 m), 10 s. Bounds: the pressure's RMS error
  // against rho g depth below 3% of rho g H, and the RMS speed after 1 s
  // below 2% of sqrt(g H). Measured at 10 layers: 1.2% and 1.25% (the
  // largest RMS speed is the start's acoustic settling; 0.08% at 10 s);
  // docs/fluids.md sec. 5 (the benchmark runs 20 layers). The ISPH solver
  // this replaced blew up at t = 1.77 s here; a tank that churns or leaks
  // through a wall fails both bounds.
  const HydrostaticResult r = run_hydrostatic_tank<2>(1.0, 10, 10.0);
  INFO("pressure rel RMS " << r.pressure_rel_rms << ", interior " << r.pressure_rel_rms_interior
                           << ", RMS speed / sqrt(gH) max " << r.rms_velocity_ratio_max << ", end "
                           << r.rms_velocity_ratio_end << ", surface drop " << r.surface_drop << " spacings");
  CHECK(r.pressure_rel_rms < 0.03);
  CHECK(r.rms_velocity_ratio_max < 0.02);
  CHECK(r.rms_velocity_ratio_end < 0.005);  // and it settles
  CHECK(std::abs(r.surface_drop) < 0.5);  // the column neither sinks into the floor nor swells
}

namespace {

// The Martin and Moyce check shared by the 2D and 3D cases: a = 0.05715 m
// (the experiment's), column a x 2a. Bound: the largest relative
// difference of Z = z/a over T <= 3.33 below 22%. Measured (docs/fluids.md
// sec. 5): 19.2% in 2D at a/20 (19.9% at a/40: the front converges in h to
// a curve ahead of the data, at its worst at T = 1.19); 3D 7.3% at a/5,
// 15.7% at a/10 (coarse 3D is slowed by its few particles, and nears the
// 2D curve as h falls). The cause is not the reading of the front (the
// farthest particle, the connected front and the floor's leading edge
// agree to 0.01), nor the start (settled or at rho0: within 0.01), nor c0
// (21 or 26 m/s: within 0.01); it is the experiment's release, which took
// time, against the instant one simulated: Blender's Mantaflow, an
// independent incompressible grid solver, leads the data as much (21.8% at
// 20 cells per a against pbls's 19.7% at a/20 in 3D; sec. 5). Half the gravity fails the bound
// (26%). The front must also move at all: Z(3.33) > 3. Run at cfl 0.5,
// the method's bound (the benchmark runs 0.25: the 2D front agrees within
// 0.01 at every T), to keep each case near 5 s.
void check_martin_moyce(const DamBreakResult& r) {
  std::string z;
  for (size_t k = 0; k < r.T.size(); ++k) z += std::to_string(r.Z[k]).substr(0, 4) + " ";
  MESSAGE("Z: " << z << " max rel diff " << r.max_rel_diff << " (connected " << r.max_rel_diff_connected
                << ", floor " << r.max_rel_diff_floor << "), c0 " << r.sound_speed << " m/s, " << r.stats.steps
                << " steps");
  REQUIRE(r.T.size() == martin_moyce_data().size());
  CHECK(r.max_rel_diff < 0.22);
  CHECK(r.max_rel_diff_floor < 0.22);
  CHECK(r.Z.back() > 3.0);
}

}  // namespace

TEST_CASE("fluid solver: dam break against Martin and Moyce (1952), 2D at a/20") {
  check_martin_moyce(run_dam_break<2>(0.05715, 20, FluidSolver<2>::cfl_limit()));
}

TEST_CASE("fluid solver: dam break against Martin and Moyce (1952), 3D at a/8") {
  check_martin_moyce(run_dam_break<3>(0.05715, 8, FluidSolver<3>::cfl_limit()));
}

TEST_CASE("fluid solver: a 3D dam break hits the far wall and sloshes back: energy, density, time step") {
  // A 3D tank 4a x 0.5a x 3a (a = 0.1 m, h = a/8), column a x 2a against
  // the left wall, run for 0.7 s: the front reaches the far wall at about
  // t = 0.25 s and the water runs up it and falls back. Checked at every 0.05 s:
  // no non-finite particle (advance_to would throw), the mechanical energy
  // never exceeds the initial one (the method dissipates; a growing energy
  // is an instability), the largest compression stays below 6% (c0 = 10
  // u_max gives (u / c0)^2 ~ 1% in the flow; the jet's impact on the far
  // wall, p ~ rho c0 u, compresses most: 1.3% measured with c0 = 28 m/s
  // from the column, 4.2% before with c0 from the domain) and the time step
  // stays above 0.45 of the acoustic CFL bound at the flow's speed (0.5 is
  // the halving that lands a step on a sample time), i.e. no collapse.
  // Run at cfl 0.5, the method's bound (FluidSolver::cfl_limit: the 2D dam
  // break's front is the same as at 0.25), to keep the case near 7 s.
  const double a = 0.1, g = 9.81;
  FluidParams<3> p;
  p.cfl = FluidSolver<3>::cfl_limit();
  p.spacing = a / 8;
  p.domain_hi = VecD<3>(4.0 * a, 0.5 * a, 3.0 * a);
  p.gravity = VecD<3>(0.0, 0.0, -g);
  p.viscosity = 1e-6;
  FluidSolver<3> s(p, sample_fluid_region<3>(p, [&](const VecD<3>& x) { return x[0] < a && x[2] < 2.0 * a; }));
  auto energy = [&]() {
    double e = 0.0;
    const FluidParticles<3>& f = s.particles();
    for (size_t i = 0; i < f.size(); ++i) e += 0.5 * f.velocity_of(i).squaredNorm() + g * f.position[i][2];
    return e;
  };
  const double e0 = energy();
  const double c0 = s.sound_speed();
  double max_comp = 0.0, min_dt_ratio = 1e300, max_x = 0.0, e_max_ratio = 0.0;
  double back = 0.0;  // the far wall's run-up: the largest z of a particle in its last a/2
  for (int k = 1; k <= 14; ++k) {
    s.advance_to(0.05 * k);
    const FluidStats& st = s.stats();
    max_comp = std::max(max_comp, st.last_density_error);
    min_dt_ratio = std::min(min_dt_ratio, st.last_dt / (p.cfl * p.spacing / (c0 + st.max_speed)));
    e_max_ratio = std::max(e_max_ratio, energy() / e0);
    for (const VecD<3>& x : s.particles().position) {
      max_x = std::max(max_x, x[0]);
      if (x[0] > 3.5 * a) back = std::max(back, x[2]);
    }
  }
  INFO("max compression " << max_comp << ", min dt / CFL bound " << min_dt_ratio << ", max E/E0 " << e_max_ratio
                          << ", run-up " << back / a << " a");
  CHECK(max_x > 3.9 * a);    // it reached the far wall
  CHECK(back > 1.0 * a);     // and ran up it
  CHECK(e_max_ratio <= 1.0 + 1e-3);
  CHECK(max_comp < 0.06);
  MESSAGE("max compression " << max_comp << ", min dt / CFL bound " << min_dt_ratio << ", max E/E0 " << e_max_ratio
                             << ", run-up " << back / a << " a");
  CHECK(min_dt_ratio > 0.45);
}
