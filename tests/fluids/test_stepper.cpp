// The fluid time stepper (stepper.h) and the weakly compressible pressure
// step (weakly_compressible.h) on flows with exact discrete answers.
#include "pbls/base/error.h"
#include "pbls/fluids/weakly_compressible.h"

#include <doctest/doctest.h>

#include <cmath>
#include <limits>

using namespace pbls;

namespace {

using V2 = VecD<2>;
using V3 = VecD<3>;

// A jittered block of particles in free space (no walls): every fit is
// one-sided at the block's edges, and still exact on quadratics.
template <int D>
FluidParticles<D> block(int n_per_axis, double h, double radius_over_h, uint64_t seed = 11) {
  const auto pts = jittered_lattice<D>(VecD<D>::Zero(), h, Eigen::Matrix<int, D, 1>::Constant(n_per_axis), 0.3, seed,
                                       true, false);
  return make_fluid_particles<D>(pts, 1000.0, radius_over_h * h);
}

template <int D>
FluidStepParams<D> params(double dt, double h, double radius_over_h) {
  FluidStepParams<D> p;
  p.dt = dt;
  p.mls.radius = radius_over_h * h;
  // The block's corners see a quarter of a disc: widening (exact all the
  // same, a quadratic fit over more points) gives them 12 neighbours.
  p.mls.max_widening = 2.0;
  return p;
}

}  // namespace

TEST_CASE("stepper: free fall is the symplectic Euler sequence exactly, first order against 1/2 g t^2") {
  // x_n = x_0 + g dt^2 n (n + 1) / 2 and u_n = n dt g (stepper.h): the
  // only error is rounding, 1e-12 relative to the distance fallen. Against
  // the exact x_0 + g t^2 / 2 the error is g dt t / 2, halving with dt.
  auto run = [](double dt, int steps) {
    FluidParticles<2> f = block<2>(6, 0.1, 2.5);
    const std::vector<V2> x0 = f.position;
    FluidStepParams<2> p = params<2>(dt, 0.1, 2.5);
    p.gravity = V2(0.0, -9.81);
    for (int s = 0; s < steps; ++s) fluid_step<2>(f, p, {}, nullptr);
    double discrete = 0.0, analytic = 0.0;
    const double t = dt * steps, fall_discrete = 9.81 * dt * dt * steps * (steps + 1) / 2.0;
    for (size_t i = 0; i < f.size(); ++i) {
      discrete = std::max(discrete, (f.position[i] - (x0[i] - V2(0.0, fall_discrete))).norm());
      analytic = std::max(analytic, std::abs(f.position[i][1] - (x0[i][1] - 0.5 * 9.81 * t * t)));
      CHECK(f.velocity[1][i] == doctest::Approx(-9.81 * t).epsilon(1e-12));
    }
    CHECK(discrete < 1e-12 * fall_discrete);
    CHECK(analytic == doctest::Approx(0.5 * 9.81 * dt * t).epsilon(1e-9));
    return analytic;
  };
  const double e1 = run(0.01, 20), e2 = run(0.005, 40);
  CHECK(e1 / e2 == doctest::Approx(2.0).epsilon(1e-9));
}

TEST_CASE("stepper: uniform translation under the weakly compressible step leaves density and pressure unchanged") {
  // div of a constant velocity is exactly 0 for an MLS fit that reproduces
  // constants; so rho stays rho0, p = 0 and u is untouched, up to the
  // rounding of the gradient rows' sums (~1e-14 / R). Three steps only:
  // in free space the weakly compressible update amplifies that rounding
  // by about 10x per step (the boundary instability docs/chapter7.md
  // describes; measured density errors 1.5e-6 after 25 steps).
  for (const auto kind : {EquationOfState::Kind::Linear, EquationOfState::Kind::Tait}) {
    FluidParticles<2> f = block<2>(7, 0.1, 2.5);
    for (size_t i = 0; i < f.size(); ++i) f.set_velocity(i, V2(1.0, -0.5));
    EquationOfState eos;
    eos.kind = kind;
    eos.sound_speed = 20.0;
    const std::vector<V2> x0 = f.position;
    FluidStepParams<2> p = params<2>(0.002, 0.1, 2.5);
    double drho = 0.0, du = 0.0, dx = 0.0;
    for (int s = 0; s < 3; ++s) fluid_step<2>(f, p, weakly_compressible_step<2>(eos), nullptr);
    for (size_t i = 0; i < f.size(); ++i) {
      drho = std::max(drho, std::abs(f.density[i] / 1000.0 - 1.0));
      du = std::max(du, (f.velocity_of(i) - V2(1.0, -0.5)).norm());
      dx = std::max(dx, (f.position[i] - x0[i] - 0.006 * V2(1.0, -0.5)).norm());
    }
    MESSAGE("translation, 3 steps: density ", drho, " velocity ", du, " position ", dx);
    CHECK(drho < 1e-12);
    CHECK(du < 1e-10);
    CHECK(dx < 1e-12);
  }
}

TEST_CASE("stepper: a linear expansion changes density by exactly rho (1 - dt div u), in 1D, 2D and 3D") {
  // u = a x: MLS div u = D a exactly (linear fields are reproduced, edges
  // included), so one step gives rho0 (1 - dt D a) at every particle; the
  // density stays uniform, so grad p = 0 and u is unchanged; x -> x (1 + a dt).
  auto check = [](auto dim) {
    constexpr int D = decltype(dim)::value;
    FluidParticles<D> f = block<D>(D == 3 ? 5 : 7, 0.1, D == 1 ? 3.0 : 2.5);
    const double a = 0.5, dt = 0.01;
    for (size_t i = 0; i < f.size(); ++i) f.set_velocity(i, a * f.position[i]);
    const auto x0 = f.position;
    EquationOfState eos;
    fluid_step<D>(f, params<D>(dt, 0.1, D == 1 ? 3.0 : 2.5), weakly_compressible_step<D>(eos), nullptr);
    double worst = 0.0;
    for (size_t i = 0; i < f.size(); ++i) {
      worst = std::max(worst, std::abs(f.density[i] - 1000.0 * (1.0 - dt * D * a)));
      CHECK((f.velocity_of(i) - a * x0[i]).norm() < 1e-8);
      CHECK((f.position[i] - x0[i] * (1.0 + a * dt)).norm() < 1e-12);
    }
    MESSAGE("D = ", D, ": max density error ", worst);
    CHECK(worst < 1e-9);
  };
  check(std::integral_constant<int, 1>{});
  check(std::integral_constant<int, 2>{});
  check(std::integral_constant<int, 3>{});
}

TEST_CASE("stepper: explicit viscosity on a quadratic velocity adds exactly dt nu lap u") {
  // u_x = y^2: lap u_x = 2, reproduced exactly by the quadratic fit.
  FluidParticles<2> f = block<2>(7, 0.1, 2.5);
  for (size_t i = 0; i < f.size(); ++i) f.set_velocity(i, V2(f.position[i][1] * f.position[i][1], 0.0));
  const auto u0 = f.velocity[0];
  FluidStepParams<2> p = params<2>(0.001, 0.1, 2.5);
  p.viscosity = 0.1;
  fluid_step<2>(f, p, {}, nullptr);
  for (size_t i = 0; i < f.size(); ++i) CHECK(std::abs(f.velocity[0][i] - (u0[i] + 0.001 * 0.1 * 2.0)) < 1e-10);
}

TEST_CASE("stepper: box walls mirror ghosts across walls and corners and put escaped particles back") {
  FluidParticles<2> f = make_fluid_particles<2>({V2(0.05, 0.05), V2(0.5, 0.5), V2(0.5, 0.97)}, 1.0, 0.3);
  f.set_velocity(0, V2(1.0, 2.0));
  const BoxWalls<2> refl(V2(0, 0), V2(1, 1), BoxWalls<2>::Mode::Reflection, {true, true, true, false});
  GhostSet<2> g;
  refl.ghosts(f, g);
  // Particle 0 (0.05 from two walls, R = 0.3): images across x = 0, y = 0
  // and the corner; particle 1's images lie 1 away, outside R; particle 2
  // is near the top, which is open.
  REQUIRE(g.size() == 3);
  CHECK(g.position[0] == V2(-0.05, 0.05));
  CHECK(g.position[1] == V2(0.05, -0.05));
  CHECK(g.position[2] == V2(-0.05, -0.05));
  CHECK(g.source[2] == 0);
  const GhostSet<2>& cg = g;
  const StepContext<2> ctx{MlsOperators<2>{}, cg, 0.01};
  const auto ext = ctx.extend(f.velocity);
  CHECK(ext[0][3] == -1.0);  // mirror in x = 0 flips u_x
  CHECK(ext[1][3] == 2.0);
  CHECK(ext[0][5] == -1.0);  // the corner image flips both
  CHECK(ext[1][5] == -2.0);
  // Escapes: reflection mirrors back elastically, collision stops on the wall.
  f.position[0] = V2(-0.02, 0.5);
  f.set_velocity(0, V2(-1.0, 0.3));
  FluidParticles<2> c = f;
  refl.enforce(f);
  CHECK(f.position[0] == V2(0.02, 0.5));
  CHECK(f.velocity_of(0) == V2(1.0, 0.3));
  const BoxWalls<2> coll(V2(0, 0), V2(1, 1), BoxWalls<2>::Mode::Collision, {true, true, true, false}, 0.5);
  coll.enforce(c);
  CHECK(c.position[0] == V2(0.0, 0.5));
  CHECK(c.velocity_of(0) == V2(0.5, 0.3));
  c.position[2] = V2(0.5, 3.0);  // the open top lets it go
  coll.enforce(c);
  CHECK(c.position[2] == V2(0.5, 3.0));
}

TEST_CASE("stepper: bad state and parameters are refused naming the particle") {
  FluidParticles<2> f = block<2>(6, 0.1, 2.5);
  FluidStepParams<2> p = params<2>(0.01, 0.1, 2.5);
  f.velocity[0][5] = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH_AS(fluid_step<2>(f, p, {}, nullptr),
                       "fluid step: velocity of particle 5 is not finite (component 0 = nan)", Error);
  f.velocity[0][5] = 0.0;
  // An isolated particle: too few neighbours even after widening 1.5x.
  f.position.push_back(V2(3.0, 3.0));
  for (auto& v : f.velocity) v.push_back(0.0);
  f.density.push_back(1000.0);
  f.pressure.push_back(0.0);
  f.radius.push_back(0.25);
  p.mls.max_widening = 1.5;
  CHECK_THROWS_WITH_AS(fluid_step<2>(f, p, {}, nullptr),
                       "fluid step (point i is particle i): MLS operators: point 36 has 1 neighbours within the kernel "
                       "radius 0.375 (centre included), needs 12 (after widening to 0.375)",
                       Error);
  // Particle 5 sits at x = 0.5 +- 0.03, beyond a wall at x = 0.45.
  const BoxWalls<2> walls(V2(-1, -1), V2(0.45, 10), BoxWalls<2>::Mode::Collision, {true, true, true, true});
  CHECK_THROWS_WITH_AS(fluid_step<2>(f, p, {}, &walls),
                       doctest::Contains("box walls: particle 5 lies outside the wall on axis x"), Error);
  p.dt = 0.0;
  CHECK_THROWS_WITH_AS(fluid_step<2>(f, p, {}, nullptr), doctest::Contains("dt must be positive"), Error);
  // An expansion faster than 1/dt (dt div u = 2) drives a density negative: named.
  FluidParticles<1> g = block<1>(10, 0.1, 3.0);
  for (size_t i = 0; i < g.size(); ++i) g.velocity[0][i] = 200.0 * g.position[i][0];
  EquationOfState eos;
  CHECK_THROWS_WITH_AS(fluid_step<1>(g, params<1>(0.01, 0.1, 3.0), weakly_compressible_step<1>(eos), nullptr),
                       doctest::Contains("weakly compressible step: density of particle 0 became"), Error);
}

TEST_CASE("weakly compressible: the linear and Tait equations of state") {
  EquationOfState lin, tait;
  lin.sound_speed = tait.sound_speed = 20.0;
  tait.kind = EquationOfState::Kind::Tait;
  CHECK(lin.pressure(1000.0) == 0.0);
  CHECK(tait.pressure(1000.0) == 0.0);
  CHECK(lin.pressure(1010.0) == doctest::Approx(400.0 * 10.0));
  // Same slope c^2 at rho0; Tait's stiffens under compression and softens
  // under expansion: B ((1.01)^7 - 1) with B = c^2 rho0 / 7.
  CHECK(tait.slope(1000.0) == doctest::Approx(400.0));
  CHECK(tait.pressure(1010.0) == doctest::Approx(400.0 * 1000.0 / 7.0 * (std::pow(1.01, 7.0) - 1.0)));
  CHECK(tait.pressure(1010.0) > lin.pressure(1010.0));
  CHECK(tait.pressure(990.0) > lin.pressure(990.0));
  EquationOfState bad;
  bad.sound_speed = 0.0;
  CHECK_THROWS_WITH_AS(bad.check(), doctest::Contains("sound speed"), Error);
}
