// The post-solve filter of thesis sec. 7.7.3 (MlsOperators::smoothing,
// filter.h), its bound on smooth data, and the fig. 7.1 experiment.
#include "pbls/base/error.h"
#include "pbls/core/kernel.h"
#include "pbls/fluids/filter.h"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <limits>

using namespace pbls;

namespace {

using V2 = VecD<2>;
using I2 = Eigen::Matrix<int, 2, 1>;

struct Moments {
  std::vector<V2> m1;
  std::vector<double> m2;
};

// m1_j = sum_i W_ji d_i and m2_j = sum_i W_ji |d_i|^2 (filter.h).
Moments moments(const SparseRowMatrix& w, const std::vector<V2>& x) {
  Moments m;
  m.m1.assign(x.size(), V2::Zero());
  m.m2.assign(x.size(), 0.0);
  for (Eigen::Index r = 0; r < w.rows(); ++r)
    for (SparseRowMatrix::InnerIterator it(w, r); it; ++it) {
      const V2 d = x[size_t(it.col())] - x[size_t(r)];
      m.m1[size_t(r)] += it.value() * d;
      m.m2[size_t(r)] += it.value() * d.squaredNorm();
    }
  return m;
}

struct Smooth {
  double max_change = 0.0, max_bound = 0.0, worst_ratio = 0.0, radius = 0.0;
};

// u = sin(a x) cos(b y) on the unit square, jittered lattice (0.3 h),
// R = 2.5 h. |grad u| <= sqrt(a^2 + b^2); the Hessian's 2-norm is at most
// its Frobenius norm, <= a^2 + b^2 (each entry is at most a^2, ab or b^2).
Smooth smooth_case(int n) {
  const double h = 1.0 / n, a = 2.0, b = 3.0, K = a * a + b * b;
  const auto x = jittered_lattice<2>(V2::Zero(), h, I2(n + 1, n + 1), 0.3, 4, true, false);
  MlsOperatorParams<2> mp;
  mp.radius = 2.5 * h;
  mp.max_widening = 2.0;  // the square's corners
  const MlsOperators<2> ops = build_mls_operators<2>(x, mp);
  std::vector<double> u;
  for (const V2& p : x) u.push_back(std::sin(a * p[0]) * std::cos(b * p[1]));
  const std::vector<double> wu = wendland_filter(ops.smoothing, u);
  const Moments m = moments(ops.smoothing, x);
  Smooth s;
  s.radius = mp.radius;
  for (size_t j = 0; j < x.size(); ++j) {
    const V2 g(a * std::cos(a * x[j][0]) * std::cos(b * x[j][1]), -b * std::sin(a * x[j][0]) * std::sin(b * x[j][1]));
    const double bound = std::abs(g.dot(m.m1[j])) + 0.5 * K * m.m2[j];
    const double change = std::abs(wu[j] - u[j]);
    s.max_change = std::max(s.max_change, change);
    s.max_bound = std::max(s.max_bound, bound);
    s.worst_ratio = std::max(s.worst_ratio, change / bound);
  }
  return s;
}

}  // namespace

TEST_CASE("filter: rows are Wendland weights summing to one, exact Taylor form on a quadratic") {
  const double h = 1.0 / 12;
  const auto x = jittered_lattice<2>(V2::Zero(), h, I2(13, 13), 0.3, 2, true, false);
  std::vector<bool> fit(x.size(), true);
  fit[0] = false;  // an unfitted (boundary) point keeps its value
  MlsOperatorParams<2> mp;
  mp.radius = 2.5 * h;
  mp.max_widening = 2.0;
  const MlsOperators<2> ops = build_mls_operators<2>(x, mp, fit);
  for (Eigen::Index r = 0; r < ops.smoothing.rows(); ++r) {
    double sum = 0.0, mn = 1.0;
    for (SparseRowMatrix::InnerIterator it(ops.smoothing, r); it; ++it) {
      sum += it.value();
      mn = std::min(mn, it.value());
    }
    CHECK(sum == doctest::Approx(1.0).epsilon(1e-14));
    CHECK(mn >= 0.0);
  }
  // The weights are eq. 2.2's: W_ji / W_jj = w(|x_i - x_j| / R_j), w(0) = 1.
  for (const Eigen::Index r : {Eigen::Index(5), Eigen::Index(84)}) {
    const double wjj = ops.smoothing.coeff(r, r);
    for (SparseRowMatrix::InnerIterator it(ops.smoothing, r); it; ++it)
      CHECK(it.value() / wjj ==
            doctest::Approx(wendland_q((x[size_t(it.col())] - x[size_t(r)]).norm() / ops.radius_used[size_t(r)]))
                .epsilon(1e-12));
  }
  CHECK(ops.smoothing.coeff(0, 0) == 1.0);
  CHECK(ops.smoothing.row(0).nonZeros() == 1);
  // q = 1 + 2x - y + x^2 + 3xy - 2y^2: (W q)_j - q_j = grad q . m1 + sum W d^T C d
  // exactly, C = [[1, 1.5], [1.5, -2]] (q's Taylor series ends at order 2).
  auto q = [](const V2& p) { return 1 + 2 * p[0] - p[1] + p[0] * p[0] + 3 * p[0] * p[1] - 2 * p[1] * p[1]; };
  std::vector<double> u;
  for (const V2& p : x) u.push_back(q(p));
  const std::vector<double> wu = wendland_filter(ops.smoothing, u);
  Eigen::Matrix2d C;
  C << 1.0, 1.5, 1.5, -2.0;
  double worst = 0.0;
  for (size_t j = 1; j < x.size(); ++j) {
    const V2 g(2 + 2 * x[j][0] + 3 * x[j][1], -1 + 3 * x[j][0] - 4 * x[j][1]);
    double predicted = 0.0;
    for (SparseRowMatrix::InnerIterator it(ops.smoothing, Eigen::Index(j)); it; ++it) {
      const V2 d = x[size_t(it.col())] - x[j];
      predicted += it.value() * (g.dot(d) + d.dot(C * d));
    }
    worst = std::max(worst, std::abs((wu[j] - u[j]) - predicted));
  }
  CHECK(worst < 1e-13);
}

TEST_CASE("filter: a smooth field changes by at most |grad u . m1| + K m2 / 2 at every point") {
  // The bound of filter.h, per point, with the measured moments: measured
  // worst change / bound 0.71, 0.82, 0.91 at h = 1/16, 1/32, 1/64; a
  // filter with other weights than its rows' (or a row not summing to 1)
  // breaks it. Max changes 0.0456, 0.0342, 0.0141: about first order
  // overall (0.85 over the factor 4 in h), set by the square's edges and
  // corners, where m1 ~ R (one-sided, widened neighbourhoods); the floor
  // 0.7 is under it.
  const Smooth a = smooth_case(16), b = smooth_case(32), c = smooth_case(64);
  MESSAGE("filter change ", a.max_change, " ", b.max_change, " ", c.max_change, " bounds ", a.max_bound, " ",
          b.max_bound, " ", c.max_bound, " worst change/bound ", a.worst_ratio, " ", b.worst_ratio, " ", c.worst_ratio);
  for (const Smooth* s : {&a, &b, &c}) {
    CHECK(s->worst_ratio <= 1.0 + 1e-9);
    // The crude global form: |grad u| R + K R^2 / 2 (R before widening:
    // widened corners have m2 up to (2R)^2 but m1 there is what counts).
    CHECK(s->max_change <= std::sqrt(13.0) * s->radius + 0.5 * 13.0 * s->radius * s->radius);
  }
  CHECK(0.5 * std::log2(a.max_change / c.max_change) > 0.7);
}

TEST_CASE("filter: fig. 7.1, the filter removes the solve's spikes near the discontinuity, at a price") {
  // Eq. 7.17 on 200 random points in (0, 2), Dirichlet points outside,
  // one kernel radius giving every point >= 5 others (filter.h), seeds 1
  // to 8. Measured: on 5 seeds the raw solve has spikes near x = 1 (max
  // error 0.45 to 7.3, where two random points nearly coincide and their
  // rows almost agree) and the filter brings them to 0.034 to 0.040, with
  // the point-to-point roughness (RMS second difference) cut 16x to 760x;
  // on 2 seeds the raw solve was already good (0.015, 0.046) and the
  // filter's own O(R) change (previous test) makes it worse (0.043,
  // 0.079); on 1 seed (4) the system is so ill-conditioned that both are
  // garbage (errors ~4e9). Asserted: at least 5 of 8 seeds have the near
  // error and the roughness cut, at most 1 is ill-conditioned (raw error
  // away from x = 1 above 1), and every other seed's filtered near error
  // stays below 0.1 (2x the largest measured).
  int improved = 0, ill = 0;
  for (uint64_t seed = 1; seed <= 8; ++seed) {
    DiscontinuousPoissonParams p;
    p.points = 200;
    p.seed = seed;
    const DiscontinuousPoissonResult r = solve_discontinuous_poisson_1d(p);
    REQUIRE_FALSE(r.disconnected);
    MESSAGE("seed ", seed, ": R ", r.mean_radius, " near max raw ", r.raw_near_max, " filtered ", r.filtered_near_max,
            "; away raw ", r.raw_far_max, " filtered ", r.filtered_far_max, "; roughness ", r.raw_near_roughness,
            " -> ", r.filtered_near_roughness);
    CHECK(r.near_count >= 10);
    if (r.raw_far_max > 1.0) {
      ++ill;
      continue;
    }
    CHECK(r.filtered_near_max < 0.1);
    improved += r.filtered_near_max < r.raw_near_max && r.filtered_near_roughness < 0.25 * r.raw_near_roughness;
  }
  CHECK(improved >= 5);
  CHECK(ill <= 1);
}

TEST_CASE("filter: fig. 7.1 with per-point radii (5 neighbours each) leaves clusters without a Dirichlet point") {
  // Measured: n = 200, seeds 1 to 3, all disconnected (a cluster of
  // close points whose radii reach only each other): the system is
  // singular and the experiment says so rather than solve.
  for (uint64_t seed = 1; seed <= 3; ++seed) {
    DiscontinuousPoissonParams p;
    p.points = 200;
    p.seed = seed;
    p.rule = DiscontinuousPoissonParams::RadiusRule::PerPoint;
    const DiscontinuousPoissonResult r = solve_discontinuous_poisson_1d(p);
    CHECK(r.disconnected);
    CHECK(r.raw.empty());
  }
}

TEST_CASE("filter: adaptive widening and bad input") {
  // A lattice with one point far from it: without widening its fit fails
  // (named); with widening up to 8x it reaches the lattice.
  std::vector<V2> x = jittered_lattice<2>(V2::Zero(), 0.1, I2(8, 8), 0.2, 3, true, false);
  x.push_back(V2(1.2, 0.35));
  MlsOperatorParams<2> mp;
  mp.radius = 0.25;
  mp.max_widening = 2.0;  // for the lattice's corners
  CHECK_THROWS_WITH_AS(build_mls_operators<2>(x, mp), doctest::Contains("point 64 has 2 neighbours within the kernel radius 0.5 (centre included), needs 12 (after widening to 0.5)"), Error);
  mp.max_widening = 8.0;
  const MlsOperators<2> ops = build_mls_operators<2>(x, mp);
  CHECK(ops.radius_used[64] > 0.5);
  CHECK(ops.radius_used[64] <= 8.0 * 0.25 + 1e-12);
  CHECK(ops.widened_points >= 5);  // the far point and the lattice's four corners
  mp.point_radius.assign(x.size(), 0.25);
  mp.point_radius[3] = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH_AS(build_mls_operators<2>(x, mp), doctest::Contains("kernel radius of point 3"), Error);
  std::vector<double> v(x.size(), 1.0);
  v[7] = std::numeric_limits<double>::infinity();
  CHECK_THROWS_WITH_AS(wendland_filter(ops.smoothing, v), "filter: value at point 7 is not finite", Error);
  v.pop_back();
  CHECK_THROWS_WITH_AS(wendland_filter(ops.smoothing, v), doctest::Contains("64 values for a 65 x 65"), Error);
}
