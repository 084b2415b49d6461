// MLS quadratic fits: exactness on quadratics, curvature formula.
#include "pbls/core/level_set.h"
#include "pbls/base/rng.h"

#include <doctest/doctest.h>

#include <cmath>

using namespace pbls;

namespace {

// q(x) = a + g.x + 1/2 x^T H x with fixed, generic coefficients.
template <int D>
struct TestQuadratic {
  double a = 0.3;
  VecD<D> g;
  Eigen::Matrix<double, D, D> H;
  TestQuadratic() {
    for (int k = 0; k < D; ++k) g[k] = 0.7 - 0.4 * k;
    for (int i = 0; i < D; ++i)
      for (int j = 0; j < D; ++j) H(i, j) = (i == j) ? 1.3 + 0.5 * i : 0.35 * (i + j + 1) / D;
  }
  double operator()(const VecD<D>& x) const { return a + g.dot(x) + 0.5 * x.dot(H * x); }
};

template <int D>
void check_quadratic_reproduction(uint64_t seed) {
  const TestQuadratic<D> f;
  PointCloud<D> cloud;
  Rng rng(seed);
  for (int i = 0; i < 6000; ++i) {
    VecD<D> x;
    for (int k = 0; k < D; ++k) x[k] = rng.uniform_double() * 2.0 - 1.0;
    const Vec<D> xf = x.template cast<float>();
    cloud.push_back(xf, float(f(xf.template cast<double>())));
  }
  LevelSetParams lp;
  lp.radius = D == 3 ? 0.25f : (D == 2 ? 0.12f : 0.03f);
  LevelSet<D> ls(cloud, lp);
  // Values are stored in float (relative rounding 6e-8 of |q| <= ~3): a
  // least-squares fit to data that is a quadratic up to that rounding
  // reproduces it up to a few times the rounding, amplified by 1/R per
  // derivative. The tolerances are 1e-5, 1e-4/R and 1e-3/R^2: well above
  // rounding, far below any modelling error (a linear fit misses the value
  // by ~H R^2 ~ 0.05).
  const float R = lp.radius;
  for (size_t i = 0; i < ls.size(); i += 7) {
    const Vec<D> xf = ls.points().position(i);
    const VecD<D> x = xf.template cast<double>();
    const Quadratic<D> q = ls.fit(i);
    CHECK(ls.fit_kinds()[i] != FitKind::Linear);
    CHECK(std::abs(double(q.constant()) - f(x)) < 1e-5);
    const VecD<D> gx = f.g + f.H * x;
    CHECK((q.gradient0().template cast<double>() - gx).norm() < 1e-4 / R);
    CHECK((q.hessian().template cast<double>() - f.H).norm() < 1e-3 / (R * R));
  }
  // Dolbow interpolation of exact quadratics is exact too (a partition of
  // unity of polynomials that all equal q).
  for (int t = 0; t < 500; ++t) {
    VecD<D> x;
    for (int k = 0; k < D; ++k) x[k] = rng.uniform_double() * 1.6 - 0.8;
    const Vec<D> xf = x.template cast<float>();
    const auto s = ls.template dolbow<kValue | kGradient | kHessian>(xf);
    REQUIRE(s.valid());
    const VecD<D> xd = xf.template cast<double>();
    CHECK(std::abs(double(s.value) - f(xd)) < 1e-5);
    CHECK((s.gradient.template cast<double>() - (f.g + f.H * xd)).norm() < 1e-4 / R);
    CHECK((s.hessian.template cast<double>() - f.H).norm() < 1e-3 / (R * R));
  }
}

}  // namespace

TEST_CASE("MLS: a quadratic is reproduced to rounding (3D, 2D, 1D)") {
  check_quadratic_reproduction<3>(1);
  check_quadratic_reproduction<2>(2);
  check_quadratic_reproduction<1>(3);
}

TEST_CASE("MLS: the fit is invariant to the kernel radius scale (shifted and scaled basis)") {
  // The same configuration scaled by 1e-3 must give the same coefficients
  // scaled accordingly; raw-coordinate normal equations would lose ~12
  // digits at R = 2.5e-4 and fail this.
  const TestQuadratic<3> f;
  for (double scale : {1.0, 1e-3}) {
    PointCloud<3> cloud;
    Rng rng(5);
    for (int i = 0; i < 3000; ++i) {
      Vec3d x(rng.uniform_double() * 2 - 1, rng.uniform_double() * 2 - 1, rng.uniform_double() * 2 - 1);
      cloud.push_back((x * scale).cast<float>(), float(f(x)));
    }
    LevelSetParams lp;
    lp.radius = float(0.25 * scale);
    LevelSet<3> ls(cloud, lp);
    for (size_t i = 0; i < ls.size(); i += 11) {
      const Vec3d x = ls.points().position(i).cast<double>() / scale;
      const Vec3d g = (f.g + f.H * x) / scale;
      CHECK((ls.fit(i).gradient0().cast<double>() - g).norm() < 2e-3 * g.norm());
      CHECK((ls.fit(i).hessian().cast<double>() - f.H / (scale * scale)).norm() <
            2e-2 * f.H.norm() / (scale * scale));
    }
  }
}

TEST_CASE("mean curvature of a quadratic: sphere, cylinder, saddle, and the printed eq. 2.6 erratum") {
  // At a point of a sphere of radius r, S = |x| - r has g = n and
  // H = (I - n n^T) / r: kappa = 2 / r.
  const float r = 0.7f;
  const Vec3f n = Vec3f(1, 2, 2).normalized();
  const Mat<3> H = (Mat<3>::Identity() - n * n.transpose()) / r;
  CHECK(mean_curvature<3>(n, H) == doctest::Approx(2.0f / r).epsilon(1e-5));
  // A cylinder of radius r about z: kappa = 1 / r.
  const Vec3f nc(1, 0, 0);
  Mat<3> Hc = Mat<3>::Zero();
  Hc(1, 1) = 1.0f / r;
  CHECK(mean_curvature<3>(nc, Hc) == doctest::Approx(1.0f / r).epsilon(1e-5));
  // Circle in 2D: kappa = 1 / r.
  const Vec2f n2 = Vec2f(3, 4).normalized();
  const Mat<2> H2 = (Mat<2>::Identity() - n2 * n2.transpose()) / r;
  CHECK(mean_curvature<2>(n2, H2) == doctest::Approx(1.0f / r).epsilon(1e-5));
  // Zero gradient: defined as 0, not NaN.
  CHECK(mean_curvature<3>(Vec3f::Zero(), H) == 0.0f);

  // The formula in the thesis' own coefficients (docs/method.md sec. 1.6) against ours on
  // a generic quadratic, and the printed eq. 2.6 disagrees.
  const float B = 0.3f, C = -0.5f, Dd = 0.8f, E = 0.2f, F = -0.4f, G = 0.6f, Hh = 0.7f, I = -0.3f, J = 0.45f;
  Mat<3> Hq;
  Hq << 2 * Hh, E, G, E, 2 * I, F, G, F, 2 * J;
  const Vec3f g(B, C, Dd);
  const float n3 = std::pow(B * B + C * C + Dd * Dd, 1.5f);
  const float corrected =
      2 * (B * B * (I + J) + C * C * (Hh + J) + Dd * Dd * (Hh + I) - B * C * E - C * Dd * F - B * Dd * G) / n3;
  const float printed =
      2 * (B * B * I - B * C * E + C * C * Hh + B * B * J - B * Dd * F + Dd * Dd * F + C * C * J - C * Dd * G + Dd * Dd * I) / n3;
  CHECK(mean_curvature<3>(g, Hq) == doctest::Approx(corrected).epsilon(1e-5));
  CHECK(std::abs(printed - corrected) > 0.1f);
}
