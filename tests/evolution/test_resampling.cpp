// Resampling: what it conserves (sample positions and normals, the surface
// to the Hermite error, the volume) and what density it keeps.
#include "pbls/base/error.h"
#include "pbls/evolution/marching.h"
#include "pbls/evolution/resampling.h"
#include "pbls/core/sampling.h"
#include "pbls/evolution/volume.h"

#include <doctest/doctest.h>

#include <cmath>
#include <map>
#include <numbers>

using namespace pbls;

namespace {

// Samples on a circle of radius r about (0.5, 0.5) at angular spacing dtheta.
SurfaceSamples<2> circle_samples(double r, double dtheta, uint32_t gen) {
  SurfaceSamples<2> P;
  const int n = int(std::round(2 * std::numbers::pi / dtheta));
  for (int k = 0; k < n; ++k) {
    const double a = 2 * std::numbers::pi * k / n;
    const Vec2f nrm(float(std::cos(a)), float(std::sin(a)));
    P.push_back(Vec2f(0.5f, 0.5f) + float(r) * nrm, nrm, gen);
  }
  return P;
}

}  // namespace

TEST_CASE("resampling: P keeps every old sample untouched and fills holes on the surface") {
  const double r = 0.3, s = 0.005;
  // Stretched: spacing 2.5 s (holes), as a flow leaves it.
  SurfaceSamples<2> P = circle_samples(r, 2.5 * s / r, 0);
  const SurfaceSamples<2> old = P;
  SurfaceResampleParams sp;
  sp.spacing = float(s);
  const SurfaceResampleReport rep = resample_surface(P, sp, 7);
  CHECK(rep.removed == 0);
  CHECK(rep.inserted == old.size());
  // Conserved: the old samples, bit for bit, in order, first.
  for (size_t i = 0; i < old.size(); ++i) {
    CHECK(P.position(i) == old.position(i));
    CHECK(P.normal_of(i) == old.normal_of(i));
    CHECK(P.generation[i] == 0);
  }
  // Inserted samples lie on the circle to the Hermite midpoint's error
  // r theta^4 ~ 1e-7 (theta = half the angle between neighbours); the
  // chord midpoint would be r theta^2 / 2 = 6.5e-5 inside. Float positions
  // near 0.8 carry ~6e-8 of rounding.
  double worst = 0.0;
  for (size_t i = old.size(); i < P.size(); ++i) {
    CHECK(P.generation[i] == 7);
    worst = std::max(worst, std::abs((P.position(i).cast<double>() - VecD<2>(0.5, 0.5)).norm() - r));
    CHECK(std::abs(P.normal_of(i).norm() - 1.0f) < 1e-6f);
  }
  CHECK(worst < 1e-6);
}

TEST_CASE("resampling: clumps lose their youngest samples, never the carried ones") {
  SurfaceSamples<2> P = circle_samples(0.3, 0.004 / 0.3, 0);
  const size_t n0 = P.size();
  // Younger near-duplicates of every other sample, and an opposite-facing
  // sample at the same place (the other side of a thin sheet: kept).
  for (size_t i = 0; i < n0; i += 2) P.push_back(P.position(i) + Vec2f(1e-4f, 0), P.normal_of(i), 3);
  P.push_back(P.position(1), -P.normal_of(1), 3);
  SurfaceResampleParams sp;
  sp.spacing = 0.005f;
  const SurfaceResampleReport rep = resample_surface(P, sp, 4);
  CHECK(rep.removed == (n0 + 1) / 2);
  for (size_t i = 0; i < n0; ++i) CHECK(P.generation[i] == 0);
  size_t opposite = 0;
  for (size_t i = 0; i < P.size(); ++i) opposite += P.normal_of(i).dot(P.normal_of(1)) < -0.99f;
  CHECK(opposite >= 1);
}

TEST_CASE("resampling: the band keeps 1 to 2 points per cell and a march over it conserves the volume") {
  const Sphere<3> s(Vec3d(0.5, 0.5, 0.5), 0.2);
  SampleParams<3> sp;
  sp.spacing = 0.02f;
  sp.band = 0.12f;
  LevelSetParams lp;
  lp.radius = 0.04f;
  const LevelSet<3> ls(sample_shape<3>(s, sp), lp);
  const double v0 = measure_volume(ls).volume;
  const SurfaceSamples<3> P = project_near_interface(ls);
  // A cloud with a hole (points with x < 0.5 removed), a far point and a
  // triple clump.
  PointCloud<3> pc;
  for (size_t i = 0; i < ls.size(); ++i)
    if (ls.points().pos[0][i] >= 0.5f) pc.push_back(ls.points().position(i), ls.points().value[i]);
  pc.push_back(Vec3f(3, 3, 3), 1.0f);
  for (int k = 0; k < 3; ++k) pc.push_back(Vec3f(0.701f + 1e-4f * k, 0.5f, 0.5f), 0.0f);
  BandResampleParams bp;
  bp.spacing = 0.02f;
  bp.band = 0.12f;
  const BandResampleReport rep = resample_band(pc, P, bp, lp.radius);
  CHECK(rep.removed_far >= 1);
  CHECK(rep.removed_clumped >= 1);
  CHECK(rep.inserted > 0);
  CHECK(rep.after == pc.size());
  // Every band cell has 1 or 2 points.
  std::map<std::array<int, 3>, int> count;
  for (size_t i = 0; i < pc.size(); ++i) {
    std::array<int, 3> c;
    for (int k = 0; k < 3; ++k) c[k] = int(std::floor(pc.pos[k][i] / bp.spacing));
    ++count[c];
  }
  for (const auto& [c, n] : count) CHECK(n <= bp.max_per_cell);
  CHECK(count.size() == rep.band_cells);
  // March and refit: the volume is that of the original field (the zero set
  // is P's): measured 2e-6; the MLS refit of a sphere at R / r = 0.2 moves
  // the zero set by ~1e-5 r.
  NeighborGrid<3> grid;
  grid.sort(pc, lp.radius);
  pc.value = march_distances(pc, grid, lp.radius, P).values;
  const double v1 = measure_volume(LevelSet<3>(pc, lp)).volume;
  CHECK(std::abs(v1 / v0 - 1.0) < 1e-4);
}

TEST_CASE("resampling: bad parameters") {
  SurfaceSamples<2> P = circle_samples(0.3, 0.01, 0);
  SurfaceResampleParams sp;
  CHECK_THROWS_WITH_AS(resample_surface(P, sp, 1), "surface resampling: spacing must be positive and finite", Error);
  sp.spacing = 0.01f;
  sp.insert_factor = 0.8f;
  CHECK_THROWS_AS(resample_surface(P, sp, 1), Error);
  PointCloud<2> pc;
  BandResampleParams bp;
  CHECK_THROWS_WITH_AS(resample_band(pc, P, bp, 0.02f), "band resampling: spacing must be positive and finite", Error);
}
