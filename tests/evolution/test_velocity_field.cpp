// Velocity fields and time integrators: analytic Jacobians, incompressibility,
// observed orders of the Runge-Kutta schemes, sampled fields, bad input.
#include "pbls/base/error.h"
#include "pbls/base/rng.h"
#include "pbls/evolution/velocity_field.h"

#include <doctest/doctest.h>

#include <cmath>
#include <numbers>

using namespace pbls;

namespace {

// Largest |J - J_fd| over random points and times, J_fd by central
// differences with step 1e-6 (error ~1e-9 for these trigonometric fields).
template <int D>
double jacobian_error(const VelocityField<D>& f, uint64_t seed) {
  Rng rng(seed);
  double worst = 0.0;
  for (int k = 0; k < 200; ++k) {
    VecD<D> x;
    for (int a = 0; a < D; ++a) x[a] = rng.uniform_double();
    const double t = 3.0 * rng.uniform_double();
    MatD<D> fd;
    for (int b = 0; b < D; ++b) {
      VecD<D> p = x, m = x;
      p[b] += 1e-6;
      m[b] -= 1e-6;
      fd.col(b) = (f.velocity(p, t) - f.velocity(m, t)) / 2e-6;
    }
    worst = std::max(worst, (f.jacobian(x, t) - fd).cwiseAbs().maxCoeff());
  }
  return worst;
}

// Position error after one revolution of a rigid rotation started at
// (0.8, 0.5) about (0.5, 0.5), with n steps.
double revolution_error(Integrator scheme, int n) {
  const RotationField<2> rot(VecD<2>(0.5, 0.5), 1.0);
  VecD<2> x(0.8, 0.5);
  const double dt = 1.0 / n;
  for (int k = 0; k < n; ++k) x = advance_point(rot, scheme, x, k * dt, dt);
  return (x - VecD<2>(0.8, 0.5)).norm();
}

// Position error at t = 1 of a single-vortex trajectory (time dependent:
// a stage evaluated at the wrong time shows) started at (0.5, 0.75), with n
// steps, against RK4 with 4096 steps.
double vortex_error(Integrator scheme, int n) {
  const VortexField f(2.0);
  auto run = [&](Integrator s, int m) {
    VecD<2> x(0.5, 0.75);
    for (int k = 0; k < m; ++k) x = advance_point(f, s, x, double(k) / m, 1.0 / m);
    return x;
  };
  return (run(scheme, n) - run(Integrator::Rk4, 4096)).norm();
}

}  // namespace

TEST_CASE("velocity: analytic Jacobians agree with finite differences and the fields are divergence free") {
  const EnrightField enright(3.0);
  const VortexField vortex(8.0);
  const RotationField<3> rot3(Vec3d(0.5, 0.5, 0.5), 2.0, Vec3d(1, 2, 3));
  // 1e-6: central differences of unit-size trigonometric fields with step
  // 1e-6 are good to ~1e-9; a wrong factor of 2 or sign in any entry of J
  // shows as an error of order 1.
  CHECK(jacobian_error<3>(enright, 1) < 1e-6);
  CHECK(jacobian_error<2>(vortex, 2) < 1e-6);
  CHECK(jacobian_error<3>(rot3, 3) < 1e-6);
  Rng rng(4);
  for (int k = 0; k < 100; ++k) {
    const Vec3d x(rng.uniform_double(), rng.uniform_double(), rng.uniform_double());
    CHECK(std::abs(enright.jacobian(x, 0.7).trace()) < 1e-12);
    CHECK(std::abs(vortex.jacobian(VecD<2>(x.x(), x.y()), 0.7).trace()) < 1e-12);
  }
  // The deformation fields reverse: u(t) = -u(T - t).
  const Vec3d x(0.3, 0.6, 0.45);
  CHECK((enright.velocity(x, 0.4) + enright.velocity(x, 3.0 - 0.4)).norm() < 1e-12);
}

TEST_CASE("velocity: Euler, SSP-RK3 and RK4 show orders 1, 3 and 4 on a rotation and on the vortex") {
  for (Integrator s : {Integrator::Euler, Integrator::SspRk3, Integrator::Rk4}) {
    const double e1 = revolution_error(s, 64), e2 = revolution_error(s, 128);
    const double order = std::log2(e1 / e2);
    const double v1 = vortex_error(s, 32), v2 = vortex_error(s, 64);
    const double vorder = std::log2(v1 / v2);
    INFO(to_string(s), ": rotation errors ", e1, " ", e2, " order ", order, "; vortex ", v1, " ", v2, " order ", vorder);
    // Both fields are smooth and the steps are in the asymptotic range
    // (omega dt ~ 0.1, |J| dt ~ 0.2): the observed order is the formal one
    // to +-0.3. The vortex is time dependent, so a stage evaluated at the
    // wrong time lowers the order there.
    CHECK(order == doctest::Approx(integrator_order(s)).epsilon(0.3 / integrator_order(s)));
    CHECK(vorder == doctest::Approx(integrator_order(s)).epsilon(0.3 / integrator_order(s)));
  }
}

TEST_CASE("velocity: material normals stay normal to a rotated plane and a sheared one") {
  // Rotation: a normal turns with the body.
  const RotationField<2> rot(VecD<2>(0.0, 0.0), 1.0);
  VecD<2> x(1.0, 0.0), n(1.0, 0.0);
  for (int k = 0; k < 100; ++k) advance_point_normal(rot, Integrator::Rk4, x, n, k * 0.0025, 0.0025);
  // A quarter turn: x -> (0, 1), n -> (0, 1).
  CHECK((x - VecD<2>(0, 1)).norm() < 1e-8);
  CHECK((n - VecD<2>(0, 1)).norm() < 1e-8);
  // Enright: the normal of a material surface element stays orthogonal to
  // the element's tangent, carried as a material line (two nearby points).
  const EnrightField f(3.0);
  Vec3d p(0.35, 0.5, 0.4), q = p + Vec3d(1e-5, 0, 0), m(0, 1, 0);
  for (int k = 0; k < 100; ++k) {
    advance_point_normal(f, Integrator::Rk4, p, m, k * 0.01, 0.01);
    q = advance_point(f, Integrator::Rk4, q, k * 0.01, 0.01);
  }
  const Vec3d tangent = (q - p).normalized();
  CHECK(std::abs(tangent.dot(m)) < 1e-4);
}

TEST_CASE("velocity: a sampled field reproduces a rotation and its Jacobian") {
  // Quadratic MLS fits reproduce a linear field exactly (up to float).
  const RotationField<3> rot(Vec3d(0.5, 0.5, 0.5), 4.0, Vec3d(0, 0, 1));
  PointCloud<3> c;
  Rng rng(9);
  for (int i = 0; i < 8000; ++i) {
    const Vec3f x(rng.uniform(), rng.uniform(), rng.uniform());
    c.push_back(x, 0.0f);
  }
  c.enable_velocity();
  for (size_t i = 0; i < c.size(); ++i) {
    const Vec3d u = rot.velocity(c.position(i).cast<double>(), 0.0);
    for (int k = 0; k < 3; ++k) c.velocity[k][i] = float(u[k]);
  }
  const SampledField<3> s(c, 0.15f);
  for (int k = 0; k < 50; ++k) {
    const Vec3d x(0.2 + 0.6 * rng.uniform_double(), 0.2 + 0.6 * rng.uniform_double(), 0.2 + 0.6 * rng.uniform_double());
    // Float samples of a unit-size field: 1e-5 is a few hundred float ulps.
    CHECK((s.velocity(x, 0.0) - rot.velocity(x, 0.0)).norm() < 1e-5);
    CHECK((s.jacobian(x, 0.0) - rot.jacobian(x, 0.0)).cwiseAbs().maxCoeff() < 1e-4);
  }
  // No data: zero velocity, not NaN.
  CHECK(s.velocity(Vec3d(5, 5, 5), 0.0).norm() == 0.0);
}

TEST_CASE("velocity: bad input is rejected with a message") {
  auto msg = [](auto&& f) {
    try {
      f();
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  VelocityFieldSpec spec;
  spec.name = "enrigth";
  CHECK(msg([&] { make_velocity_field<3>(spec); }) ==
        "unknown velocity field 'enrigth'; valid: rotation, enright, vdb, points");
  spec.name = "vortex";
  CHECK(msg([&] { make_velocity_field<3>(spec); }).find("two-dimensional") != std::string::npos);
  spec.name = "enright";
  CHECK(msg([&] { make_velocity_field<2>(spec); }).find("three-dimensional") != std::string::npos);
  spec.period = -1.0;
  CHECK(msg([&] { make_velocity_field<3>(spec); }).find("period must be positive") != std::string::npos);
  spec.period = std::nan("");
  CHECK(msg([&] { make_velocity_field<3>(spec); }).find("period must be positive") != std::string::npos);
  spec = {};
  spec.name = "rotation";
  CHECK(msg([&] { make_velocity_field<2>(spec); }).find("period must be positive") != std::string::npos);
  spec.period = 1.0;
  spec.center = {0.5};
  CHECK(msg([&] { make_velocity_field<2>(spec); }).find("center needs 2 numbers") != std::string::npos);
  spec.center = {};
  spec.axis = {0, 0, 0};
  CHECK(msg([&] { make_velocity_field<3>(spec); }).find("axis must be a finite non-zero") != std::string::npos);
  spec = {};
  spec.name = "enright";
  spec.center = {0.5, 0.5, 0.5};
  CHECK(msg([&] { make_velocity_field<3>(spec); }).find("'center' does not apply") != std::string::npos);
  CHECK(msg([] { parse_integrator("rk5"); }) == "unknown time integrator 'rk5'; valid: euler, ssp_rk3 (rk3), rk4");
  PointCloud<3> no_velocity;
  no_velocity.push_back(Vec3f(0, 0, 0), 0.0f);
  CHECK(msg([&] { SampledField<3> s(no_velocity, 0.1f); }).find("carries no velocities") != std::string::npos);
}
