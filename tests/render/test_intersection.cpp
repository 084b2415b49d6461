// Ray intersection of the level-set user geometry against the analytic
// sphere it samples (radius 1, spacing h = 0.05, kernel radius R = 2h).
//
// Tolerances. The interpolant's own error at this spacing is about 1e-4 on
// the surface (tests/core: value error O(R^3)), so hit distances within 1e-3
// and normals within 1 degree leave a margin of ten for the marcher while
// any lost or misplaced crossing (a step over the surface, a missed seam, a
// wrong inside test) is off by at least a minimum step (5e-3) and fails.
#include "render/tracing/level_set_geometry.h"
#include "render/tracing/scene.h"

#include "pbls/base/rng.h"
#include "pbls/core/sampling.h"
#include "pbls/core/shapes.h"
#include "pbls/core/simd.h"

#include <doctest/doctest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <memory>
#include <optional>

using namespace pbls;
using namespace pbls::render;

namespace {

constexpr float kSpacing = 0.05f;
constexpr float kDepthTolerance = 1e-3f;
constexpr float kNormalToleranceDeg = 1.0f;

// How the geometry's level set is kept (LevelSet::release_refit_data).
enum class Keep { Everything, Released, Positions16 };

std::shared_ptr<const LevelSetGeometry> sphere_geometry(int brick_cells = 1, Keep keep = Keep::Everything) {
  const Sphere<3> sphere(Vec3d::Zero(), 1.0);
  SampleParams<3> sp;
  sp.spacing = kSpacing;
  LevelSetParams lp;
  lp.radius = 2.0f * kSpacing;
  auto own = std::make_shared<LevelSet<3>>(sample_shape<3>(sphere, sp), lp);
  if (keep != Keep::Everything) own->release_refit_data(keep == Keep::Positions16);
  std::shared_ptr<const LevelSet<3>> ls = own;
  LevelSetGeometryParams gp;
  gp.brick_cells = brick_cells;
  return std::make_shared<const LevelSetGeometry>(ls, gp);
}

struct SphereScene {
  std::shared_ptr<const LevelSetGeometry> geometry;
  Scene scene;
  explicit SphereScene(int brick_cells = 1, Keep keep = Keep::Everything)
      : geometry(sphere_geometry(brick_cells, keep)), scene(0) {
    scene.add_level_set(geometry, Transform{}, 0);
    scene.commit();
  }
};

// Exact first hit of o + t d (|d| = 1) with the unit sphere after t > 0.
float exact_sphere_t(const Vec3f& o, const Vec3f& d) {
  const double b = o.cast<double>().dot(d.cast<double>());
  const double c = o.cast<double>().squaredNorm() - 1.0;
  const double disc = b * b - c;
  if (disc < 0.0) return kInf;
  const double s = std::sqrt(disc);
  const double t0 = -b - s, t1 = -b + s;
  return float(t0 > 1e-6 ? t0 : (t1 > 1e-6 ? t1 : kInf));
}

std::string str(const Vec3f& v) {
  char b[96];
  std::snprintf(b, sizeof b, "(%.9g, %.9g, %.9g)", v.x(), v.y(), v.z());
  return b;
}

float angle_deg(const Vec3f& a, const Vec3f& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0f, 1.0f)) * 180.0f / kPi;
}

Vec3f random_direction(Rng& rng) {
  for (;;) {
    const Vec3f v(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
    const float n = v.norm();
    if (n > 0.1f && n <= 1.0f) return v / n;
  }
}

// Checks one ray against the exact sphere; returns false (and records why)
// on a miss or a wrong hit.
// As a path tracer's bounce (incoherent, brick faces and normals from the
// core) and as a camera ray (coherent, from the bricks' blocks).
void check_ray(const Scene& scene, const Vec3f& o, const Vec3f& d) {
  Ray ray;
  ray.o = o;
  ray.d = d;
  for (const bool coherent : {false, true}) {
    SurfaceHit hit;
    const bool found = scene.intersect(ray, &hit, nullptr, coherent);
    const float te = exact_sphere_t(o, d);
    REQUIRE_MESSAGE(found == (te < kInf), "o = ", str(o), " d = ", str(d), " coherent ", coherent);
    if (!found) return;
    CHECK_MESSAGE(std::abs(hit.t - te) < kDepthTolerance, "o = ", str(o), " d = ", str(d), " t = ", hit.t,
                  " exact ", te, " coherent ", coherent);
    CHECK(angle_deg(hit.ns, ray.at(te)) < kNormalToleranceDeg);
  }
}

}  // namespace

TEST_CASE("intersection: rays from outside hit the sampled unit sphere where the exact one is") {
  SphereScene s;
  Rng rng(11, 1);
  for (int i = 0; i < 2000; ++i) {
    const Vec3f o = 3.0f * random_direction(rng);
    // Aim at a random point of the ball so that hits cover every angle of
    // incidence; silhouettes have their own case below.
    const Vec3f target = 0.95f * rng.uniform() * random_direction(rng);
    check_ray(s.scene, o, (target - o).normalized());
  }
}

TEST_CASE("intersection: rays from inside (refraction) find the way out") {
  SphereScene s;
  Rng rng(12, 1);
  for (int i = 0; i < 2000; ++i) {
    const Vec3f o = 0.9f * std::cbrt(rng.uniform()) * random_direction(rng);
    check_ray(s.scene, o, random_direction(rng));
  }
  // Starting just inside the surface, as a refracted ray does.
  for (int i = 0; i < 500; ++i) {
    const Vec3f n = random_direction(rng);
    Vec3f d = random_direction(rng);
    if (d.dot(n) > 0.0f) d = -d;
    check_ray(s.scene, (1.0f - 2e-3f) * n, d);
  }
}

TEST_CASE("intersection: rays grazing the silhouette hit inside it and miss outside it") {
  SphereScene s;
  Rng rng(13, 1);
  for (int i = 0; i < 2000; ++i) {
    // Impact parameter b: distance of the ray's line from the centre.
    const Vec3f d = random_direction(rng);
    Vec3f side = d.cross(random_direction(rng)).normalized();
    const float b = i % 2 == 0 ? 1.0f - 0.02f * rng.uniform() - 4e-3f : 1.0f + 0.02f * rng.uniform() + 4e-3f;
    const Vec3f o = -3.0f * d + b * side;
    Ray ray;
    ray.o = o;
    ray.d = d;
    SurfaceHit hit;
    const bool found = s.scene.intersect(ray, &hit);
    REQUIRE_MESSAGE(found == (b < 1.0f), "b = ", b);
    // Depth is ill-conditioned at grazing incidence (1 / cos); the hit
    // point's distance from the sphere is not.
    if (found) CHECK(std::abs(hit.p.norm() - 1.0f) < kDepthTolerance);
  }
}

TEST_CASE("intersection: the baseline kernels find the hits the AVX2+FMA ones find" *
          doctest::skip(cpu_simd() != Simd::Avx2Fma)) {
  // Each scene is fitted, bricked and traced with one set of kernels
  // (pbls/core/simd.h). Both must hit the exact sphere within the depth
  // tolerance, and each other within the marcher's bracket tolerance (1e-4
  // R): the fields differ by float rounding only (2.4e-7 measured here), so
  // the refinements may stop at different steps of the same bracket.
  struct Kernels {
    explicit Kernels(Simd s) { set_simd(s); }
    ~Kernels() { set_simd(cpu_simd()); }
  };
  std::optional<SphereScene> fast, base;
  {
    Kernels k(Simd::Avx2Fma);
    fast.emplace();
  }
  {
    Kernels k(Simd::Baseline);
    base.emplace();
  }
  Rng rng(18, 1);
  float worst = 0.0f;
  for (int i = 0; i < 2000; ++i) {
    Ray ray;
    ray.o = i % 2 ? 3.0f * random_direction(rng) : 0.9f * std::cbrt(rng.uniform()) * random_direction(rng);
    ray.d = i % 2 ? (0.95f * rng.uniform() * random_direction(rng) - ray.o).normalized() : random_direction(rng);
    SurfaceHit a, b;
    bool found_a, found_b;
    {
      Kernels k(Simd::Avx2Fma);
      found_a = fast->scene.intersect(ray, &a);
    }
    {
      Kernels k(Simd::Baseline);
      check_ray(base->scene, ray.o, ray.d);
      found_b = base->scene.intersect(ray, &b);
    }
    REQUIRE(found_a == found_b);
    if (found_a) worst = std::max(worst, std::abs(a.t - b.t));
  }
  MESSAGE("largest depth difference ", worst);
  CHECK(worst < fast->geometry->tolerance());
}

TEST_CASE("intersection: crossings on brick seams and rays along brick faces are found") {
  SphereScene s;
  const LevelSetGeometry& g = *s.geometry;
  Rng rng(14, 1);
  int seam_hits = 0;
  for (uint32_t b = 0; b < g.num_bricks() && seam_hits < 1500; b += 2) {
    const Box<3> box = g.brick_box(b);
    const int axis = int(b % 3);
    const float face = box.lo[axis];
    // A point of the exact sphere on this face plane, inside the brick's
    // face: the surface crosses the seam there.
    const float rest = 1.0f - face * face;
    if (rest <= 0.01f) continue;
    const int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
    for (int tries = 0; tries < 8; ++tries) {
      Vec3f p;
      p[axis] = face;
      p[a1] = rng.uniform(box.lo[a1], box.hi[a1]);
      const float q = rest - p[a1] * p[a1];
      if (q <= 0.0f) continue;
      p[a2] = std::copysign(std::sqrt(q), box.center()[a2]);
      if (p[a2] < box.lo[a2] || p[a2] > box.hi[a2]) continue;
      // From outside, towards the seam point, from a random outer direction.
      Vec3f from = p + 0.5f * (p + 0.5f * random_direction(rng)).normalized();
      if (from.norm() <= 1.05f) continue;
      check_ray(s.scene, from, (p - from).normalized());
      // Along the face plane itself (no direction component on `axis`),
      // not grazing (the exact answer is ill-posed at tangency).
      if (std::abs(p[a1]) > 0.2f) {
        Vec3f in_face = p;
        in_face[a1] += 2.0f * (p[a1] >= 0.0f ? 1.0f : -1.0f);
        check_ray(s.scene, in_face, (p - in_face).normalized());
      }
      // Starting exactly on the seam plane, inside the sphere.
      Vec3f start = 0.5f * p;
      start[axis] = face;
      if (start.norm() < 0.97f) check_ray(s.scene, start, random_direction(rng));
      ++seam_hits;
      break;
    }
  }
  CHECK(seam_hits > 300);
}

// Camera rays (coherent queries) take brick faces from the bricks' blocks,
// the others from the core (LevelSetGeometryParams::block_faces); either
// way both bricks of a face must see the same bits, or Embree's order of
// visiting bricks would change the hit.
TEST_CASE("intersection: Embree's traversal agrees with visiting every brick") {
  SphereScene s;
  for (const bool coherent : {false, true}) {
    CAPTURE(coherent);
    Rng rng(15, 1);
    for (int i = 0; i < 300; ++i) {
      Ray ray;
      ray.o = 2.5f * random_direction(rng);
      ray.d = (0.9f * random_direction(rng) - ray.o).normalized();
      SurfaceHit hit;
      float t_brute = kInf;
      const bool a = s.scene.intersect(ray, &hit, nullptr, coherent);
      const bool b = s.geometry->intersect_brute_force(ray.o, ray.d, 0.0f, kInf, &t_brute, 0.0f, !coherent);
      REQUIRE(a == b);
      if (a) CHECK(hit.t == t_brute);
    }
  }
}

// What a renderer keeps of a level set (LevelSet::release_refit_data):
// released, the hits are the same bits as with everything kept; with
// 16-bit positions, every reader (the brick classifier, the blocks, the
// core's sums at faces and normals) decodes the same positions, so
// Embree's traversal still agrees bit for bit with visiting every brick,
// and the hits stay within the exact sphere's tolerance.
TEST_CASE("intersection: a released level set, and one with 16-bit positions, trace consistently") {
  SphereScene full, released(1, Keep::Released), compact(1, Keep::Positions16);
  REQUIRE(compact.geometry->level_set().compact_positions());
  REQUIRE_FALSE(released.geometry->level_set().compact_positions());
  CHECK(compact.geometry->num_bricks() == full.geometry->num_bricks());
  Rng rng(19, 1);
  int hits = 0;
  for (int i = 0; i < 400; ++i) {
    Ray ray;
    ray.o = 2.5f * random_direction(rng);
    ray.d = (0.9f * random_direction(rng) - ray.o).normalized();
    SurfaceHit hf, hr, hc;
    const bool f = full.scene.intersect(ray, &hf);
    const bool r = released.scene.intersect(ray, &hr);
    REQUIRE(f == r);
    if (f) {
      CHECK(hf.t == hr.t);
      CHECK(hf.ns == hr.ns);
    }
    float t_brute = kInf, t_brute_camera = kInf;
    const bool c = compact.scene.intersect(ray, &hc);
    const bool cb = compact.geometry->intersect_brute_force(ray.o, ray.d, 0.0f, kInf, &t_brute, 0.0f, true);
    REQUIRE(c == cb);
    // As a camera ray, whose brick faces come from the blocks.
    SurfaceHit hcc;
    const bool cc = compact.scene.intersect(ray, &hcc, nullptr, true);
    REQUIRE(cc == compact.geometry->intersect_brute_force(ray.o, ray.d, 0.0f, kInf, &t_brute_camera));
    if (cc) CHECK(hcc.t == t_brute_camera);
    if (!c) continue;
    ++hits;
    CHECK(hc.t == t_brute);
    CHECK(std::abs(hc.t - exact_sphere_t(ray.o, ray.d)) < kDepthTolerance);
    CHECK(angle_deg(hc.ns, ray.o + hc.t * ray.d) < kNormalToleranceDeg);
  }
  CHECK(hits > 100);
}

TEST_CASE("intersection: occlusion agrees with the closest hit, and tmin/tmax bound both") {
  SphereScene s;
  Rng rng(16, 1);
  for (int i = 0; i < 500; ++i) {
    Ray ray;
    ray.o = 2.5f * random_direction(rng);
    ray.d = (0.8f * random_direction(rng) - ray.o).normalized();
    ray.tmax = rng.uniform(0.5f, 4.0f);
    SurfaceHit hit;
    const bool h = s.scene.intersect(ray, &hit);
    CHECK(s.scene.occluded(ray) == h);
    // tmax cuts the ray where the exact sphere says: a hit exactly when the
    // sphere is nearer than tmax (rays whose crossing lies within the depth
    // tolerance of tmax may go either way), at the exact distance. (hit.t <
    // tmax alone is what Embree guarantees for any accepted hit.)
    const float te = exact_sphere_t(ray.o, ray.d);
    if (std::abs(te - ray.tmax) > kDepthTolerance) CHECK(h == (te < ray.tmax));
    if (h) {
      CHECK(std::abs(hit.t - te) < kDepthTolerance);
      // Starting beyond the first hit finds the far side, not the near one.
      Ray further = ray;
      further.tmin = hit.t + 0.01f;
      further.tmax = kInf;
      SurfaceHit far;
      if (s.scene.intersect(further, &far)) CHECK(far.t > hit.t + 0.01f);
    }
  }
}

TEST_CASE("intersection: larger bricks give the same hits") {
  SphereScene s1(1), s3(3);
  CHECK(s3.geometry->num_bricks() < s1.geometry->num_bricks());
  Rng rng(17, 1);
  for (int i = 0; i < 500; ++i) check_ray(s3.scene, 3.0f * random_direction(rng), -random_direction(rng));
  for (int i = 0; i < 300; ++i) {
    const Vec3f o = 3.0f * random_direction(rng);
    check_ray(s3.scene, o, (0.9f * random_direction(rng) - o).normalized());
  }
}

TEST_CASE("intersection: every zero of the interpolant lies in a marched sub-cell") {
  // The occupancy criterion must be conservative: find zeros of phi by
  // bisection on random segments across the surface and check each one.
  const auto g = sphere_geometry();
  const LevelSet<3>& ls = g->level_set();
  Rng rng(18, 1);
  int zeros = 0;
  for (int i = 0; i < 3000; ++i) {
    const Vec3f n = random_direction(rng);
    Vec3f a = (1.0f - 0.3f * kSpacing) * n, b = (1.0f + 0.3f * kSpacing) * n + 0.02f * random_direction(rng);
    float fa = ls.value(a), fb = ls.value(b);
    if (!((fa < 0.0f) != (fb < 0.0f))) continue;
    for (int it = 0; it < 40; ++it) {
      const Vec3f m = 0.5f * (a + b);
      const float fm = ls.value(m);
      if ((fm < 0.0f) == (fa < 0.0f)) {
        a = m;
        fa = fm;
      } else {
        b = m;
        fb = fm;
      }
    }
    ++zeros;
    CHECK_MESSAGE(g->marched_at(a), "zero at ", a.transpose(), " is in no marched sub-cell");
    CHECK(g->marched_at(b));
  }
  CHECK(zeros > 2500);
  // And the criterion is tight: far from the surface nothing is marched.
  for (int i = 0; i < 1000; ++i) {
    const Vec3f n = random_direction(rng);
    CHECK_FALSE(g->marched_at((1.0f + 3.0f * kSpacing * (1.0f + rng.uniform())) * n));
    CHECK_FALSE(g->marched_at((1.0f - 3.0f * kSpacing * (1.0f + rng.uniform())) * n));
  }
}

TEST_CASE("intersection: an instanced level set is placed, scaled and shaded by its transform") {
  const auto g = sphere_geometry();
  Scene scene(0);
  const Transform xf = Transform::translate(Vec3f(5, 0, 0)) * Transform::scale(Vec3f(2, 1, 1));
  scene.add_level_set(g, xf, 0);
  scene.add_level_set(g, Transform::translate(Vec3f(-5, 0, 0)), 0);
  scene.commit();
  // The ellipsoid ((x-5)/2)^2 + y^2 + z^2 = 1 seen along -x from x = 10: t = 3.
  Ray ray;
  ray.o = Vec3f(10, 0, 0);
  ray.d = Vec3f(-1, 0, 0);
  SurfaceHit hit;
  REQUIRE(scene.intersect(ray, &hit));
  CHECK(std::abs(hit.t - 3.0f) < 2.0f * kDepthTolerance);
  CHECK(angle_deg(hit.ns, Vec3f(1, 0, 0)) < kNormalToleranceDeg);
  CHECK(hit.geom_id == 0);
  // Off the axis the normal is the ellipsoid's, (x/4, y, z) up to scale.
  ray.o = Vec3f(10, 0.6f, 0);
  REQUIRE(scene.intersect(ray, &hit));
  const Vec3f q = hit.p - Vec3f(5, 0, 0);
  CHECK(std::abs((q.x() / 2) * (q.x() / 2) + q.y() * q.y() + q.z() * q.z() - 1.0f) < 4e-3f);
  CHECK(angle_deg(hit.ns, Vec3f(q.x() / 4, q.y(), q.z())) < kNormalToleranceDeg);
  // The second instance, hit from behind the first: the instance id decides.
  ray.o = Vec3f(-10, 0, 0);
  ray.d = Vec3f(1, 0, 0);
  REQUIRE(scene.intersect(ray, &hit));
  CHECK(hit.geom_id == 1);
  CHECK(std::abs(hit.t - 4.0f) < kDepthTolerance);
}

TEST_CASE("intersection: a ray spawned at a hit does not find the surface it leaves") {
  // Also with a coarse secant tolerance (2e-3), where a hit may lie farther
  // from the surface than the float-step offset that suffices for meshes.
  for (const float tolerance : {0.0f, 2e-3f}) {
    CAPTURE(tolerance);
    LevelSetGeometryParams gp;
    gp.tolerance = tolerance;
    Scene scene(0);
    scene.add_level_set(std::make_shared<const LevelSetGeometry>(sphere_geometry()->level_set_ptr(), gp),
                        Transform{}, 0);
    scene.commit();
    Rng rng(19, 1);
    for (int i = 0; i < 1000; ++i) {
      Ray ray;
      ray.o = 3.0f * random_direction(rng);
      ray.d = (0.9f * random_direction(rng) - ray.o).normalized();
      SurfaceHit hit;
      REQUIRE(scene.intersect(ray, &hit));
      // Reflection leaves outside and escapes the convex sphere.
      const Vec3f r = ray.d - 2.0f * ray.d.dot(hit.ns) * hit.ns;
      SurfaceHit again;
      CHECK_FALSE(scene.intersect(scene.spawn_ray(hit, r), &again));
      // Transmission goes inside and meets the far side, not the near one.
      const Ray inside = scene.spawn_ray(hit, ray.d);
      REQUIRE(scene.intersect(inside, &again));
      CHECK(again.t > 1e-2f);
      CHECK(std::abs(again.t - exact_sphere_t(inside.o, inside.d)) < kDepthTolerance + 2.0f * tolerance);
    }
  }
}

TEST_CASE("intersection: a level set's bytes count Embree's BVH over its bricks, once per geometry") {
  const auto geom = sphere_geometry();
  Scene scene(1);
  scene.add_level_set(geom, Transform{}, 0);
  const SceneStats& st = scene.stats();
  // Embree's device memory monitor sees the BVH of the bricks: at least a
  // bounding box (24 bytes) per brick, and far less than a kilobyte each.
  CHECK(st.level_set_bvh_bytes >= 24 * geom->num_bricks());
  CHECK(st.level_set_bvh_bytes < 1024 * geom->num_bricks());
  CHECK(st.level_set_bytes == geom->level_set().memory_bytes() + geom->memory_bytes() + st.level_set_bvh_bytes);
  // A second instance of the same geometry shares its BVH and its points.
  const size_t once = st.level_set_bytes;
  Transform moved;
  moved.translation = Vec3f(3.0f, 0.0f, 0.0f);
  scene.add_level_set(geom, moved, 0);
  CHECK(scene.stats().level_set_bytes == once);
}
