// SegmentDolbow's packed records (segment_dolbow.h): gathering from the
// one-cache-line-per-point table must give the very same floats as
// gathering from the level set's columns, so the marcher's samples, and
// with them every hit, are unchanged bit for bit; and both must be the
// Dolbow interpolant of the level set (thesis eq. 2.9).
#include "segment_dolbow.h"
#include "render/tracing/level_set_geometry.h"

#include "pbls/base/rng.h"
#include "pbls/core/sampling.h"
#include "pbls/core/shapes.h"

#include <doctest/doctest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <memory>

using namespace pbls;
using namespace pbls::render;

namespace {

std::shared_ptr<const LevelSet<3>> sphere_level_set(bool per_point_radius) {
  const Sphere<3> sphere(Vec3d::Zero(), 1.0);
  SampleParams<3> sp;
  sp.spacing = 0.05f;
  PointCloud<3> pc = sample_shape<3>(sphere, sp);
  LevelSetParams lp;
  lp.radius = 0.1f;
  if (per_point_radius) {
    // Radii between 0.8 and 1.0 times the default, varying with the
    // index, so that a table that loses the per-point radius is caught.
    pc.enable_radius(lp.radius);
    for (size_t i = 0; i < pc.size(); ++i) pc.radius[i] = lp.radius * (0.8f + 0.2f * float(i % 7) / 6.0f);
  }
  return std::make_shared<const LevelSet<3>>(std::move(pc), lp);
}

bool same_bits(float a, float b) { return std::memcmp(&a, &b, sizeof a) == 0; }

void check_level_set(const LevelSet<3>& ls) {
  const SegmentDolbow::Records rec = SegmentDolbow::pack(ls);
  CHECK(reinterpret_cast<uintptr_t>(rec.get()) % 64 == 0);
  SegmentDolbow plain, packed;
  Rng rng(7);
  int compared = 0, defined = 0;
  for (int s = 0; s < 200; ++s) {
    // Segments of up to a kernel radius that cross the unit sphere's band.
    Vec3f dir(rng.uniform(-1.0f, 1.0f), rng.uniform(-1.0f, 1.0f), rng.uniform(-1.0f, 1.0f));
    dir.normalize();
    const Vec3f a = rng.uniform(0.9f, 1.1f) * dir;
    const Vec3f b = a + 0.1f * Vec3f(rng.uniform(-1.0f, 1.0f), rng.uniform(-1.0f, 1.0f), rng.uniform(-1.0f, 1.0f));
    plain.gather(ls, a, b);
    packed.gather(ls, a, b, &rec);
    REQUIRE(plain.size() == packed.size());
    for (int k = 0; k <= 8; ++k) {
      const Vec3f x = a + (float(k) / 8.0f) * (b - a);
      const float vp = plain.value(x), vq = packed.value(x);
      CHECK(same_bits(vp, vq));
      ++compared;
      const float ref = ls.dolbow<kValue>(x).value;
      if (!std::isfinite(ref)) {
        CHECK(!std::isfinite(vq));
        continue;
      }
      ++defined;
      // The same sums in another order: float rounding of terms of size
      // about R = 0.1 allows a few ulps, far below 1e-6.
      CHECK(std::abs(vq - ref) <= 1e-6f);
    }
  }
  CHECK(compared == 200 * 9);
  CHECK(defined > compared / 2);
}

}  // namespace

TEST_CASE("segment dolbow: packed records gather the same bits, shared kernel radius") {
  check_level_set(*sphere_level_set(false));
}

TEST_CASE("segment dolbow: packed records gather the same bits, per-point kernel radius") {
  check_level_set(*sphere_level_set(true));
}

TEST_CASE("segment dolbow: the packed gather leaves every hit of the marcher unchanged, bit for bit") {
  for (const bool per_point : {false, true}) {
    auto ls = sphere_level_set(per_point);
    LevelSetGeometryParams plain_p, packed_p;
    packed_p.packed_gather = true;
    const LevelSetGeometry plain(ls, plain_p), packed(ls, packed_p);
    CHECK(packed.memory_bytes() >= plain.memory_bytes() + ls->size() * SegmentDolbow::kRecord * sizeof(float));
    Rng rng(11);
    int hits = 0;
    for (int i = 0; i < 300; ++i) {
      // Rays from a sphere of radius 3 towards points near the origin:
      // most hit, some graze or miss.
      Vec3f o(rng.uniform(-1.0f, 1.0f), rng.uniform(-1.0f, 1.0f), rng.uniform(-1.0f, 1.0f));
      o = 3.0f * o.normalized();
      const Vec3f aim(rng.uniform(-1.1f, 1.1f), rng.uniform(-1.1f, 1.1f), rng.uniform(-1.1f, 1.1f));
      const Vec3f d = (aim - o).normalized();
      float ta = 0.0f, tb = 0.0f;
      const bool ha = plain.intersect_brute_force(o, d, 0.0f, 10.0f, &ta);
      const bool hb = packed.intersect_brute_force(o, d, 0.0f, 10.0f, &tb);
      REQUIRE(ha == hb);
      if (ha) {
        CHECK(same_bits(ta, tb));
        ++hits;
      }
    }
    CHECK(hits > 100);
  }
}
