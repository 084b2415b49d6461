// Signed distance upkeep (thesis ch. 3): projection onto the zero set,
// marching from a perturbed field, where PDE reinitialisation fails, and
// isolated or unconnected points.
#include "pbls/base/error.h"
#include "pbls/evolution/marching.h"
#include "pbls/evolution/reinitialize.h"
#include "pbls/core/sampling.h"

#include <doctest/doctest.h>

#include <cmath>

using namespace pbls;

namespace {

// Fraction of points whose fitted gradient has | |g| - 1 | <= tol.
template <int D>
double unit_gradient_fraction(const LevelSet<D>& ls, double tol) {
  size_t ok = 0;
  for (size_t i = 0; i < ls.size(); ++i) ok += std::abs(double(ls.fit(i).gradient0().norm()) - 1.0) <= tol;
  return double(ok) / double(ls.size());
}

// A sphere's narrow band with its values scaled by a positive, smoothly
// varying factor in [0.3, 1.7]: same zero set, gradient far from unit.
template <int D>
LevelSet<D> perturbed_sphere(double r, float h) {
  const Sphere<D> s(VecD<D>::Constant(0.5), r);
  SampleParams<D> sp;
  sp.spacing = h;
  sp.band = 6.0f * h;
  PointCloud<D> pc = sample_shape<D>(s, sp);
  for (size_t i = 0; i < pc.size(); ++i) {
    const Vec<D> x = pc.position(i);
    pc.value[i] *= 1.0f + 0.4f * std::sin(7.0f * x[0]) * std::cos(5.0f * x[1]) + 0.3f * std::tanh(pc.value[i] / (2 * h));
  }
  LevelSetParams lp;
  lp.radius = 2.0f * h;
  return LevelSet<D>(pc, lp);
}

template <int D>
void check_march_from_perturbed(double r, float h) {
  LevelSet<D> ls = perturbed_sphere<D>(r, h);
  const double before = unit_gradient_fraction(ls, 0.02);
  const SurfaceSamples<D> P0 = project_near_interface(ls);
  const RedistanceReport rep = redistance(ls);
  const double after = unit_gradient_fraction(ls, 0.02);
  INFO("D=", D, " points ", ls.size(), ": unit-gradient fraction ", before, " -> ", after);
  CHECK(before < 0.1);
  // The target of the brief. Points near the band's edge have one-sided
  // fits whose gradient is biased by O(R^2 kappa^2); r / R >= 8 keeps that
  // bias below 0.02.
  CHECK(after >= 0.999);
  CHECK(rep.march.unconnected == 0);
  CHECK(rep.march.isolated == 0);
  CHECK(rep.projection.failed == 0);
  // Marching keeps the zero set where projection put it: the new field
  // vanishes at the old samples to within the fit error of a smooth
  // distance (~1e-2 h here; the perturbation itself would move a refit by
  // more than h / 10 if the march ignored P).
  double worst = 0.0;
  for (size_t i = 0; i < P0.size(); ++i) worst = std::max(worst, double(std::abs(ls.value(P0.position(i)))));
  CHECK(worst < 0.02 * h);
}

}  // namespace

TEST_CASE("march: a perturbed field becomes a distance on 99.9% of the points (2D and 3D)") {
  check_march_from_perturbed<2>(0.3, 0.01f);
  check_march_from_perturbed<3>(0.4, 0.025f);
}

TEST_CASE("march: values are the distance to the zero set throughout the band") {
  // A circle sampled with exact distances, then marched: the values must
  // stay exact to the fit error at the surface (projection) plus the
  // distance estimate's own error, everywhere in the band up to 3R.
  const Sphere<2> s(VecD<2>(0.5, 0.5), 0.3);
  SampleParams<2> sp;
  sp.spacing = 0.01f;
  sp.band = 0.06f;
  LevelSetParams lp;
  lp.radius = 0.02f;
  LevelSet<2> ls(sample_shape<2>(s, sp), lp);
  const RedistanceReport rep = redistance(ls);
  double worst = 0.0;
  for (size_t i = 0; i < ls.size(); ++i)
    worst = std::max(worst, std::abs(double(ls.points().value[i]) - s.sdf(ls.points().position(i).cast<double>())));
  // 1e-4 = h / 100: the MLS zero set of a circle with R / r = 1/15 is good
  // to ~2e-5; a Euclidean distance to the nearest sample would be off by
  // up to ~rho^2 / 2d ~ 1e-3 at d = R.
  CHECK(worst < 1e-4);
  CHECK(rep.march.marched == ls.size());

  // A torus (curvature varies along the surface): the sample the heap hands
  // on is not the closest one, and the osculating sphere of a sample off to
  // the side is the wrong one. Measured: 4.7e-4 with the exact search (the
  // MLS zero set's own error at R / r = 1/3), 1.4e-3 without.
  const Torus t(Vec3d(0.5, 0.5, 0.5), 0.3, 0.12);
  SampleParams<3> st;
  st.spacing = 0.02f;
  st.band = 0.12f;
  LevelSetParams lt;
  lt.radius = 0.04f;
  LevelSet<3> torus(sample_shape<3>(t, st), lt);
  const RedistanceReport rt = redistance(torus);
  CHECK(rt.march.corrected > 0);
  double wt = 0.0;
  for (size_t i = 0; i < torus.size(); ++i)
    wt = std::max(wt, std::abs(double(torus.points().value[i]) - t.sdf(torus.points().position(i).cast<double>())));
  CHECK(wt < 8e-4);
}

TEST_CASE("march: PDE reinitialisation improves a perturbed field but cannot undo a wrong-signed gradient") {
  // Benign case: a scaled distance.
  LevelSet<2> ls = perturbed_sphere<2>(0.3, 0.01f);
  const double before = unit_gradient_fraction(ls, 0.02);
  const ReinitReport rr = reinitialize(ls);
  CHECK(rr.iterations == 20);
  CHECK(unit_gradient_fraction(ls, 0.02) > 0.9);
  CHECK(before < 0.1);

  // Thesis fig. 3.1: beyond a = 3h outside the circle the data decreases
  // away from the interface (phi = 2a - d), so the gradient points the
  // wrong way. The semi-Lagrangian step looks "towards the interface" along
  // that gradient, i.e. outwards, and the wrong branch is a steady state.
  const double a = 0.03;
  const Sphere<2> s(VecD<2>(0.5, 0.5), 0.3);
  SampleParams<2> sp;
  sp.spacing = 0.01f;
  sp.band = 0.06f;
  PointCloud<2> pc = sample_shape<2>(s, sp);
  for (auto& v : pc.value)
    if (v > a) v = float(2 * a) - v;
  LevelSetParams lp;
  lp.radius = 0.02f;
  LevelSet<2> bad_reinit(pc, lp), bad_march(pc, lp);
  reinitialize(bad_reinit);
  redistance(bad_march);
  double err_reinit = 0.0, err_march = 0.0;
  for (size_t i = 0; i < bad_reinit.size(); ++i) {
    const double d = s.sdf(bad_reinit.points().position(i).cast<double>());
    if (d > 1.5 * a) err_reinit = std::max(err_reinit, std::abs(bad_reinit.points().value[i] - d));
  }
  for (size_t i = 0; i < bad_march.size(); ++i) {
    const double d = s.sdf(bad_march.points().position(i).cast<double>());
    if (d > 1.5 * a) err_march = std::max(err_march, std::abs(bad_march.points().value[i] - d));
  }
  INFO("errors beyond 1.5a: reinit ", err_reinit, ", march ", err_march);
  CHECK(err_reinit > 0.01);  // the kink stays: values ~ 2a - d instead of d
  CHECK(err_march < 1e-4);
}

TEST_CASE("march: isolated and unconnected points are reported and get finite values") {
  const Sphere<2> s(VecD<2>(0.5, 0.5), 0.3);
  SampleParams<2> sp;
  sp.spacing = 0.01f;
  sp.band = 0.06f;
  PointCloud<2> pc = sample_shape<2>(s, sp);
  pc.push_back(Vec2f(3.0f, 3.0f), 1.0f);      // isolated
  pc.push_back(Vec2f(-2.0f, 0.5f), 1.0f);     // a pair: not isolated, but not connected
  pc.push_back(Vec2f(-2.005f, 0.5f), 1.0f);
  LevelSetParams lp;
  lp.radius = 0.02f;
  LevelSet<2> ls(pc, lp);
  const RedistanceReport rep = redistance(ls);
  CHECK(rep.march.isolated == 1);
  CHECK(rep.march.unconnected == 3);
  for (size_t i = 0; i < ls.size(); ++i) {
    const Vec2f x = ls.points().position(i);
    const float v = ls.points().value[i];
    REQUIRE(std::isfinite(v));
    // The widened search finds the nearest sample at any distance: the
    // value is the distance to the circle to within its sampling.
    if (x.x() > 2.0f || x.x() < -1.0f) CHECK(std::abs(v - float(s.sdf(x.cast<double>()))) < 1e-3f);
  }

  // No interface at all: values kept, every point counted.
  PointCloud<2> outside;
  for (int i = 0; i < 50; ++i) outside.push_back(Vec2f(0.01f * i, 0.0f), 0.5f);
  LevelSet<2> none(outside, lp);
  const RedistanceReport r2 = redistance(none);
  CHECK(r2.projection.candidates == 0);
  CHECK(r2.march.unconnected == 50);
  for (float v : none.points().value) CHECK(v == 0.5f);
}

TEST_CASE("march: projection reaches the stated tolerance and reports failures") {
  const Sphere<3> s(Vec3d(0.5, 0.5, 0.5), 0.3);
  SampleParams<3> sp;
  sp.spacing = 0.04f;
  sp.band = 0.24f;
  LevelSetParams lp;
  lp.radius = 0.08f;
  const LevelSet<3> ls(sample_shape<3>(s, sp), lp);
  ProjectionParams pp;
  ProjectionReport rep;
  const SurfaceSamples<3> P = project_near_interface(ls, pp, &rep);
  CHECK(rep.failed == 0);
  CHECK(rep.projected == P.size());
  CHECK(rep.max_residual <= pp.tolerance * lp.radius);
  for (size_t i = 0; i < P.size(); ++i) {
    CHECK(std::abs(ls.value(P.position(i))) <= pp.tolerance * lp.radius);
    CHECK(std::abs(P.normal_of(i).norm() - 1.0f) < 1e-5f);
  }
  // Outside every support: fails, no NaN.
  Vec3f x(5, 5, 5);
  CHECK_FALSE(project_to_zero_set<3>(ls, x, nullptr, pp));
}

TEST_CASE("march: bad input is rejected") {
  PointCloud<2> pc;
  pc.push_back(Vec2f(0, 0), -0.1f);
  pc.push_back(Vec2f(0.01f, 0), 0.1f);
  NeighborGrid<2> grid;
  grid.sort(pc, 0.02f);
  SurfaceSamples<2> P;
  CHECK_THROWS_WITH_AS(march_distances(pc, grid, -1.0f, P), "march: kernel radius must be positive and finite", Error);
  CHECK_THROWS_WITH_AS(march_distances(pc, grid, 0.02f, P, std::nanf("")),
                       "march: exact_radius must be non-negative and finite", Error);
  PointCloud<2> other = pc;
  other.push_back(Vec2f(1, 1), 0.0f);
  CHECK_THROWS_WITH_AS(march_distances(other, grid, 0.02f, P), "march: the grid does not index this cloud", Error);
  LevelSetParams lp;
  lp.radius = 0.02f;
  LevelSet<2> ls(pc, lp);
  ReinitParams rp;
  rp.iterations = 0;
  CHECK_THROWS_WITH_AS(reinitialize(ls, rp), "reinitialisation: iterations must be at least 1", Error);
}
