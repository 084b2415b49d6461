// Degenerate and bad inputs: every fit stays finite and says what it is;
// bad values are rejected with the index of the point.
#include "pbls/base/error.h"
#include "pbls/core/level_set.h"
#include "pbls/base/rng.h"

#include <doctest/doctest.h>

#include <cmath>

using namespace pbls;

namespace {
template <int D>
void check_all_finite(const LevelSet<D>& ls) {
  for (size_t i = 0; i < ls.size(); ++i)
    for (float c : ls.fit(i).c) REQUIRE(std::isfinite(c));
}
}  // namespace

TEST_CASE("degenerate: coincident points keep the weighted mean and no slope") {
  PointCloud<3> c;
  for (int i = 0; i < 30; ++i) c.push_back(Vec3f(0.5f, 0.5f, 0.5f), 0.1f * float(i % 3));
  LevelSetParams lp;
  lp.radius = 0.1f;
  LevelSet<3> ls(c, lp);
  check_all_finite(ls);
  CHECK(ls.report().count(FitKind::Degenerate) == 30);
  for (size_t i = 0; i < ls.size(); ++i) {
    const Quadratic<3> q = ls.fit(i);
    CHECK(q.constant() == doctest::Approx(0.1f).epsilon(1e-5));  // mean of 0, 0.1, 0.2
    CHECK(q.gradient0().norm() == 0.0f);
  }
  const auto s = ls.dolbow<kValue | kGradient | kHessian>(Vec3f(0.52f, 0.5f, 0.5f));
  CHECK(s.valid());
  CHECK(std::isfinite(s.curvature()));
}

TEST_CASE("degenerate: points on a plane keep their in-plane slopes") {
  // s = 0.3 x - 0.2 y + 1 sampled on z = 0: the z slope is undetermined.
  PointCloud<3> c;
  Rng rng(3);
  for (int i = 0; i < 2000; ++i) {
    const float x = rng.uniform(-1, 1), y = rng.uniform(-1, 1);
    c.push_back(Vec3f(x, y, 0.0f), 0.3f * x - 0.2f * y + 1.0f);
  }
  LevelSetParams lp;
  lp.radius = 0.15f;
  LevelSet<3> ls(c, lp);
  check_all_finite(ls);
  CHECK(ls.report().count(FitKind::Degenerate) == ls.size());
  for (size_t i = 0; i < ls.size(); i += 13) {
    const Vec3f g = ls.fit(i).gradient0();
    CHECK(g.x() == doctest::Approx(0.3f).epsilon(1e-3));
    CHECK(g.y() == doctest::Approx(-0.2f).epsilon(1e-3));
    CHECK(g.z() == 0.0f);
  }
}

TEST_CASE("degenerate: an isolated point and a sparse region widen, then fall back") {
  PointCloud<3> c;
  Rng rng(4);
  for (int i = 0; i < 3000; ++i) {
    const Vec3f p(rng.uniform(0, 1), rng.uniform(0, 1), rng.uniform(0, 1));
    c.push_back(p, p.x() - 0.5f);
  }
  c.push_back(Vec3f(5, 5, 5), 4.5f);  // far from everything
  LevelSetParams lp;
  lp.radius = 0.12f;
  LevelSet<3> ls(c, lp);
  check_all_finite(ls);
  // Points near the cloud's faces have half a ball of neighbours: widened.
  CHECK(ls.report().count(FitKind::Widened) > 0);
  CHECK(ls.report().max_radius <= 3.0f * lp.radius * (1.0f + 1e-6f));
  // The isolated point: only itself within the capped radius -> its value.
  size_t iso = 0;
  for (size_t i = 0; i < ls.size(); ++i)
    if (ls.input_index()[i] == 3000) iso = i;
  CHECK(ls.fit_kinds()[iso] == FitKind::Degenerate);
  CHECK(ls.fit(iso).constant() == 4.5f);
  const auto s = ls.dolbow<kValue | kGradient>(Vec3f(5.01f, 5, 5));
  CHECK(s.valid());
  CHECK(s.value == doctest::Approx(4.5f));
  // Away from every point: no data, reported as such, never NaN.
  const auto none = ls.dolbow<kValue | kGradient>(Vec3f(3, 3, 3));
  CHECK_FALSE(none.valid());
  CHECK(none.value == std::numeric_limits<float>::infinity());
  CHECK(none.gradient.norm() == 0.0f);
}

TEST_CASE("bad input: NaN or Inf names the point, bad radius, empty cloud") {
  PointCloud<3> c;
  for (int i = 0; i < 40; ++i) c.push_back(Vec3f(float(i) * 0.01f, 0, 0), 0.0f);
  PointCloud<3> bad_value = c;
  bad_value.value[17] = std::nanf("");
  LevelSetParams lp;
  lp.radius = 0.05f;
  CHECK_THROWS_WITH_AS(LevelSet<3>(bad_value, lp), doctest::Contains("point 17: non-finite signed distance"),
                       pbls::Error);
  PointCloud<3> bad_pos = c;
  bad_pos.pos[1][23] = std::numeric_limits<float>::infinity();
  CHECK_THROWS_WITH_AS(LevelSet<3>(bad_pos, lp), doctest::Contains("point 23: non-finite position coordinate y"),
                       pbls::Error);
  PointCloud<3> bad_radius = c;
  bad_radius.enable_radius(0.05f);
  bad_radius.radius[5] = -1.0f;
  CHECK_THROWS_WITH_AS(LevelSet<3>(bad_radius, lp), doctest::Contains("point 5: kernel radius"), pbls::Error);
  LevelSetParams zero;
  zero.radius = 0.0f;
  CHECK_THROWS_WITH_AS(LevelSet<3>(c, zero), doctest::Contains("kernel radius must be positive"), pbls::Error);

  LevelSet<3> empty(PointCloud<3>{}, lp);
  CHECK(empty.size() == 0);
  CHECK_FALSE(empty.dolbow<kValue>(Vec3f::Zero()).valid());
  CHECK(empty.report().points == 0);

  // Values set later are checked too.
  LevelSet<3> ls(c, lp);
  std::vector<float> v(ls.size(), 0.0f);
  v[3] = std::numeric_limits<float>::infinity();
  CHECK_THROWS_WITH_AS(ls.set_values(v), doctest::Contains("point 3"), pbls::Error);
}

TEST_CASE("per-point kernel radii: small radii are honoured by fits and weights") {
  // Dense points with a small radius beside sparse points with the default.
  PointCloud<3> c;
  Rng rng(8);
  c.enable_radius(0.2f);
  for (int i = 0; i < 4000; ++i) {
    const Vec3f p(rng.uniform(0, 1), rng.uniform(0, 1), rng.uniform(0, 1));
    c.push_back(p, p.squaredNorm(), p.x() < 0.5f ? 0.1f : 0.2f);
  }
  LevelSetParams lp;
  lp.radius = 0.2f;
  LevelSet<3> ls(c, lp);
  CHECK(ls.grid().cell_size() == 0.2f);
  // |x|^2 is a quadratic: reproduced at every point whatever the radius.
  for (size_t i = 0; i < ls.size(); i += 17) {
    const Vec3f p = ls.points().position(i);
    CHECK(ls.fit(i).constant() == doctest::Approx(p.squaredNorm()).epsilon(1e-4));
  }
  const Vec3f x(0.3f, 0.6f, 0.5f);
  CHECK(ls.value(x) == doctest::Approx(x.squaredNorm()).epsilon(1e-4));
}
