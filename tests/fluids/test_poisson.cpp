// MLS Poisson solve (thesis sec. 7.7.2, 7.7.4) against manufactured
// solutions on jittered lattices, and its input checks.
#include "pbls/base/error.h"
#include "pbls/fluids/poisson.h"

#include <doctest/doctest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <string>

using namespace pbls;

namespace {

constexpr double kPi = std::numbers::pi;
using V2 = VecD<2>;
using I2 = Eigen::Matrix<int, 2, 1>;

// Jitter of the interior points, in units of h; kernel radius in units of h.
// R = 2.5 h gives about 19 neighbours in the interior (pi 2.5^2) and 15 at a
// point next to a corner, above the 12 the 2D quadratic needs.
constexpr double kJitter = 0.3;
constexpr double kRadius = 2.5;

struct Errors {
  double max = 0.0, rms = 0.0;
};

Errors compare(const std::vector<double>& u, const std::vector<double>& exact) {
  Errors e;
  for (size_t i = 0; i < u.size(); ++i) {
    const double d = std::abs(u[i] - exact[i]);
    e.max = std::max(e.max, d);
    e.rms += d * d;
  }
  e.rms = std::sqrt(e.rms / double(u.size()));
  return e;
}

// Unit square, nodes (i h, j h) for 0 <= i, j <= n; the boundary nodes stay
// on the boundary and hold the exact value (Dirichlet).
PoissonProblem<2> dirichlet_problem(int n, const std::function<double(const V2&)>& u,
                                    const std::function<double(const V2&)>& lap, uint64_t seed = 1) {
  const double h = 1.0 / n;
  PoissonProblem<2> p;
  p.points = jittered_lattice<2>(V2::Zero(), h, I2(n + 1, n + 1), kJitter, seed, false, false);
  p.mls.radius = kRadius * h;
  for (const V2& x : p.points) {
    const bool b = x[0] == 0.0 || x[1] == 0.0 || x[0] == 1.0 || x[1] == 1.0;
    p.boundary.push_back(b);
    p.boundary_value.push_back(b ? u(x) : 0.0);
    p.rhs.push_back(lap(x));
  }
  return p;
}

Errors dirichlet_error(int n) {
  auto u = [](const V2& x) { return std::sin(kPi * x[0]) * std::sin(kPi * x[1]); };
  auto lap = [&](const V2& x) { return -2.0 * kPi * kPi * u(x); };
  const PoissonProblem<2> p = dirichlet_problem(n, u, lap);
  std::vector<double> exact;
  for (const V2& x : p.points) exact.push_back(u(x));
  return compare(solve_poisson(p), exact);
}

// Periodic unit box, all n^2 nodes jittered and wrapped into the box.
// Errors are compared with the means removed (the solve fixes mean 0; the
// exact solution's mean over the jittered points is only near 0).
// `offset` is added to the exact solution (lap unchanged), so the solve
// must get the constant from the prescribed mean alone.
Errors periodic_error(int n, double offset = 0.0) {
  const double h = 1.0 / n;
  auto u = [](const V2& x) { return std::sin(2 * kPi * x[0]) * std::cos(2 * kPi * x[1]); };
  PoissonProblem<2> p;
  p.points = jittered_lattice<2>(V2::Zero(), h, I2(n, n), kJitter, 2, true, true);
  p.mls.radius = kRadius * h;
  p.mls.periodic = true;
  std::vector<double> exact;
  double mean = 0.0;
  for (const V2& x : p.points) {
    exact.push_back(u(x) + offset);
    mean += exact.back() / double(p.points.size());
    p.rhs.push_back(-8.0 * kPi * kPi * u(x));
  }
  p.mean = mean;
  return compare(solve_poisson(p), exact);
}

}  // namespace

TEST_CASE("poisson: a quadratic is reproduced to rounding, by the operator rows and by the solve") {
  // u = 1 + x + 2y + 3x^2 - xy + y^2/2: lap u = 7, grad u = (1 + 6x - y, 2 - x + y).
  auto u = [](const V2& x) { return 1 + x[0] + 2 * x[1] + 3 * x[0] * x[0] - x[0] * x[1] + 0.5 * x[1] * x[1]; };
  const PoissonProblem<2> p = dirichlet_problem(16, u, [](const V2&) { return 7.0; });
  std::vector<double> exact;
  for (const V2& x : p.points) exact.push_back(u(x));

  // Boundary points get no fit (a corner has 8 neighbours, fewer than 12).
  std::vector<bool> interior(p.boundary.size());
  for (size_t i = 0; i < interior.size(); ++i) interior[i] = !p.boundary[i];
  const MlsOperators<2> ops = build_mls_operators<2>(p.points, p.mls, interior);
  const Eigen::Map<const Eigen::VectorXd> uv(exact.data(), Eigen::Index(exact.size()));
  const Eigen::VectorXd lu = ops.laplacian * uv, gx = ops.gradient[0] * uv, gy = ops.gradient[1] * uv;
  double worst_lap = 0.0, worst_grad = 0.0;
  for (size_t i = 0; i < p.points.size(); ++i) {
    if (p.boundary[i]) continue;
    const V2& x = p.points[i];
    worst_lap = std::max(worst_lap, std::abs(lu[Eigen::Index(i)] - 7.0));
    worst_grad = std::max(worst_grad, std::abs(gx[Eigen::Index(i)] - (1 + 6 * x[0] - x[1])));
    worst_grad = std::max(worst_grad, std::abs(gy[Eigen::Index(i)] - (2 - x[0] + x[1])));
  }
  // Rounding: the rows carry weights ~1/R^2 = 41 summed over ~20 values ~4,
  // so 1e-9 is about 1e4 ulps of headroom; a wrong basis term is O(1).
  CHECK(worst_lap < 1e-9);
  CHECK(worst_grad < 1e-10);

  const Errors e = compare(solve_poisson(p), exact);
  MESSAGE("quadratic: max error ", e.max);
  CHECK(e.max < 1e-10);
}

TEST_CASE("poisson: Dirichlet sin(pi x) sin(pi y) converges at order >= 1.7 on jittered lattices") {
  const Errors e16 = dirichlet_error(16), e32 = dirichlet_error(32), e64 = dirichlet_error(64);
  const double o1 = std::log2(e16.max / e32.max), o2 = std::log2(e32.max / e64.max);
  const double r1 = std::log2(e16.rms / e32.rms), r2 = std::log2(e32.rms / e64.rms);
  MESSAGE("Dirichlet max ", e16.max, " ", e32.max, " ", e64.max, " orders ", o1, " ", o2);
  MESSAGE("Dirichlet rms ", e16.rms, " ", e32.rms, " ", e64.rms, " orders ", r1, " ", r2);
  // Measured (jitter 0.3 h, R = 2.5 h, seed 1): max 1.26e-2, 3.13e-3,
  // 8.28e-4, orders 2.02 and 1.92 (RMS orders 1.96, 1.88). The quadratic
  // fit's Laplacian has an O(h) truncation error on an asymmetric (jittered)
  // stencil, but it oscillates from point to point and the solution error
  // comes out near O(h^2) (supraconvergence). 1.7 leaves room for other
  // jitter draws; a first-order scheme would give 1.
  CHECK(o1 >= 1.7);
  CHECK(o2 >= 1.7);
  CHECK(e64.max < 1.2e-3);
}

TEST_CASE("poisson: periodic sin(2 pi x) cos(2 pi y) with the mean fixed converges at order >= 1.7") {
  const Errors e16 = periodic_error(16), e32 = periodic_error(32), e64 = periodic_error(64);
  const double o1 = std::log2(e16.max / e32.max), o2 = std::log2(e32.max / e64.max);
  MESSAGE("periodic max ", e16.max, " ", e32.max, " ", e64.max, " orders ", o1, " ", o2);
  // Measured (seed 2): max 5.85e-2, 1.38e-2, 3.38e-3, orders 2.08, 2.03.
  // Four times the Dirichlet case's Laplacian, so about four times its error.
  CHECK(o1 >= 1.7);
  CHECK(o2 >= 1.7);
  CHECK(e64.max < 5e-3);
  // The prescribed mean sets the constant: same error with u + 2.5.
  CHECK(periodic_error(16, 2.5).max == doctest::Approx(e16.max).epsilon(1e-6));
}

TEST_CASE("poisson: bad input gives errors naming the point") {
  auto zero = [](const V2&) { return 0.0; };
  const PoissonProblem<2> good = dirichlet_problem(8, zero, zero);
  const size_t inner = 4 * 9 + 4;  // node (4, 4): an interior point
  REQUIRE_FALSE(good.boundary[inner]);
  {
    PoissonProblem<2> p = good;
    p.points[inner][1] = std::numeric_limits<double>::quiet_NaN();
    CHECK_THROWS_WITH_AS(solve_poisson(p), doctest::Contains("point 40 has a non-finite position"), Error);
  }
  {
    PoissonProblem<2> p = good;
    p.rhs[inner] = std::numeric_limits<double>::quiet_NaN();
    CHECK_THROWS_WITH_AS(solve_poisson(p), doctest::Contains("right-hand side at point 40"), Error);
  }
  {
    PoissonProblem<2> p = good;
    p.boundary_value[0] = std::numeric_limits<double>::infinity();
    CHECK_THROWS_WITH_AS(solve_poisson(p), doctest::Contains("boundary value at point 0"), Error);
  }
  {
    // R = 1.2 h: the lattice gives 5 neighbours, the quadratic needs 12.
    // Point 10 = node (1, 1) is the first interior point.
    PoissonProblem<2> p = good;
    p.mls.radius = 1.2 / 8;
    // The count check, not the singular-fit check behind it, must fire.
    std::string msg;
    try {
      solve_poisson(p);
    } catch (const Error& e) {
      msg = e.what();
    }
    MESSAGE(msg);
    CHECK(msg.find("point 10 has ") != std::string::npos);
    CHECK(msg.find("neighbours within the kernel radius") != std::string::npos);
    CHECK(msg.find("needs 12") != std::string::npos);
  }
  {
    // Every interior neighbour on one line: the quadratic fit is singular.
    PoissonProblem<2> p;
    for (int i = 0; i < 20; ++i) {
      p.points.push_back(V2(0.02 * i, 0.5));
      p.boundary.push_back(i == 0 || i == 19);
      p.boundary_value.push_back(0.0);
      p.rhs.push_back(0.0);
    }
    p.mls.radius = 0.5;
    CHECK_THROWS_WITH_AS(solve_poisson(p), doctest::Contains("point 1 has a singular quadratic fit"), Error);
  }
  {
    PoissonProblem<2> p = good;
    std::fill(p.boundary.begin(), p.boundary.end(), false);
    CHECK_THROWS_WITH_AS(solve_poisson(p), doctest::Contains("without boundary points"), Error);
  }
  {
    // Periodic: the radius must stay below half the period, points inside.
    PoissonProblem<2> p = good;
    p.mls.periodic = true;
    p.mls.box.length = V2(1.5, 1.5);
    p.mls.radius = 0.8;
    CHECK_THROWS_WITH_AS(solve_poisson(p), doctest::Contains("below half the period"), Error);
    p.mls.radius = 0.3;
    p.mls.box.length = V2(1.0, 1.0);  // the nodes at x = 1 or y = 1 lie outside [0, 1)
    CHECK_THROWS_WITH_AS(solve_poisson(p), doctest::Contains("point 8 lies outside the periodic box"), Error);
  }
}

TEST_CASE("poisson: BiCGSTAB (ILUT and Jacobi preconditioners) agrees with SparseLU to its stated tolerance") {
  auto u = [](const V2& x) { return std::sin(kPi * x[0]) * std::sin(kPi * x[1]); };
  const PoissonProblem<2> p = dirichlet_problem(32, u, [&](const V2& x) { return -2.0 * kPi * kPi * u(x); });
  PoissonStats lu_stats;
  const std::vector<double> a = solve_poisson(p, {}, &lu_stats);
  CHECK(lu_stats.residual < 1e-12);
  for (const auto method : {SolverParams::Method::BiCGSTAB, SolverParams::Method::BiCGSTABJacobi}) {
    CAPTURE(int(method));
    PoissonStats it_stats;
    SolverParams it;
    it.method = method;
    it.tolerance = 1e-10;
    const std::vector<double> b = solve_poisson(p, it, &it_stats);
    double d = 0.0;
    for (size_t i = 0; i < a.size(); ++i) d = std::max(d, std::abs(a[i] - b[i]));
    MESSAGE("BiCGSTAB (method ", int(method), "): ", it_stats.iterations, " iterations, residual ",
            it_stats.residual, ", max difference ", d);
    CHECK(it_stats.iterations > 0);
    CHECK(it_stats.residual <= 1e-10);
    // |x - x_lu| <= cond * tolerance |x|; measured far below 1e-6 (|u| <= 1).
    CHECK(d < 1e-6);
  }
}

TEST_CASE("poisson: the 3D operator rows are exact on a quadratic") {
  // u = x^2 + 2 y^2 + 2 z^2 + x y - y z + 4 x: lap u = 2 + 4 + 4 = 10,
  // du/dz = 4 z - y. Only points well inside the lattice are fitted.
  auto u = [](const VecD<3>& x) {
    return x[0] * x[0] + 2 * x[1] * x[1] + 2 * x[2] * x[2] + x[0] * x[1] - x[1] * x[2] + 4 * x[0];
  };
  const double h = 1.0 / 8;
  const auto pts = jittered_lattice<3>(VecD<3>::Zero(), h, Eigen::Vector3i(9, 9, 9), 0.3, 4, true, false);
  std::vector<bool> fit(pts.size());
  std::vector<double> v;
  for (size_t i = 0; i < pts.size(); ++i) {
    fit[i] = (pts[i].array() > 0.3).all() && (pts[i].array() < 0.7).all();
    v.push_back(u(pts[i]));
  }
  MlsOperatorParams<3> mp;
  mp.radius = 2.5 * h;
  const MlsOperators<3> ops = build_mls_operators<3>(pts, mp, fit);
  const Eigen::Map<const Eigen::VectorXd> uv(v.data(), Eigen::Index(v.size()));
  const Eigen::VectorXd lu = ops.laplacian * uv, gz = ops.gradient[2] * uv;
  int checked = 0;
  double worst = 0.0;
  for (size_t i = 0; i < pts.size(); ++i)
    if (fit[i]) {
      ++checked;
      worst = std::max(worst, std::abs(lu[Eigen::Index(i)] - 10.0));
      worst = std::max(worst, std::abs(gz[Eigen::Index(i)] - (4 * pts[i][2] - pts[i][1])));
    }
  CHECK(checked > 20);
  CHECK(worst < 1e-9);
}
