// SegmentDolbow's packed records (segment_dolbow.h): gathering from the
// one-cache-line-per-point table must give the very same floats as
// gathering from the level set's columns, so the marcher's samples, and
// with them every hit, are unchanged bit for bit; and both must be the
// Dolbow interpolant of the level set (thesis eq. 2.9).
#include "segment_dolbow.h"
#include "render/tracing/level_set_geometry.h"
#include "render/tracing/scene.h"

#include "pbls/base/error.h"
#include "pbls/base/rng.h"
#include "pbls/core/sampling.h"
#include "pbls/core/shapes.h"

#include <doctest/doctest.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>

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
    // The table is read only by the grid-row gather.
    plain_p.brick_cache = packed_p.brick_cache = false;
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

TEST_CASE("segment dolbow: the per-thread brick cache finds the grid gather's hits") {
  // The block (SegmentDolbow::build_block) must hold every point whose
  // support reaches the brick; summed in blocks of 8 in place, the values
  // are the grid gather's up to float summation order (a few ulps of terms
  // of size R = 0.1), so the hits agree to well within the marcher's
  // tolerance (1e-4 R = 1e-5); a block that drops a point moves the zero
  // set by up to about the point's weight times its fit's offset, 1e-3 R
  // and more, and shows as a hit off by more than that or a lost hit.
  for (const bool per_point : {false, true}) {
    auto ls = sphere_level_set(per_point);
    for (const int cells : {1, 3, -1}) {
      // -1: one-cell bricks whose faces are summed over the block.
      LevelSetGeometryParams grid_p, cache_p;
      grid_p.brick_cells = cache_p.brick_cells = std::abs(cells);
      cache_p.block_faces = cells < 0 ? LevelSetGeometryParams::BlockFaces::always : LevelSetGeometryParams::BlockFaces::never;
      grid_p.brick_cache = false;
      const LevelSetGeometry plain(ls, grid_p), cached(ls, cache_p);
      CHECK(cached.memory_bytes() == plain.memory_bytes());
      Rng rng(13);
      int hits = 0;
      MarchCounters cnt;
      float worst = 0.0f;
      for (int i = 0; i < 300; ++i) {
        Vec3f o(rng.uniform(-1.0f, 1.0f), rng.uniform(-1.0f, 1.0f), rng.uniform(-1.0f, 1.0f));
        o = 3.0f * o.normalized();
        const Vec3f aim(rng.uniform(-1.1f, 1.1f), rng.uniform(-1.1f, 1.1f), rng.uniform(-1.1f, 1.1f));
        const Vec3f d = (aim - o).normalized();
        float ta = 0.0f, tb = 10.0f;
        const bool ha = plain.intersect_brute_force(o, d, 0.0f, 10.0f, &ta);
        bool hb = false;
        for (uint32_t b = 0; b < cached.num_bricks(); ++b) {
          float t;
          if (cached.intersect_brick(b, o, d, 0.0f, tb, &t, &cnt)) {
            tb = t;
            hb = true;
          }
        }
        REQUIRE(ha == hb);
        if (ha) {
          worst = std::max(worst, std::abs(ta - tb));
          ++hits;
        }
      }
      CHECK(hits > 100);
      CHECK(worst <= cached.tolerance());
      // The cache was used (blocks were built) and reused (fewer builds
      // than gathers).
      CHECK(cnt.block_builds > 0);
      CHECK(cnt.block_builds < cnt.gathers);
    }
  }
}

TEST_CASE("segment dolbow: a brick block gives the grid gather's values, segments on the brick's faces too") {
  for (const bool per_point : {false, true}) {
    auto ls = sphere_level_set(per_point);
    const LevelSetGeometry geom(ls);
    Rng rng(5);
    SegmentDolbow plain, from_block;
    SegmentDolbow::Block blk;
    int compared = 0, defined = 0;
    for (int s = 0; s < 300; ++s) {
      const uint32_t b = uint32_t(rng.uniform(0.0f, 1.0f) * float(geom.num_bricks() - 1));
      const Box<3> box = geom.brick_box(b);
      // brick_box's lowest corner is the brick's cell (the grid's origin
      // plus c times the cell).
      int32_t c[3];
      for (int a = 0; a < 3; ++a)
        c[a] = int32_t(std::lround((box.lo[a] - ls->grid().origin()[a]) / ls->grid().cell_size()));
      SegmentDolbow::build_block(*ls, c, 1, box, blk);
      // Ends anywhere in the closed box, a third of them on a face.
      auto pick = [&] {
        Vec3f x;
        for (int a = 0; a < 3; ++a) x[a] = box.lo[a] + rng.uniform(0.0f, 1.0f) * (box.hi[a] - box.lo[a]);
        if (s % 3 == 0) x[s % 2 ? 0 : 2] = s % 2 ? box.lo[0] : box.hi[2];
        return x;
      };
      const Vec3f a = pick(), e = pick();
      plain.gather(*ls, a, e);
      from_block.gather_block(blk, a, e);
      // Whole groups of 8: at least the grid gather's points.
      CHECK(from_block.size() >= plain.size());
      for (int k = 0; k <= 4; ++k) {
        const Vec3f x = a + (float(k) / 4.0f) * (e - a);
        const float vp = plain.value(x), vb = from_block.value(x);
        ++compared;
        REQUIRE(std::isfinite(vp) == std::isfinite(vb));
        if (!std::isfinite(vp)) continue;
        ++defined;
        // Summation order only: a few ulps of terms of size R = 0.1.
        CHECK(std::abs(vp - vb) <= 1e-6f);
      }
    }
    CHECK(compared == 300 * 5);
    CHECK(defined > compared / 2);
  }
}

namespace {

// The grid cell of brick_box(b)'s lowest corner.
void brick_cell(const LevelSet<3>& ls, const Box<3>& box, int32_t c[3]) {
  for (int a = 0; a < 3; ++a) c[a] = int32_t(std::lround((box.lo[a] - ls.grid().origin()[a]) / ls.grid().cell_size()));
}

}  // namespace

TEST_CASE("segment dolbow: a face value is the same bits from both bricks that share the face") {
  // The marcher samples phi on a brick face from either brick's block
  // (level_set_geometry.h); a crossing on the seam is found only if both
  // sides see the same sign, so the two values must be equal bit for bit,
  // although the blocks hold different points (each also those reaching
  // only its own side) and group them differently. And the value is the
  // Dolbow interpolant: within 1e-6 of LevelSet::dolbow (summation order,
  // a few ulps of terms of size R = 0.1).
  for (const bool per_point : {false, true}) {
    auto ls = sphere_level_set(per_point);
    const LevelSetGeometry geom(ls);
    const float cell = ls->grid().cell_size();
    Rng rng(17);
    SegmentDolbow::Block lo_blk, hi_blk;
    int defined = 0, differing_blocks = 0;
    for (int s = 0; s < 200; ++s) {
      const uint32_t b = uint32_t(rng.uniform(0.0f, 1.0f) * float(geom.num_bricks() - 1));
      const Box<3> box = geom.brick_box(b);
      const int axis = s % 3;
      Box<3> next = box;
      next.lo[axis] = box.hi[axis];  // the same float: the shared face
      next.hi[axis] = box.hi[axis] + cell;
      int32_t c[3], cn[3];
      brick_cell(*ls, box, c);
      brick_cell(*ls, box, cn);
      cn[axis] += 1;
      SegmentDolbow::build_block(*ls, c, 1, box, lo_blk);
      SegmentDolbow::build_block(*ls, cn, 1, next, hi_blk);
      differing_blocks += lo_blk.n != hi_blk.n;
      for (int k = 0; k < 10; ++k) {
        Vec3f x;
        for (int a = 0; a < 3; ++a) x[a] = box.lo[a] + rng.uniform(0.0f, 1.0f) * (box.hi[a] - box.lo[a]);
        x[axis] = box.hi[axis];
        const float va = SegmentDolbow::face_value(lo_blk, x), vb = SegmentDolbow::face_value(hi_blk, x);
        REQUIRE(same_bits(va, vb));
        const float ref = ls->dolbow<kValue>(x).value;
        REQUIRE(std::isfinite(ref) == std::isfinite(va));
        if (!std::isfinite(ref)) continue;
        ++defined;
        CHECK(std::abs(va - ref) <= 1e-6f);
      }
    }
    CHECK(defined > 1000);
    CHECK(differing_blocks > 100);
  }
}

TEST_CASE("segment dolbow: the level set's canonical sums are a block's face value, bit for bit") {
  // SegmentDolbow::core_value reads the grid, the columns and the compact
  // fits instead of a block, and must give face_value's bits at every x of
  // the block's box (inside it, not only on its faces): an incoherent ray
  // takes a sample from whichever of the two it has, and its hit may not
  // depend on that (level_set_geometry.h). A term formed in another order
  // (the Hessian's diagonal halved before decoding, say) or a plain lane
  // sum breaks the equality on most samples.
  for (const bool per_point : {false, true}) {
    auto ls = sphere_level_set(per_point);
    if (!SegmentDolbow::canonical(*ls)) {
      MESSAGE("skipped: no AVX2+FMA kernels here");
      return;
    }
    const LevelSetGeometry geom(ls);
    Rng rng(29);
    SegmentDolbow::Block blk;
    int defined = 0;
    for (int s = 0; s < 300; ++s) {
      const uint32_t b = uint32_t(rng.uniform(0.0f, 1.0f) * float(geom.num_bricks() - 1));
      const Box<3> box = geom.brick_box(b);
      int32_t c[3];
      brick_cell(*ls, box, c);
      SegmentDolbow::build_block(*ls, c, 1, box, blk);
      for (int k = 0; k < 10; ++k) {
        Vec3f x;
        for (int a = 0; a < 3; ++a) x[a] = box.lo[a] + rng.uniform(0.0f, 1.0f) * (box.hi[a] - box.lo[a]);
        const float vb = SegmentDolbow::face_value(blk, x), vc = SegmentDolbow::core_value(*ls, x);
        REQUIRE(same_bits(vb, vc));
        defined += std::isfinite(vb);
      }
    }
    CHECK(defined > 2000);
  }
}

TEST_CASE("segment dolbow: the normal from a brick's block is the level set's normal") {
  // LevelSetGeometry::normal_in_brick sums the gradient (thesis eq. 2.11)
  // over the brick's block instead of the grid; the same terms in another
  // order, so within 1e-5 of LevelSet::dolbow's normalised gradient (float
  // rounding of the sums, relative 1e-6, over |grad phi| about 1).
  for (const bool per_point : {false, true}) {
    auto ls = sphere_level_set(per_point);
    LevelSetGeometryParams gp;
    gp.block_faces = LevelSetGeometryParams::BlockFaces::always;
    const LevelSetGeometry geom(ls, gp);
    Rng rng(19);
    int compared = 0;
    float worst = 0.0f;
    for (int s = 0; s < 2000; ++s) {
      const uint32_t b = uint32_t(rng.uniform(0.0f, 1.0f) * float(geom.num_bricks() - 1));
      const Box<3> box = geom.brick_box(b);
      Vec3f x;
      for (int a = 0; a < 3; ++a) x[a] = box.lo[a] + rng.uniform(0.0f, 1.0f) * (box.hi[a] - box.lo[a]);
      const DolbowSample<3> ref = ls->dolbow<kValue | kGradient>(x);
      const Vec3f fallback(0.0f, 0.0f, 7.0f);  // not a unit vector: shows where it was used
      const Vec3f n = geom.normal_in_brick(b, x, fallback);
      if (!ref.valid()) {
        CHECK(n == fallback);
        continue;
      }
      ++compared;
      worst = std::max(worst, (n - ref.gradient.normalized()).norm());
    }
    CHECK(compared > 1000);
    CHECK(worst <= 1e-5f);
  }
}

namespace {

// Rays from a sphere of radius 3 towards points near the origin: most hit
// the unit sphere, some graze or miss (the rays of the cases above).
void random_ray(Rng& rng, Vec3f& o, Vec3f& d) {
  o = Vec3f(rng.uniform(-1.0f, 1.0f), rng.uniform(-1.0f, 1.0f), rng.uniform(-1.0f, 1.0f));
  o = 3.0f * o.normalized();
  const Vec3f aim(rng.uniform(-1.1f, 1.1f), rng.uniform(-1.1f, 1.1f), rng.uniform(-1.1f, 1.1f));
  d = (aim - o).normalized();
}

}  // namespace

TEST_CASE("segment dolbow: the normal a march returns at a hit is the level set's normal") {
  // intersect_brick's normal: the gradient (thesis eq. 2.11) summed over
  // the run's selected groups, which hold every point with weight at the
  // hit; the same terms as LevelSet::dolbow's in another order, so within
  // 1e-5 of its normalised gradient (float rounding, relative 1e-6, over
  // |grad phi| about 1). A group left out moves it by the group's weight
  // share times its gradient's spread, 1e-3 and more.
  for (const bool per_point : {false, true}) {
    auto ls = sphere_level_set(per_point);
    const LevelSetGeometry geom(ls);
    Rng rng(23);
    int from_march = 0;
    float worst = 0.0f;
    for (int i = 0; i < 400; ++i) {
      Vec3f o, d;
      random_ray(rng, o, d);
      for (const bool incoherent : {false, true}) {
        float tb = 10.0f;
        Vec3f n_best;
        bool have = false, hit = false;
        for (uint32_t b = 0; b < geom.num_bricks(); ++b) {
          float t;
          Vec3f n;
          bool has_n = false;
          if (geom.intersect_brick(b, o, d, 0.0f, tb, &t, nullptr, nullptr, incoherent, &n, &has_n)) {
            tb = t;
            hit = true;
            have = has_n;
            n_best = n;
          }
        }
        if (!hit || !have) continue;
        ++from_march;
        const DolbowSample<3> ref = ls->dolbow<kValue | kGradient>(o + tb * d);
        REQUIRE(ref.valid());
        worst = std::max(worst, (n_best - ref.gradient.normalized()).norm());
      }
    }
    CHECK(from_march > 150);  // camera rays gather at every hit; incoherent ones seldom
    CHECK(worst <= 1e-5f);
  }
}

TEST_CASE("segment dolbow: incoherent queries take block_after samples from the core, then the block, same hits") {
  // LevelSetGeometryParams::block_after: an incoherent query takes its
  // first block_after samples inside a brick (off its faces) from the
  // core's LevelSet::dolbow and builds or finds the block only for more.
  // Both are the Dolbow interpolant up to float summation order (a few
  // ulps of terms of size R = 0.1), so every hit agrees with the coherent
  // query's (block from the first sample) to within the marcher's
  // tolerance (1e-4 R), as the grid gather's does above.
  auto ls = sphere_level_set(false);
  for (const int after : {0, 3, 1 << 20}) {
    LevelSetGeometryParams gp;
    gp.block_after = after;
    // The incoherent queries run on a geometry of their own, so that only
    // their own builds put its blocks in the cache: where the level set's
    // sums have a block's bits (SegmentDolbow::canonical), an incoherent
    // query uses a block it finds cached, and the coherent queries' blocks
    // would hide the switch.
    const LevelSetGeometry geom(ls, gp), geom_i(ls, gp);
    CHECK(geom.params().block_after == after);
    Rng rng(23);
    int hits = 0, calls_with_build = 0;
    float worst = 0.0f;
    MarchCounters total;
    for (int i = 0; i < 300; ++i) {
      Vec3f o, d;
      random_ray(rng, o, d);
      float tc = 10.0f, ti = 10.0f;
      bool hc = false, hi = false;
      for (uint32_t b = 0; b < geom.num_bricks(); ++b) {
        float t;
        MarchCounters ccnt;
        if (geom.intersect_brick(b, o, d, 0.0f, tc, &t, &ccnt, nullptr, false)) {
          tc = t;
          hc = true;
        }
        CHECK(ccnt.core_samples == 0);  // coherent: the block from the first sample
        // Per call: at most block_after core samples, and a block only
        // once they are used up.
        MarchCounters cnt;
        const bool h = geom_i.intersect_brick(b, o, d, 0.0f, ti, &t, &cnt, nullptr, true);
        if (h) {
          ti = t;
          hi = true;
        }
        CHECK(cnt.core_samples <= uint64_t(after));
        if (cnt.block_builds > 0) {
          CHECK(cnt.core_samples == uint64_t(after));
          ++calls_with_build;
        }
        total += cnt;
      }
      REQUIRE(hc == hi);
      if (hc) {
        worst = std::max(worst, std::abs(tc - ti));
        ++hits;
      }
    }
    CHECK(hits > 100);
    CHECK(worst <= geom.tolerance());
    if (after == 0) {
      CHECK(total.core_samples == 0);
      CHECK(total.gathers > 0);
    } else if (after == 3) {
      // Both paths taken: rays that cross a brick in a few samples, and
      // rays that need more (near the surface, the refinement).
      CHECK(total.core_samples > 0);
      CHECK(calls_with_build > 0);
    } else {
      CHECK(total.block_builds == 0);
      CHECK(total.gathers == 0);
      CHECK(total.core_samples > 1000);
    }
  }
}

TEST_CASE("segment dolbow: an incoherent query's hit does not depend on what the brick cache holds") {
  // Renders are the same for any thread count only if a ray's hit depends
  // on the ray and the brick, never on which blocks this thread's cache
  // happens to hold (which depends on the rays it traced before).
  // Each ray is traced with a cold cache (a fresh geometry: its blocks are
  // keyed by a new id), then again after coherent queries have filled the
  // cache with every block it reaches; the hits must be the same bits.
  // Where the level set's sums have a block's bits (SegmentDolbow::
  // canonical), the warm trace takes samples from the cached blocks, and
  // the test checks that it did, so that the equality is not vacuous;
  // elsewhere the same samples must come from the core and from blocks
  // (the hits alone would not show a choice that depends on the cache:
  // the core's and a block's sums mostly round to the same hit).
  auto ls = sphere_level_set(false);
  LevelSetGeometryParams gp;
  gp.block_after = 3;
  Rng rng(29);
  const bool canonical = SegmentDolbow::canonical(*ls);
  int hits = 0, compared = 0, used_blocks = 0, switched = 0;
  for (int i = 0; i < 30; ++i) {
    Vec3f o, d;
    random_ray(rng, o, d);
    const LevelSetGeometry geom(ls, gp);
    auto trace = [&](bool incoherent, float* th, MarchCounters* cnt) {
      float tb = 10.0f;
      bool hit = false;
      for (uint32_t b = 0; b < geom.num_bricks(); ++b) {
        float t;
        if (geom.intersect_brick(b, o, d, 0.0f, tb, &t, cnt, nullptr, incoherent)) {
          tb = t;
          hit = true;
        }
      }
      *th = tb;
      return hit;
    };
    float cold = 0.0f, warm = 0.0f, coherent = 0.0f;
    MarchCounters cc, cw, ch;
    const bool hc = trace(true, &cold, &cc);
    trace(false, &coherent, &ch);  // builds the block of every brick the ray samples inside
    const bool hw = trace(true, &warm, &cw);
    REQUIRE(hc == hw);
    // The same samples at the same places (the values are the same bits,
    // so the march takes the same steps).
    CHECK(cc.evaluations == cw.evaluations);
    CHECK(cw.block_builds == 0);  // the warm trace found every block it used
    if (canonical) {
      // Where the level set's sums have a block's bits, the warm trace
      // takes its samples from the cached blocks instead of the level set.
      CHECK(cw.core_samples <= cc.core_samples);
      switched += cw.core_samples < cc.core_samples;
    } else {
      CHECK(cc.core_samples == cw.core_samples);
      CHECK(cc.gathers == cw.gathers);
    }
    used_blocks += cc.gathers > 0;
    ++compared;
    if (hc) {
      ++hits;
      CHECK(same_bits(cold, warm));
    }
  }
  CHECK(compared == 30);
  CHECK(hits > 10);
  CHECK(used_blocks > 5);  // rays that sampled a brick more than block_after times
  if (canonical) CHECK(switched > 10);  // rays whose samples came from cached blocks when warm
}

TEST_CASE("segment dolbow: PBLS_BLOCK_AFTER sets the default block_after, and a bad value is an error") {
  auto ls = sphere_level_set(false);
  const char* old = std::getenv("PBLS_BLOCK_AFTER");
  const std::string saved = old ? old : "";
  ::unsetenv("PBLS_BLOCK_AFTER");
  CHECK(LevelSetGeometry(ls).params().block_after == LevelSetGeometry::kDefaultBlockAfter);
  ::setenv("PBLS_BLOCK_AFTER", "7", 1);
  CHECK(LevelSetGeometry(ls).params().block_after == 7);
  LevelSetGeometryParams explicit_p;
  explicit_p.block_after = 2;  // an explicit value wins over the environment
  CHECK(LevelSetGeometry(ls, explicit_p).params().block_after == 2);
  for (const char* bad : {"x", "-1", "3.5", "99999999999"}) {
    ::setenv("PBLS_BLOCK_AFTER", bad, 1);
    CAPTURE(bad);
    CHECK_THROWS_WITH_AS(LevelSetGeometry(ls, LevelSetGeometryParams{}), doctest::Contains("PBLS_BLOCK_AFTER must be an integer"), Error);
  }
  LevelSetGeometryParams neg;
  neg.block_after = -2;
  CHECK_THROWS_WITH_AS(LevelSetGeometry(ls, neg), doctest::Contains("block_after"), Error);
  if (old) {
    ::setenv("PBLS_BLOCK_AFTER", saved.c_str(), 1);
  } else {
    ::unsetenv("PBLS_BLOCK_AFTER");
  }
}

TEST_CASE("segment dolbow: Scene passes a query's coherence to the level set") {
  // Scene::intersect's `coherent` (camera rays) reaches intersect_brick
  // through Embree's context flags: coherent queries never sample the
  // core inside a brick, incoherent ones do (block_after), and both find
  // the same hits to within the marcher's tolerance.
  auto ls = sphere_level_set(false);
  auto geom = std::make_shared<const LevelSetGeometry>(ls);
  Scene scene(1);
  scene.add_level_set(geom, Transform{}, 0);
  scene.commit();
  Rng rng(31);
  MarchCounters coh, inc;
  int hits = 0;
  for (int i = 0; i < 200; ++i) {
    Ray ray;
    random_ray(rng, ray.o, ray.d);
    SurfaceHit a, b;
    // The incoherent query first: it would take its samples from the blocks
    // the coherent one builds (where the level set's sums have their bits).
    const bool hb = scene.intersect(ray, &b, &inc, false), ha = scene.intersect(ray, &a, &coh, true);
    REQUIRE(ha == hb);
    if (!ha) continue;
    ++hits;
    CHECK(std::abs(a.t - b.t) <= geom->tolerance());
  }
  CHECK(hits > 50);
  CHECK(coh.core_samples == 0);
  CHECK(coh.gathers > 0);
  CHECK(inc.core_samples > 0);
  CHECK(inc.core_samples <= inc.evaluations);
}
