// LevelSet::release_refit_data: what a renderer keeps of a level set.
//
// What is guarded. (1) Releasing frees the values, fit kinds and input
// permutation (their bytes leave memory()), keeps size(), refuses refits
// with a clear error, and leaves the Dolbow interpolant bit for bit as it
// was. (2) A per-point radius column equal to the default radius is
// dropped, the surface a rounding apart. (3) With positions_16bit the
// positions are 16-bit offsets within their grid cell: each coordinate
// moves by at most half the lattice step (cell / 65536), the one decode
// rule gives the same floats through position(i) and a PositionCursor, the
// AVX2 and baseline sums on the compact positions agree to float rounding
// (the same tolerances as test_simd.cpp), and phi moves by at most the
// analysed bound |grad phi| * sqrt(D) * step / 2 plus float rounding.
#include "pbls/core/level_set.h"
#include "pbls/core/sampling.h"
#include "pbls/core/shapes.h"
#include "pbls/core/simd.h"
#include "pbls/base/error.h"
#include "pbls/base/rng.h"

#include <doctest/doctest.h>

#include <cmath>
#include <cstring>

using namespace pbls;

namespace {

struct UseSimd {
  explicit UseSimd(Simd s) { set_simd(s); }
  ~UseSimd() { set_simd(cpu_simd()); }
};

template <int D>
LevelSet<D> sphere_level_set(float h, bool per_point_radius) {
  const Sphere<D> sphere(VecD<D>::Zero(), 0.7);
  SampleParams<D> sp;
  sp.spacing = h;
  PointCloud<D> cloud = sample_shape<D>(sphere, sp);
  LevelSetParams lp;
  lp.radius = 2.0f * h;
  if (per_point_radius) cloud.radius.assign(cloud.size(), lp.radius);
  return LevelSet<D>(std::move(cloud), lp);
}

template <int D>
Vec<D> random_point(Rng& rng) {
  Vec<D> x;
  for (int k = 0; k < D; ++k) x[k] = rng.uniform(-0.8f, 0.8f);
  return x;
}

template <int D>
void check_positions_16bit() {
  const float h = D == 3 ? 0.05f : 0.02f;
  const LevelSet<D> full = sphere_level_set<D>(h, false);
  LevelSet<D> compact = full;
  compact.release_refit_data(true);
  REQUIRE(compact.compact_positions());
  REQUIRE(compact.size() == full.size());
  const float cell = full.grid().cell_size();
  const float step = compact.position_step();
  CHECK(step == std::ldexp(cell, -16));
  // Rounding to nearest: half a step, plus the float rounding of the
  // decode (a few ulps of the coordinates, |x| < 1 here: 2^-22).
  const float bound = 0.5f * step + std::ldexp(1.0f, -22);
  CHECK(compact.position_rounding() <= bound);
  CHECK(compact.position_rounding() > 0.0f);
  typename LevelSet<D>::PositionCursor at(compact);
  float worst = 0.0f;
  for (size_t i = 0; i < full.size(); ++i) {
    const Vec<D> p = compact.position(i), q = at(uint32_t(i)), o = full.points().position(i);
    for (int k = 0; k < D; ++k) {
      REQUIRE(std::memcmp(&p[k], &q[k], sizeof(float)) == 0);  // one decode rule
      worst = std::max(worst, std::abs(p[k] - o[k]));
    }
  }
  CHECK(worst == compact.position_rounding());
  // 6 bytes a point in 3D (2 per axis) plus the columns' padding.
  CHECK(compact.memory().positions == (full.size() + FitStorage<D>::kPad) * D * sizeof(uint16_t));
  CHECK(compact.points().pos[0].empty());

  // Dolbow sums on the compact positions: AVX2 against baseline, and the
  // compact surface against the float one.
  Rng rng(11, 3);
  int evaluated = 0;
  double simd_value = 0, simd_gradient = 0, moved = 0;
  const float R = compact.radius();
  for (int t = 0; t < 4000; ++t) {
    const Vec<D> x = random_point<D>(rng);
    DolbowSums<D> a, b;
    {
      UseSimd use(Simd::Avx2Fma);
      compact.sums_all(x, a);
    }
    {
      UseSimd use(Simd::Baseline);
      compact.sums_all(x, b);
    }
    CHECK(std::abs(a.count - b.count) <= 1);
    if (!(a.W > 0.0f) || !(b.W > 0.0f)) continue;
    ++evaluated;
    simd_value = std::max(simd_value, double(std::abs(a.P / a.W - b.P / b.W)));
    simd_gradient = std::max(simd_gradient, double((a.G / a.W - b.G / b.W).norm()));
    const DolbowSample<D> f = full.template dolbow<kValue | kGradient>(x);
    const DolbowSample<D> c = compact.template dolbow<kValue>(x);
    if (f.count != c.count) continue;  // a point crossed a support's edge: phi is continuous there
    // |phi_c - phi_f| <= max_j |grad S_j| * |delta x_j|: the Dolbow mean
    // of S_j(x - x_j - delta_j) - S_j(x - x_j) (the weights move too, by
    // a relative |delta| |w'| / w, bounded here through the 1e-6 slack).
    moved = std::max(moved, double(std::abs(c.value - f.value)) / double(std::max(1.0f, f.gradient.norm())));
  }
  MESSAGE("D ", D, ": rounding ", compact.position_rounding(), " (step ", step, "), simd value ", simd_value,
          " gradient*R ", simd_gradient * R, ", phi moved ", moved, " over ", evaluated);
  CHECK(evaluated > 500);
  if (cpu_simd() == Simd::Avx2Fma) {
    CHECK(simd_value < 1e-6);
    CHECK(simd_gradient < 1e-6 / R);
  }
  // The analysis' bound (level_set.h) with a factor 4 for the weights'
  // motion and the gradient's variation over the support, plus rounding.
  CHECK(moved <= 4.0 * std::sqrt(double(D)) * 0.5 * double(step) + 1e-6);
}

}  // namespace

TEST_CASE("release: values, kinds and permutation are freed, the surface unchanged bit for bit") {
  const LevelSet<3> full = sphere_level_set<3>(0.05f, false);
  LevelSet<3> ls = full;
  ls.release_refit_data();
  CHECK_FALSE(ls.refittable());
  CHECK_FALSE(ls.compact_positions());
  CHECK(ls.size() == full.size());
  const LevelSet<3>::Memory a = full.memory(), b = ls.memory();
  CHECK(a.values == full.size() * sizeof(float));
  CHECK(b.values == 0);
  CHECK(b.kinds == 0);
  CHECK(b.permutation == 0);
  CHECK(a.total() - b.total() == a.values + a.kinds + a.permutation);
  CHECK(ls.input_index().empty());
  CHECK(ls.fit_kinds().empty());
  Rng rng(5, 1);
  for (int t = 0; t < 2000; ++t) {
    const Vec<3> x = random_point<3>(rng);
    const DolbowSample<3> p = full.dolbow<kValue | kGradient>(x), q = ls.dolbow<kValue | kGradient>(x);
    REQUIRE(std::memcmp(&p.value, &q.value, sizeof(float)) == 0);
    REQUIRE(p.gradient == q.gradient);
  }
  CHECK_THROWS_WITH_AS(ls.refit(), doctest::Contains("released for rendering"), Error);
  CHECK_THROWS_WITH_AS(ls.set_values(std::vector<float>(ls.size(), 0.0f)), doctest::Contains("set_values"), Error);
  CHECK_THROWS_AS(ls.mutable_values(), Error);
}

TEST_CASE("release: a radius column equal to the default radius is dropped, the surface a rounding apart") {
  const LevelSet<3> full = sphere_level_set<3>(0.05f, true);
  REQUIRE(full.has_point_radius());
  LevelSet<3> ls = full;
  ls.release_refit_data();
  CHECK_FALSE(ls.has_point_radius());
  CHECK(ls.memory().radii == 0);
  Rng rng(6, 1);
  double worst = 0;
  for (int t = 0; t < 2000; ++t) {
    const Vec<3> x = random_point<3>(rng);
    const float p = full.value(x), q = ls.value(x);
    CHECK(std::isfinite(p) == std::isfinite(q));
    if (std::isfinite(p)) worst = std::max(worst, double(std::abs(p - q)));
  }
  MESSAGE("radius column dropped: phi moved ", worst);
  // The weights differ by an ulp of q = |d| / r: phi by a few ulps of the
  // values it averages (|phi| < 0.4 here).
  CHECK(worst < 1e-6);
  // A varying radius column is kept.
  PointCloud<3> cloud = full.points();
  for (size_t i = 0; i < cloud.size(); ++i) cloud.radius[i] *= i % 2 ? 1.0f : 0.9f;
  LevelSetParams lp = full.params();
  LevelSet<3> varying(std::move(cloud), lp);
  varying.release_refit_data();
  CHECK(varying.has_point_radius());
}

TEST_CASE("release: 16-bit positions within the cell, 3D") { check_positions_16bit<3>(); }
TEST_CASE("release: 16-bit positions within the cell, 2D") { check_positions_16bit<2>(); }
