// Walls by reflected ghost points, Dirichlet points outside the fluid and the
// two-phase density blend (thesis sec. 7.7.4, eq. 7.19 to 7.22), and the
// smoothed projection built on them (sec. 7.7.5, figs. 7.3 and 7.4).
#include "pbls/base/error.h"
#include "pbls/core/sampling.h"
#include "pbls/fluids/projection.h"

#include <doctest/doctest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <limits>

using namespace pbls;

namespace {

using V2 = VecD<2>;
using I2 = Eigen::Matrix<int, 2, 1>;
// Kernel radius in spacings: 3 h, not test_poisson's 2.5 h, because a
// particle in a top corner of the tank has neither ghosts nor Dirichlet
// points in its corner quadrant and counts 11 neighbours at 2.5 h.
constexpr double kRadius = 3.0;
constexpr double kJitter = 0.3;
constexpr double kGravity = 9.81;

BoundaryDomain<2> tank_domain(const Tank& t, GhostVelocity rule = GhostVelocity::Copied) {
  BoundaryDomain<2> d;
  d.mls.radius = kRadius * t.h;
  d.wall = t.wall.get();
  d.dirichlet_points = t.air;
  d.ghost_velocity = rule;
  return d;
}

// Manufactured pressure and its derivatives.
struct Field {
  std::function<double(const V2&)> p, lap;
  std::function<V2(const V2&)> grad;
};

Field quadratic() {
  return {[](const V2& x) { return 1 + 2 * x[0] - x[1] + 0.5 * x[0] * x[0] + 0.7 * x[0] * x[1] - 1.3 * x[1] * x[1]; },
          [](const V2&) { return 1.0 - 2.6; },
          [](const V2& x) { return V2(2 + x[0] + 0.7 * x[1], -1 + 0.7 * x[0] - 2.6 * x[1]); }};
}

Field smooth_field() {
  return {[](const V2& x) { return std::cos(2 * x[0] + 0.5) * std::exp(x[1]) + x[0] * x[1] * x[1]; },
          [](const V2& x) { return -3.0 * std::cos(2 * x[0] + 0.5) * std::exp(x[1]) + 2.0 * x[0]; },
          [](const V2& x) {
            return V2(-2.0 * std::sin(2 * x[0] + 0.5) * std::exp(x[1]) + x[1] * x[1],
                      std::cos(2 * x[0] + 0.5) * std::exp(x[1]) + 2.0 * x[0] * x[1]);
          }};
}

// Neumann data per ghost: dp/dn at the foot point x_s + psi n on the wall
// (eq. 7.20 is then exact for quadratics, boundaries.h).
std::vector<double> ghost_data(const BoundedOperators<2>& ops, const std::vector<V2>& x, const Field& f) {
  std::vector<double> q;
  const auto& g = ops.ghosts;
  for (size_t i = 0; i < g.size(); ++i) q.push_back(f.grad(x[g.source[i]] + g.psi[i] * g.normal[i]).dot(g.normal[i]));
  return q;
}

std::vector<double> values(const std::vector<V2>& x, const std::function<double(const V2&)>& f) {
  std::vector<double> v;
  for (const V2& p : x) v.push_back(f(p));
  return v;
}

double max_abs_diff(const Eigen::VectorXd& a, const std::vector<double>& b) {
  double m = 0.0;
  for (Eigen::Index i = 0; i < a.size(); ++i) m = std::max(m, std::abs(a[i] - b[size_t(i)]));
  return m;
}

// Max error of the Neumann-wall solve of the manufactured field on an n x n
// tank of unit size.
double neumann_error(int n, const Shape<2>* wall_override = nullptr) {
  const Tank t = make_tank(n, n, 1.0 / n, kJitter, 7, kRadius / n);
  BoundaryDomain<2> d = tank_domain(t);
  if (wall_override) d.wall = wall_override;
  const BoundedOperators<2> ops = build_bounded_operators<2>(t.particles, d);
  const Field f = smooth_field();
  const std::vector<double> p =
      solve_poisson_bounded<2>(ops, values(t.particles, f.lap), ghost_data(ops, t.particles, f), values(t.air, f.p));
  double e = 0.0;
  for (size_t i = 0; i < p.size(); ++i) e = std::max(e, std::abs(p[i] - f.p(t.particles[i])));
  return e;
}

}  // namespace

TEST_CASE("walls: eq. 7.19 puts each ghost at the mirror image of its particle, 2 psi away") {
  const Tank t = make_tank(12, 12, 1.0 / 12, kJitter, 3, kRadius / 12);
  const WallGhosts<2> g = reflect_across_wall<2>(t.particles, *t.wall, kRadius / 12);
  REQUIRE(g.size() > 0);
  for (size_t i = 0; i < g.size(); ++i) {
    const V2 x = t.particles[g.source[i]];
    // The mirror image lies as far outside the wall as the particle inside:
    // sdf(x^G) = psi, to the box SDF's rounding. Checked away from the
    // corners, where the nearest face of x^G can differ from that of x.
    const bool corner = (x[0] < kRadius / 12 || x[0] > 1 - kRadius / 12) && x[1] < kRadius / 12;
    if (!corner) CHECK(t.wall->sdf(g.position[i]) == doctest::Approx(g.psi[i]).epsilon(1e-9));
    CHECK((g.position[i] - x).norm() == doctest::Approx(2.0 * g.psi[i]).epsilon(1e-12));
    CHECK(g.psi[i] < kRadius / 12);
  }
}

TEST_CASE("walls: the folded operators are exact on a quadratic with ghosts and Dirichlet points present") {
  const Tank t = make_tank(12, 12, 1.0 / 12, kJitter, 5, kRadius / 12);
  const Field f = quadratic();
  for (const double rho : {1.0, 2.5}) {
    BoundaryDomain<2> d = tank_domain(t);
    d.density_inside = rho;
    const BoundedOperators<2> ops = build_bounded_operators<2>(t.particles, d);
    REQUIRE(ops.ghosts.size() > 40);
    const Eigen::VectorXd p = Eigen::Map<const Eigen::VectorXd>(values(t.particles, f.p).data(), 144);
    const std::vector<double> qv = ghost_data(ops, t.particles, f), dv = values(t.air, f.p);
    const Eigen::VectorXd q = Eigen::Map<const Eigen::VectorXd>(qv.data(), Eigen::Index(qv.size()));
    const Eigen::VectorXd dd = Eigen::Map<const Eigen::VectorXd>(dv.data(), Eigen::Index(dv.size()));
    const Eigen::VectorXd lap = ops.lap * p + ops.lap_ghost * q + ops.lap_dirichlet * dd;
    // Rows hold entries ~ 1/h^2 = 144 times values ~ 3: rounding leaves
    // ~1e-12 relative to that; 1e-8 absolute is a wide margin, and a ghost
    // placed at x + psi n (s = 1 in eq. 7.19) misses by ~1.
    CHECK(max_abs_diff(lap, std::vector<double>(144, f.lap(V2::Zero()) / rho)) < 1e-8);
    for (int k = 0; k < 2; ++k) {
      const Eigen::VectorXd g = ops.grad[size_t(k)] * p + ops.grad_ghost[size_t(k)] * q + ops.grad_dirichlet[size_t(k)] * dd;
      std::vector<double> exact;
      for (const V2& x : t.particles) exact.push_back(f.grad(x)[k] / rho);
      CHECK(max_abs_diff(g, exact) < 1e-9);
    }
  }
}

TEST_CASE("walls: Neumann ghosts reproduce a manufactured solution with dp/dn given, order >= 1.7") {
  const double e16 = neumann_error(16), e32 = neumann_error(32), e64 = neumann_error(64);
  const double o1 = std::log2(e16 / e32), o2 = std::log2(e32 / e64);
  MESSAGE("Neumann max errors ", e16, " ", e32, " ", e64, " orders ", o1, " ", o2);
  // Measured: 4.0e-3, 1.1e-3, 2.1e-4, orders 1.84 and 2.42.
  // p = cos(2x + 1/2) e^y + x y^2 on the unit tank, walls at x = 0, 1 and
  // y = 0 (dp/dn at the foot points), Dirichlet points above y = 1. The
  // interior rows are second order (test_poisson); a wrong ghost value is an
  // O(1/h) source in the wall layer and drops the order to 0 or below.
  CHECK(o1 >= 1.7);
  CHECK(o2 >= 1.7);
  CHECK(e64 < 1e-3);
}

TEST_CASE("walls: a point-based level set wall gives the analytic box's errors") {
  // The box's SDF sampled on a jittered lattice of spacing 1/50 over the
  // whole region (Volume fill), fitted with quadratics (LevelSet): planar
  // faces are reproduced to float rounding away from the corners.
  const BoxShape<2> box(V2(0.5, 1.0), V2(0.5, 1.0));
  SampleParams<2> sp;
  sp.spacing = 0.02f;
  sp.fill = SampleFill::Volume;
  sp.jitter = 0.5f;
  sp.domain.lo = Vec<2>(-0.2f, -0.2f);
  sp.domain.hi = Vec<2>(1.2f, 2.2f);
  LevelSetParams lp;
  lp.radius = 0.06f;
  auto ls = std::make_shared<const LevelSet<2>>(sample_shape<2>(box, sp), lp);
  const LevelSetShape<2> wall(ls);
  const double analytic = neumann_error(32), pbls = neumann_error(32, &wall);
  MESSAGE("max error, analytic box ", analytic, ", point-based level set ", pbls);
  // Measured 1.106e-3 against 1.127e-3 (ratio 0.98); 2x
  // bounds a wall whose distance or normal is wrong (a sign error in the
  // normal puts the ghosts inside the fluid: errors of order 1).
  CHECK(pbls < 2.0 * analytic);
}

TEST_CASE("two phases: eq. 7.22 and the same-side rule") {
  // Opposite sides: the blend weighted by each side's share of the segment.
  CHECK(pair_density(-1.0, 1000.0, 3.0, 1.0) == doctest::Approx(0.25 * 1000.0 + 0.75 * 1.0));
  CHECK(pair_density(3.0, 1.0, -1.0, 1000.0) == doctest::Approx(0.25 * 1000.0 + 0.75 * 1.0));
  // On the interface (phi_i = 0): the segment lies in j's phase.
  CHECK(pair_density(0.0, 1000.0, 2.0, 1.0) == doctest::Approx(1.0));
  // Same side, including phi_i = phi_j where the printed formula is 0/0.
  CHECK(pair_density(-0.5, 1000.0, -0.5, 1000.0) == 1000.0);
  CHECK(pair_density(0.2, 1.0, 0.7, 1.0) == 1.0);
}

TEST_CASE("projection: one gravity step in a tank gives the hydrostatic pressure and leaves the particles at rest") {
  // Fig. 7.2's experiment: particles at rest, u* = g dt, one projection.
  // The Dirichlet points above the surface hold the hydrostatic pressure
  // continued, rho g (H - y) (value known there, sec. 7.7.4), in one phase
  // and in two (water below y = 0.5, density 1000, air above, density 1).
  const int n = 16;
  const Tank t = make_tank(n, n, 1.0 / n, kJitter, 11, kRadius / n);
  const double dt = 1e-3, H = t.height;
  const BoxShape<2> water(V2(0.5, 0.0), V2(2.0, 0.5));  // phi < 0 below y = 0.5
  for (const bool two : {false, true}) {
    for (const bool smooth : {false, true}) {
      CAPTURE(two);
      CAPTURE(smooth);
      BoundaryDomain<2> d = tank_domain(t, GhostVelocity::Copied);
      if (two) {
        d.phase = &water;
        d.density_inside = 1000.0;
        d.density_outside = 1.0;
      }
      auto hydro = [&](const V2& x) {
        if (!two) return kGravity * (H - x[1]);
        return x[1] >= 0.5 ? kGravity * (H - x[1]) : kGravity * (H - 0.5) + 1000.0 * kGravity * (0.5 - x[1]);
      };
      const Projection<2> proj(t.particles, d, dt, smooth);
      std::array<std::vector<double>, 2> us{std::vector<double>(t.particles.size(), 0.0),
                                            std::vector<double>(t.particles.size(), -kGravity * dt)};
      std::vector<double> p;
      const auto u = proj.apply(us, values(t.air, hydro), &p);
      double ep = 0.0, pmax = 0.0, umax = 0.0;
      for (size_t i = 0; i < p.size(); ++i) {
        ep = std::max(ep, std::abs(p[i] - hydro(t.particles[i])));
        pmax = std::max(pmax, hydro(t.particles[i]));
        umax = std::max({umax, std::abs(u[0][i]), std::abs(u[1][i])});
      }
      MESSAGE("two phases ", two, " smooth ", smooth, ": max pressure error ", ep, " of ", pmax, ", max |u| ", umax,
              " of g dt = ", kGravity * dt);
      // Copied ghost velocity: u* is uniform, so the smoothing keeps it and
      // its divergence is zero; the hydrostatic p is linear (piecewise
      // linear across a planar interface, where (p_c - p_j) / rho_jc of eq.
      // 7.22 is again linear), so the rows reproduce it: rounding only.
      // 1e-9 relative; a wrong blend (rho_i for every pair) misses by O(1).
      CHECK(ep < 1e-9 * pmax);
      CHECK(umax < 1e-9 * kGravity * dt);
    }
  }
}

TEST_CASE("projection: the thesis' reflected ghost velocity leaves a wall-layer error after one step") {
  // Pins the observed behaviour of GhostVelocity::Reflected (the mirror
  // construction of sec. 7.7.4): the reflected normal velocity makes the
  // divergence fit see u* . n change sign across the wall, a spurious
  // compression of order g dt / h in the wall layer, and the pressure
  // solve answers it. The error is bounded but far from rounding.
  const int n = 16;
  const Tank t = make_tank(n, n, 1.0 / n, kJitter, 11, kRadius / n);
  const double dt = 1e-3;
  const Projection<2> proj(t.particles, tank_domain(t, GhostVelocity::Reflected), dt, true);
  std::array<std::vector<double>, 2> us{std::vector<double>(t.particles.size(), 0.0),
                                        std::vector<double>(t.particles.size(), -kGravity * dt)};
  std::vector<double> p;
  const auto u = proj.apply(us, values(t.air, [&](const V2& x) { return kGravity * (t.height - x[1]); }), &p);
  double ep = 0.0, umax = 0.0;
  for (size_t i = 0; i < p.size(); ++i) {
    ep = std::max(ep, std::abs(p[i] - kGravity * (t.height - t.particles[i][1])));
    umax = std::max({umax, std::abs(u[0][i]), std::abs(u[1][i])});
  }
  MESSAGE("reflected: max pressure error ", ep, " of ", kGravity, ", max |u| ", umax, " of ", kGravity * dt);
  // Measured: pressure error 7.0 of rho g H = 9.81, max |u| 0.0072 of
  // g dt = 0.0098. The bounds pin "order one, not rounding and not worse
  // than doing nothing"; Copied passes the 1e-9 test above on the same tank.
  CHECK(ep > 1e-3 * kGravity);
  CHECK(umax > 1e-3 * kGravity * dt);
  CHECK(umax < kGravity * dt);
}

TEST_CASE("projection: the periodic smoothed projection has spectral radius <= 1 + 1e-9 (fig. 7.4)") {
  const int n = 14;  // 196 particles, a 392 x 392 map
  BoundaryDomain<2> d;
  d.mls.radius = kRadius / n;
  d.mls.periodic = true;
  const std::vector<V2> x = jittered_lattice<2>(V2::Zero(), 1.0 / n, I2(n, n), kJitter, 5, true, true);
  const Projection<2> proj(x, d, 1.0, true);
  const Spectrum s = spectrum(proj.matrix());
  MESSAGE("periodic smoothed spectral radius ", s.spectral_radius(), ", growing modes ", s.growing());
  // 1e-9: the constant velocities are eigenvectors with lambda = 1 exactly
  // in exact arithmetic (the smoothing keeps them, their divergence is zero
  // to rounding); the eigenvalue iteration returns them to ~1e-13.
  CHECK(s.spectral_radius() <= 1.0 + 1e-9);
  CHECK(s.spectral_radius() >= 1.0 - 1e-9);
  // Without the smoothing of u* (sec. 7.7.5: "our strategy requires the
  // same smoothing") some high-frequency modes grow, slowly.
  const Spectrum raw = spectrum(Projection<2>(x, d, 1.0, false).matrix());
  MESSAGE("periodic unsmoothed spectral radius ", raw.spectral_radius(), ", growing modes ", raw.growing());
  CHECK(raw.spectral_radius() > 1.0 + 1e-6);
}

TEST_CASE("projection and walls: bad input names the particle") {
  const Tank t = make_tank(8, 8, 1.0 / 8, kJitter, 3, kRadius / 8);
  {
    // A wall that cuts a particle: particle 9 moved into the floor.
    std::vector<V2> x = t.particles;
    x[9][1] = -0.01;
    CHECK_THROWS_WITH_AS(build_bounded_operators<2>(x, tank_domain(t)),
                         doctest::Contains("particle 9 lies on or inside the wall"), Error);
    x[9][1] = 0.0;  // on the wall
    CHECK_THROWS_WITH_AS(build_bounded_operators<2>(x, tank_domain(t)),
                         doctest::Contains("particle 9 lies on or inside the wall"), Error);
  }
  {
    // Too few neighbours: R = 1.1 h gives ~5, the quadratic needs 12.
    BoundaryDomain<2> d = tank_domain(t);
    d.mls.radius = 1.1 / 8;
    CHECK_THROWS_WITH_AS(build_bounded_operators<2>(t.particles, d), doctest::Contains("point 0 has "), Error);
    CHECK_THROWS_WITH_AS(build_bounded_operators<2>(t.particles, d), doctest::Contains("point i is particle i"), Error);
  }
  {
    const Projection<2> proj(t.particles, tank_domain(t), 1e-3, true);
    std::array<std::vector<double>, 2> us{std::vector<double>(64, 0.0), std::vector<double>(64, 0.0)};
    us[1][17] = std::numeric_limits<double>::quiet_NaN();
    CHECK_THROWS_WITH_AS(proj.apply(us), doctest::Contains("velocity of particle 17 is not finite"), Error);
    us[1][17] = 0.0;
    std::vector<double> air(t.air.size(), 0.0);
    air[2] = std::numeric_limits<double>::infinity();
    CHECK_THROWS_WITH_AS(proj.apply(us, air), doctest::Contains("Dirichlet point 2 is not finite"), Error);
  }
  {
    std::vector<V2> x = t.particles;
    x[4][0] = std::numeric_limits<double>::quiet_NaN();
    CHECK_THROWS_WITH_AS(build_bounded_operators<2>(x, tank_domain(t)),
                         doctest::Contains("particle 4 has a non-finite position"), Error);
  }
  {
    BoundaryDomain<2> d = tank_domain(t);
    d.mls.periodic = true;
    CHECK_THROWS_WITH_AS(build_bounded_operators<2>(t.particles, d), doctest::Contains("periodic"), Error);
    CHECK_THROWS_WITH_AS(Projection<2>(t.particles, tank_domain(t), 0.0, true),
                         doctest::Contains("time step must be positive"), Error);
  }
}

TEST_CASE("projection: the dense map is the projection applied, and the result does not depend on the thread count") {
  // matrix() builds the map column by column through the same code as
  // apply(); checking M u* = apply(u*) on a random u* (zero Dirichlet
  // values) guards the eigen-analysis against studying a different map.
  const int n = 10;
  const Tank t = make_tank(n, n, 1.0 / n, kJitter, 3, kRadius / n);
  const BoxShape<2> water(V2(0.5, 0.0), V2(10.0, 0.5));
  BoundaryDomain<2> d = tank_domain(t, GhostVelocity::Reflected);
  d.phase = &water;
  d.density_inside = 1000.0;
  const size_t np = t.particles.size();
  std::array<std::vector<double>, 2> us;
  Eigen::VectorXd stacked(Eigen::Index(2 * np));
  for (int k = 0; k < 2; ++k)
    for (size_t i = 0; i < np; ++i) {
      us[size_t(k)].push_back(std::sin(3.0 * double(i) + k));  // deterministic, not smooth
      stacked[Eigen::Index(size_t(k) * np + i)] = us[size_t(k)].back();
    }
  std::array<std::vector<double>, 2> u1, u2;
  Eigen::MatrixXd m;
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    const Projection<2> proj(t.particles, d, 1e-3, true);
    u1 = proj.apply(us);
    m = proj.matrix();
  }
  u2 = Projection<2>(t.particles, d, 1e-3, true).apply(us);
  const Eigen::VectorXd mu = m * stacked;
  double diff = 0.0, scale = 0.0;
  for (int k = 0; k < 2; ++k)
    for (size_t i = 0; i < np; ++i) {
      diff = std::max(diff, std::abs(mu[Eigen::Index(size_t(k) * np + i)] - u1[size_t(k)][i]));
      scale = std::max(scale, std::abs(u1[size_t(k)][i]));
      // Same operators and the same LU whatever the thread count: bit-identical.
      CHECK(u1[size_t(k)][i] == u2[size_t(k)][i]);
    }
  // Superposition of 2N solves against one: rounding of order 1e-15 times
  // the map's norm (|lambda| up to ~30 here); 1e-9 relative is a margin.
  CHECK(diff < 1e-9 * scale);
}
