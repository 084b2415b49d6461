// The incompressible particle fluid (pbls/fluids/fluid_solver.h,
// docs/fluids.md): bad input, the Taylor-Green vortex's energy decay against
// exp(-4 nu k^2 t), bit-identity over thread counts and restores.
#include "pbls/fluids/fluid_validation.h"

#include "pbls/base/error.h"

#include <doctest/doctest.h>
#include <tbb/global_control.h>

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

TEST_CASE("fluid solver: Taylor-Green vortex energy decay, periodic") {
  // Re = 100, nu = 0.01, k = 2 pi: E/E0 = exp(-4 nu k^2 t), 0.73 at t = 0.2.
  // Tolerance 3%: measured 2.0% at 32^2 (docs/fluids.md sec. 5). A
  // viscosity 20% too large fails it (seen), a 5% bound did not.
  const TaylorGreenResult r = run_taylor_green(32, 100.0, 0.2);
  INFO("max relative error " << r.max_rel_error);
  CHECK(r.max_rel_error < 0.03);
  CHECK(r.energy_ratio.back() < 0.8);  // it decays at all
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
