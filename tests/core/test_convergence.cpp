// Convergence of Dolbow interpolation on analytic shapes under refinement.
//
// For a quadratic MLS fit of a smooth field with kernel radius R = 2h the
// local Taylor error is O(R^3) in the value, O(R^2) in the gradient and O(R)
// in the Hessian; Dolbow blending of such fits keeps those orders. The issue
// asks at least 2.5, 1.5 and 0.8: the expected 3, 2 and 1 less a margin for
// the noise that random jitter puts into a max-error measure over three
// levels. Errors are the maxima over 4000 probes within h of the surface.
#include "pbls/testing/accuracy.h"

#include <doctest/doctest.h>

#include <cstdio>

using namespace pbls;

namespace {
void print(const char* name, const ConvergenceStudy& st) {
  for (const auto& l : st.levels)
    std::printf("%s h=%.4f n=%zu  value %.3e  gradient %.3e  curvature %.3e\n", name, l.spacing, l.points,
                l.accuracy.value.max, l.accuracy.gradient.max, l.accuracy.curvature.max);
  std::printf("%s orders: value %.2f gradient %.2f curvature %.2f\n", name, st.value_order, st.gradient_order,
              st.curvature_order);
}
}  // namespace

TEST_CASE("convergence: unit sphere, h = 0.1, 0.05, 0.025, R = 2h") {
  const Sphere<3> sphere(Vec3d::Zero(), 1.0);
  const ConvergenceStudy st = convergence_study<3>(sphere, ConvergenceParams{});
  print("sphere", st);
  CHECK(st.value_order >= 2.5);
  CHECK(st.gradient_order >= 1.5);
  CHECK(st.curvature_order >= 0.8);
  // Errors must also fall level by level, not only on average.
  for (size_t i = 1; i < st.levels.size(); ++i) {
    CHECK(st.levels[i].accuracy.value.max < st.levels[i - 1].accuracy.value.max);
    CHECK(st.levels[i].accuracy.curvature.max < st.levels[i - 1].accuracy.curvature.max);
  }
  // The finest level is accurate in absolute terms (kappa = 2 here).
  CHECK(st.levels.back().accuracy.value.max < 1e-4);
  CHECK(st.levels.back().accuracy.curvature.max < 0.05);
}

TEST_CASE("convergence: torus R = 1, r = 0.4 (curvature varies from -0.95 to 3.2)") {
  const Torus torus(Vec3d::Zero(), 1.0, 0.4);
  const ConvergenceStudy st = convergence_study<3>(torus, ConvergenceParams{});
  print("torus", st);
  CHECK(st.value_order >= 2.5);
  CHECK(st.gradient_order >= 1.5);
  CHECK(st.curvature_order >= 0.8);
}

TEST_CASE("convergence: circle in 2D, full-cell jitter") {
  const Sphere<2> circle(VecD<2>::Zero(), 1.0);
  ConvergenceParams p;
  p.spacings = {0.04, 0.02, 0.01};
  p.jitter = 1.0f;
  const ConvergenceStudy st = convergence_study<2>(circle, p);
  print("circle", st);
  CHECK(st.value_order >= 2.5);
  CHECK(st.gradient_order >= 1.5);
  CHECK(st.curvature_order >= 0.8);
}
