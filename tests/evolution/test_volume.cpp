// The volume (area) measure against exact volumes: the quadrature alone on
// analytic shapes, and on sampled level sets.
#include "pbls/base/error.h"
#include "pbls/core/sampling.h"
#include "pbls/evolution/volume.h"

#include <doctest/doctest.h>

#include <cmath>

using namespace pbls;

TEST_CASE("volume: the quadrature is exact to 4e-5 on a sphere, a torus and a disk") {
  const Sphere<3> sphere(Vec3d(0.35, 0.35, 0.35), 0.15);
  const Torus torus(Vec3d(0, 0, 0), 0.3, 0.1);
  const Sphere<2> disk(VecD<2>(0.5, 0.75), 0.15);
  VolumeParams vp;
  // Cells of r/15 to r/60. With the zero-second-moment smoothing the error
  // is at most 3e-5 relative from the coarsest on (measured; a plain
  // smoothstep is 6e-3 high at r/15, biased by the total curvature).
  for (float cell : {0.01f, 0.005f, 0.0025f}) {
    vp.cell = cell;
    const double es = measure_volume<3>(sphere, vp).volume / sphere.volume() - 1.0;
    const double et = measure_volume<3>(torus, vp).volume / torus.volume() - 1.0;
    const double ed = measure_volume<2>(disk, vp).volume / disk.volume() - 1.0;
    INFO("cell ", cell, ": sphere ", es, " torus ", et, " disk ", ed);
    CHECK(std::abs(es) < 4e-5);
    CHECK(std::abs(et) < 4e-5);
    CHECK(std::abs(ed) < 4e-5);
  }
  // The indicator (the same sum at twice the cell) is of the size of the
  // coarser sum's error: small here, large where the shape has features at
  // the cell scale.
  vp.cell = 0.005f;
  const VolumeEstimate e = measure_volume<3>(sphere, vp);
  CHECK(e.indicator() < 1e-4 * sphere.volume());
}

TEST_CASE("volume: a sampled level set measures its shape's volume, hollow or filled") {
  const Sphere<3> s(Vec3d(0.35, 0.35, 0.35), 0.15);
  for (SampleFill fill : {SampleFill::Band, SampleFill::Inside}) {
    SampleParams<3> sp;
    sp.spacing = 0.01f;
    sp.band = 0.06f;
    sp.fill = fill;
    LevelSetParams lp;
    lp.radius = 0.02f;
    const LevelSet<3> ls(sample_shape<3>(s, sp), lp);
    const VolumeEstimate e = measure_volume(ls);
    INFO("fill ", int(fill), ": relative error ", e.volume / s.volume() - 1.0, " evaluations ", e.evaluations);
    // MLS value error on this sphere (R / r = 0.13) is ~1e-5 of r; with the
    // quadrature's 1e-5 the total stays below 5e-5. The band sample's empty
    // core must count as inside (nearest-point extrapolation).
    CHECK(std::abs(e.volume / s.volume() - 1.0) < 5e-5);
    CHECK(e.decided_blocks > 0);
    // unsupported_outside (what a fluid surface's measure uses): the filled
    // sample is measured bit for bit as before (every cell inside is
    // supported). The band's core beyond the deepest points' support, a
    // ball of radius rc = r - band - R = 0.07 (10% of the sphere), is no
    // longer inside, except where a block of 8^3 cells touched only by
    // negative supports is decided inside as a whole (volume.h): the core
    // can shrink by up to a block's diagonal, 0.069, so the shell measures
    // between 0.898 (1% slack below) and, asked, under 0.99 (measured 0.973).
    VolumeParams vp;
    vp.unsupported_outside = true;
    const double u = measure_volume(ls, vp).volume;
    float deepest = 0.0f;
    for (const float v : ls.points().value) deepest = std::min(deepest, v);
    const double rc = 0.15 + double(deepest) - 0.02;
    const double shell = 1.0 - std::pow(rc / 0.15, 3.0);
    INFO("unsupported outside: ", u / s.volume(), " of the sphere; the shell alone ", shell);
    if (fill == SampleFill::Inside) {
      CHECK(u == e.volume);
    } else {
      CHECK(u / s.volume() > shell - 0.01);
      CHECK(u / s.volume() < 0.99);
    }
  }
  // 2D: a disk's area.
  const Sphere<2> d(VecD<2>(0.5, 0.75), 0.15);
  SampleParams<2> sp;
  sp.spacing = 0.005f;
  LevelSetParams lp;
  lp.radius = 0.01f;
  const LevelSet<2> ls(sample_shape<2>(d, sp), lp);
  CHECK(std::abs(measure_volume(ls).volume / d.volume() - 1.0) < 5e-5);
}

TEST_CASE("volume: empty space connected to the domain's boundary is outside") {
  // A disk's band plus a clump of 30 coincident-ish points with value -0.01
  // far from it: their fits are constant (no slope), so the nearest-point
  // extrapolation calls everything near them inside. The empty region
  // around them reaches the boundary of the domain and must count as
  // outside. What remains are the blocks of 8 x 8 cells the clump's support
  // touches (at most 4), decided inside because every fit reaching them is
  // negative (their corners beyond the supports take that sign too, as
  // documented): at most 4 x 1.6e-3 over the disk's area (measured 2.5e-3). Without the boundary rule the empty space the
  // clump is nearest to, a good part of the domain, counts as inside.
  const Sphere<2> d(VecD<2>(0.3, 0.3), 0.15);
  SampleParams<2> sp;
  sp.spacing = 0.01f;
  sp.band = 0.06f;
  PointCloud<2> pc = sample_shape<2>(d, sp);
  for (int k = 0; k < 30; ++k) pc.push_back(Vec2f(0.9f + 1e-4f * float(k % 5), 0.9f + 1e-4f * float(k / 5)), -0.01f);
  LevelSetParams lp;
  lp.radius = 0.02f;
  const LevelSet<2> ls(pc, lp);
  const VolumeEstimate e = measure_volume(ls);
  const double block = (8 * 0.005) * (8 * 0.005);
  INFO("area ", e.volume, ", disk ", d.volume());
  CHECK(e.exterior_blocks > 0);
  CHECK(e.volume > d.volume());
  CHECK(e.volume < d.volume() + 4 * block);
}

TEST_CASE("volume: bad parameters") {
  const Sphere<3> s(Vec3d(0, 0, 0), 1.0);
  VolumeParams vp;
  CHECK_THROWS_WITH_AS(measure_volume<3>(s, vp), "volume: the cell size must be given for an analytic shape", Error);
  vp.cell = -1.0f;
  CHECK_THROWS_WITH_AS(measure_volume<3>(s, vp), "volume: cell size must be positive and finite", Error);
  vp.cell = 0.1f;
  vp.smoothing = std::nanf("");
  CHECK_THROWS_WITH_AS(measure_volume<3>(s, vp), "volume: smoothing must be positive and finite", Error);
}
