// Motion by mean curvature and in the normal direction (thesis sec. 4.3):
// a circle and a sphere follow r^2 = r0^2 - 2(D - 1) t, with an observed
// order under refinement; normal motion grows a circle at its speed.
#include "pbls/base/error.h"
#include "pbls/evolution/normal_flow.h"
#include "pbls/core/sampling.h"

#include <doctest/doctest.h>

#include <cmath>
#include <vector>

using namespace pbls;

namespace {

// Largest |r - r_exact(t)| over the projected surface samples at four
// checkpoints of a mean curvature flow from radius r0 to time T.
template <int D>
double curvature_flow_error(float h, double r0, double T) {
  const Sphere<D> s(VecD<D>::Constant(0.5), r0);
  SampleParams<D> sp;
  sp.spacing = h;
  sp.fill = SampleFill::Inside;
  LevelSetParams lp;
  lp.radius = 2.0f * h;
  LevelSet<D> ls(sample_shape<D>(s, sp), lp);
  double worst = 0.0;
  constexpr int kChecks = 4;
  for (int c = 1; c <= kChecks; ++c) {
    const NormalFlowReport rep = mean_curvature_flow(ls, T / kChecks, {});
    REQUIRE(rep.steps > 0);
    const double r_exact = std::sqrt(r0 * r0 - 2.0 * (D - 1) * T * c / kChecks);
    const SurfaceSamples<D> P = project_near_interface(ls);
    REQUIRE(P.size() > 0);
    for (size_t i = 0; i < P.size(); ++i)
      worst = std::max(worst, std::abs((P.position(i).template cast<double>() - VecD<D>::Constant(0.5)).norm() - r_exact));
  }
  return worst;
}

double slope(const std::vector<double>& h, const std::vector<double>& e) {
  return std::log(e.front() / e.back()) / std::log(h.front() / h.back());
}

}  // namespace

TEST_CASE("flow: a circle under mean curvature flow follows r^2 = r0^2 - 2t, converging under refinement") {
  // r0 = 0.25 shrinks to r0 / sqrt(2); h = 0.02 .. 0.01, R = 2h.
  const std::vector<double> hs{0.02, 0.014, 0.01};
  std::vector<double> err;
  for (double h : hs) err.push_back(curvature_flow_error<2>(float(h), 0.25, 0.25 * 0.25 / 4));
  const double order = slope(hs, err);
  INFO("max radius errors ", err[0], " ", err[1], " ", err[2], ", order ", order);
  // Measured: 2.6e-4, 1.2e-4, 7.6e-5 (order 1.8; the kappa estimate is
  // first order in R, its error largely cancels around the circle). A
  // flipped curvature sign grows the circle (error ~0.1), a missing |grad|
  // factor or a wrong factor 2 shows up as errors ~1e-2.
  CHECK(err.back() < 1.5e-4);
  CHECK(order > 1.2);
}

TEST_CASE("flow: a sphere under mean curvature flow follows r^2 = r0^2 - 4t, converging under refinement") {
  const std::vector<double> hs{0.05, 0.035, 0.025};
  std::vector<double> err;
  for (double h : hs) err.push_back(curvature_flow_error<3>(float(h), 0.25, 0.25 * 0.25 / 8));
  const double order = slope(hs, err);
  INFO("max radius errors ", err[0], " ", err[1], " ", err[2], ", order ", order);
  // Measured: 2.4e-3, 1.1e-3, 4.0e-4 (order 2.6) with R / r0 from 0.4 down
  // to 0.2.
  CHECK(err.back() < 8e-4);
  CHECK(order > 1.8);
}

TEST_CASE("flow: normal motion moves a circle outwards at its speed") {
  const Sphere<2> s(VecD<2>(0.5, 0.5), 0.2);
  SampleParams<2> sp;
  sp.spacing = 0.01f;
  sp.band = 0.1f;
  LevelSetParams lp;
  lp.radius = 0.02f;
  LevelSet<2> ls(sample_shape<2>(s, sp), lp);
  const double c = 0.5, T = 0.06;
  const NormalFlowReport rep = normal_motion(ls, c, T, {});
  CHECK(rep.steps > 0);
  CHECK(rep.remarches == rep.steps);  // every step redistances (normal_flow.h)
  const SurfaceSamples<2> P = project_near_interface(ls);
  double worst = 0.0;
  for (size_t i = 0; i < P.size(); ++i)
    worst = std::max(worst, std::abs((P.position(i).cast<double>() - VecD<2>(0.5, 0.5)).norm() - (0.2 + c * T)));
  // Redistance-and-shift is exact for the zero set of a distance; the error
  // is the fit's and the march's on a circle (~1e-5 each step).
  CHECK(worst < 1e-4);
}

TEST_CASE("flow: bad time steps are rejected") {
  const Sphere<2> s(VecD<2>(0.5, 0.5), 0.2);
  SampleParams<2> sp;
  sp.spacing = 0.02f;
  LevelSetParams lp;
  lp.radius = 0.04f;
  LevelSet<2> ls(sample_shape<2>(s, sp), lp);
  NormalFlowParams fp;
  CHECK_THROWS_WITH_AS(mean_curvature_flow(ls, -1.0, fp), "mean curvature flow: duration must be non-negative and finite, got -1", Error);
  CHECK_THROWS_AS(mean_curvature_flow(ls, std::nan(""), fp), Error);
  fp.dt = -0.1;
  CHECK_THROWS_WITH_AS(mean_curvature_flow(ls, 1.0, fp), "mean curvature flow: time step must be non-negative and finite, got -0.1", Error);
  fp.dt = 1.0;
  CHECK_THROWS_AS(mean_curvature_flow(ls, 1.0, fp), Error);  // above the stable bound
  try {
    mean_curvature_flow(ls, 1.0, fp);
  } catch (const Error& e) {
    CHECK(std::string(e.what()).find("exceeds the stable bound") != std::string::npos);
  }
  fp.dt = 0.0;
  CHECK_THROWS_AS(normal_motion(ls, std::numeric_limits<double>::infinity(), 1.0, fp), Error);
  CHECK_THROWS_AS(curvature_step(ls, 0.0), Error);
}
