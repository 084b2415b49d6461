// The AVX2+FMA kernels against the baseline ones (simd.h): both must give
// the same fits and Dolbow sums up to float rounding, on any cloud, with
// and without per-point radii, in 2D and 3D.
//
// Tolerances. The two versions differ only in rounding: FMA contraction,
// the order of the float sums (eight lanes, then a horizontal sum) and the
// Wendland weight's 4 q + 1, a few float ulps of unit-scale values. Measured
// on these clouds: at most 1.2e-7 in values, 7e-8 / R in gradients and
// 1.3e-8 / R^2 in Hessians. The bounds, 1e-6, 1e-6 / R and 1e-6 / R^2, leave
// a margin of eight and more; a wrong lane, a dropped tail or a wrong
// coefficient in either version moves a value by the size of a term, 1e-3
// and more.
#include "pbls/core/level_set.h"
#include "pbls/core/sampling.h"
#include "pbls/core/simd.h"
#include "pbls/base/rng.h"

#include <doctest/doctest.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <optional>
#include <string>

using namespace pbls;

namespace {

bool has_avx2() { return cpu_simd() == Simd::Avx2Fma; }

// Sets the kernels for one scope and restores the CPU's choice after.
struct UseSimd {
  explicit UseSimd(Simd s) { set_simd(s); }
  ~UseSimd() { set_simd(cpu_simd()); }
};

template <int D>
PointCloud<D> test_cloud(bool per_point_radius, float h) {
  const Sphere<D> sphere(VecD<D>::Zero(), 0.7);
  SampleParams<D> sp;
  sp.spacing = h;
  PointCloud<D> cloud = sample_shape<D>(sphere, sp);
  if (per_point_radius) {
    // Radii from 1.5 h to 2.5 h, varying over the cloud.
    Rng rng(7, 1);
    cloud.radius.resize(cloud.size());
    for (float& r : cloud.radius) r = h * (1.5f + rng.uniform());
  }
  return cloud;
}

struct Worst {
  double value = 0, gradient = 0, hessian = 0;
};

template <int D>
Worst compare_fits(const LevelSet<D>& a, const LevelSet<D>& b) {
  REQUIRE(a.size() == b.size());
  Worst w;
  for (int k = 0; k < D; ++k) REQUIRE(std::memcmp(a.points().pos[k].data(), b.points().pos[k].data(), a.size() * 4) == 0);
  for (size_t i = 0; i < a.size(); ++i) {
    REQUIRE(a.fit_kinds()[i] == b.fit_kinds()[i]);
    const Quadratic<D> qa = a.fit(i), qb = b.fit(i);
    w.value = std::max(w.value, double(std::abs(qa.constant() - qb.constant())));
    w.gradient = std::max(w.gradient, double((qa.gradient0() - qb.gradient0()).norm()));
    w.hessian = std::max(w.hessian, double((qa.hessian() - qb.hessian()).norm()));
  }
  return w;
}

template <int D>
void check_kernels_agree(bool per_point_radius) {
  const float h = D == 3 ? 0.05f : 0.02f, R = 2.0f * h;
  const PointCloud<D> cloud = test_cloud<D>(per_point_radius, h);
  LevelSetParams lp;
  lp.radius = R;
  std::optional<LevelSet<D>> fast, base;
  {
    UseSimd use(Simd::Avx2Fma);
    fast.emplace(cloud, lp);
  }
  {
    UseSimd use(Simd::Baseline);
    base.emplace(cloud, lp);
  }
  const Worst fits = compare_fits(*fast, *base);
  MESSAGE("fits: value ", fits.value, " gradient*R ", fits.gradient * R, " hessian*R^2 ", fits.hessian * R * R);
  CHECK(fits.value < 1e-6);
  CHECK(fits.gradient < 1e-6 / R);
  CHECK(fits.hessian < 1e-6 / (R * R));

  // Dolbow sums at random points about the surface, each version on its
  // own fits and on the same fits.
  Rng rng(8, 1);
  Worst sums;
  int evaluated = 0;
  for (int t = 0; t < 4000; ++t) {
    Vec<D> x;
    for (int k = 0; k < D; ++k) x[k] = rng.uniform(-0.8f, 0.8f);
    DolbowSums<D> sa, sb, sc;
    {
      UseSimd use(Simd::Avx2Fma);
      fast->sums_all(x, sa);
      DolbowSums<D> v, g;
      fast->sums_value(x, v);
      fast->sums_gradient(x, g);
      CHECK(v.P == sa.P);
      CHECK(g.G == sa.G);
    }
    {
      UseSimd use(Simd::Baseline);
      fast->sums_all(x, sb);
      base->sums_all(x, sc);
    }
    CHECK(std::abs(sa.count - sb.count) <= 1);
    if (!(sa.W > 0.0f) || !(sb.W > 0.0f)) continue;
    ++evaluated;
    CHECK(std::abs(sa.W - sb.W) <= 1e-6f * std::max(1.0f, sa.W));
    // phi, grad phi and the Hessian of the Dolbow average (eq. 2.9, 2.11).
    for (const DolbowSums<D>* o : {&sb, &sc}) {
      sums.value = std::max(sums.value, double(std::abs(sa.P / sa.W - o->P / o->W)));
      sums.gradient = std::max(sums.gradient, double((sa.G / sa.W - o->G / o->W).norm()));
      sums.hessian = std::max(sums.hessian, double((sa.H / sa.W - o->H / o->W).norm()));
    }
  }
  MESSAGE("sums: value ", sums.value, " gradient*R ", sums.gradient * R, " hessian*R^2 ", sums.hessian * R * R,
          " over ", evaluated);
  CHECK(evaluated > 500);
  CHECK(sums.value < 1e-6);
  CHECK(sums.gradient < 1e-6 / R);
  CHECK(sums.hessian < 1e-6 / (R * R));
}

}  // namespace

TEST_CASE("simd: the kernels in use are the CPU's best, and set_simd switches them") {
  CHECK(active_simd() == cpu_simd());
  // The qemu tests (tests/CMakeLists.txt) run this on an emulated CPU
  // without AVX2 and say so here: the detection must see it.
  if (const char* expect = std::getenv("PBLS_EXPECT_SIMD"))
    CHECK(std::string(to_string(cpu_simd())) == std::string(expect));
  {
    UseSimd use(Simd::Baseline);
    CHECK(active_simd() == Simd::Baseline);
    CHECK_FALSE(use_avx2_fma());
  }
  CHECK(active_simd() == cpu_simd());
  if (has_avx2()) {
    UseSimd use(Simd::Avx2Fma);
    CHECK(use_avx2_fma());
  } else {
    CHECK_THROWS_WITH(set_simd(Simd::Avx2Fma), "simd: this CPU (or its OS) does not support AVX2 and FMA");
  }
}

TEST_CASE("simd: AVX2+FMA and baseline kernels agree, 3D" * doctest::skip(!has_avx2())) {
  check_kernels_agree<3>(false);
  check_kernels_agree<3>(true);
}

TEST_CASE("simd: AVX2+FMA and baseline kernels agree, 2D and 1D" * doctest::skip(!has_avx2())) {
  check_kernels_agree<2>(false);
  check_kernels_agree<2>(true);
  // 1D sums are the plain loop in both; the normal equations are not.
  check_kernels_agree<1>(false);
}
