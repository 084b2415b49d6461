// SegmentDolbow's packed records (segment_dolbow.h): gathering from the
// one-cache-line-per-point table must give the very same floats as
// gathering from the level set's columns, so the marcher's samples, and
// with them every hit, are unchanged bit for bit; and both must be the
// Dolbow interpolant of the level set (thesis eq. 2.9).
#include "segment_dolbow.h"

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
