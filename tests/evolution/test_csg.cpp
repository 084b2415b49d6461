// CSG of two spheres (thesis sec. 4.2) against the analytic union,
// intersection and difference.
#include "pbls/evolution/csg.h"
#include "pbls/base/error.h"
#include "pbls/base/rng.h"
#include "pbls/core/sampling.h"
#include "pbls/evolution/volume.h"

#include <doctest/doctest.h>

#include <cmath>
#include <numbers>

using namespace pbls;

namespace {

constexpr double kR = 0.2, kGap = 0.2;  // radius and centre distance
constexpr float kH = 0.025f;

struct Spheres {
  std::shared_ptr<Sphere<3>> a = std::make_shared<Sphere<3>>(Vec3d(0.4, 0.5, 0.5), kR);
  std::shared_ptr<Sphere<3>> b = std::make_shared<Sphere<3>>(Vec3d(0.6, 0.5, 0.5), kR);
  LevelSet<3> la, lb;
  Spheres() {
    SampleParams<3> sp;
    sp.spacing = kH;
    sp.band = 6 * kH;
    LevelSetParams lp;
    lp.radius = 2 * kH;
    la = LevelSet<3>(sample_shape<3>(*a, sp), lp);
    lb = LevelSet<3>(sample_shape<3>(*b, sp), lp);
  }
};

// Volume of the lens where two balls of radius r at distance d overlap.
double lens(double r, double d) { return std::numbers::pi * (4 * r + d) * (2 * r - d) * (2 * r - d) / 12; }

// Largest |phi - sdf| at probes within h of the exact surface and farther
// than 2R from the crease circle (x = 0.5, radius sqrt(r^2 - (d/2)^2)).
double error_off_crease(const LevelSet<3>& ls, const Shape<3>& exact) {
  const double rc = std::sqrt(kR * kR - kGap * kGap / 4);
  Rng rng(3);
  double worst = 0.0;
  for (int k = 0; k < 20000; ++k) {
    const Vec3d x(0.1 + 0.8 * rng.uniform_double(), 0.2 + 0.6 * rng.uniform_double(), 0.2 + 0.6 * rng.uniform_double());
    const double s = exact.sdf(x);
    if (std::abs(s) > kH) continue;
    if (std::hypot(x.x() - 0.5, std::hypot(x.y() - 0.5, x.z() - 0.5) - rc) < 4 * kH) continue;
    const auto d = ls.dolbow<kValue>(x.cast<float>());
    REQUIRE(d.valid());
    worst = std::max(worst, std::abs(double(d.value) - s));
  }
  return worst;
}

}  // namespace

TEST_CASE("csg: union, intersection and difference of two spheres match the analytic shapes") {
  const Spheres s;
  const double vs = 4.0 / 3.0 * std::numbers::pi * kR * kR * kR, vl = lens(kR, kGap);
  struct Case {
    CsgOp op;
    double volume, max_error;
  };
  // Off the crease the result is the sphere a sample of either would give
  // (fit error ~3e-5 at R / r = 1/4), plus the remarch's distance error:
  // measured 4e-5, 3e-5 and 6e-4 (the difference's inner cap is concave
  // and sampled by b's band). Volumes: the crease is rounded at the scale
  // of R (thesis fig. 4.2): measured -0.06%, +0.4%, +0.3%.
  for (const Case c : {Case{CsgOp::Union, 2 * vs - vl, 2e-4}, Case{CsgOp::Intersection, vl, 2e-4},
                       Case{CsgOp::Difference, vs - vl, 1.5e-3}}) {
    CsgReport rep;
    const LevelSet<3> r = csg(s.la, s.lb, c.op, {}, &rep);
    const Csg<3> exact(c.op, s.a, s.b);
    const double err = error_off_crease(r, exact);
    const double vol = measure_volume(r).volume;
    INFO(exact.name(), ": off-crease error ", err, ", volume ", vol, " vs ", c.volume);
    CHECK(rep.remarched);
    CHECK(rep.points_a + rep.points_b == r.size());
    CHECK(err < c.max_error);
    CHECK(std::abs(vol / c.volume - 1.0) < 6e-3);
    // The band samples leave each sphere's core empty: some of a's points
    // (far side, core) get b's value by extrapolation, and the other way.
    CHECK(rep.a_outside_b > 0);
    CHECK(rep.b_outside_a > 0);
  }
}

TEST_CASE("csg: where the other set has no points, its value is extrapolated with the right sign") {
  const Spheres s;
  // b's empty core (band of 6h = 0.15 about r = 0.2 leaves r < 0.05 empty).
  bool ex = false;
  CHECK(value_or_extrapolate(s.lb, Vec3f(0.6f, 0.5f, 0.5f), &ex) < 0.0f);
  CHECK(ex);
  // Far outside b.
  CHECK(value_or_extrapolate(s.lb, Vec3f(0.0f, 0.5f, 0.5f), &ex) > 0.0f);
  CHECK(ex);
  // Inside b's support: Dolbow, not extrapolated.
  CHECK(std::abs(value_or_extrapolate(s.lb, Vec3f(0.8f, 0.5f, 0.5f), &ex)) < 1e-4f);
  CHECK_FALSE(ex);
}

TEST_CASE("csg: an empty operand is an error") {
  const Spheres s;
  CHECK_THROWS_WITH_AS(csg(s.la, LevelSet<3>(), CsgOp::Union), "csg: both level sets must have points", Error);
}

TEST_CASE("csg: trimming drops band points far from the result and leaves the surface as it was") {
  const Spheres s;
  const float band = 6 * kH;  // the spheres' own band: every input point has |own value| <= band
  for (const CsgOp op : {CsgOp::Union, CsgOp::Intersection, CsgOp::Difference}) {
    CsgParams keep_all, trim;
    trim.keep_band = band;
    CsgReport rep_all, rep;
    const LevelSet<3> full = csg(s.la, s.lb, op, keep_all, &rep_all);
    const LevelSet<3> cut = csg(s.la, s.lb, op, trim, &rep);
    INFO("op ", int(op), ": ", cut.size(), " of ", full.size(), " points kept");
    CHECK(rep_all.trimmed == 0);
    CHECK(rep.trimmed > 0);
    CHECK(cut.size() + rep.trimmed == full.size());
    // Every band point kept lies within the band of the result.
    size_t outside = 0;
    for (size_t i = 0; i < cut.size(); ++i) outside += std::abs(cut.points().value[i]) > band;
    CHECK(outside == 0);
    // Near the surface the two agree: no kernel that reaches a probe within
    // h of the zero set (R = 2h, fits of points within 3R) lost a point.
    // Tolerance: float rounding of refits that see the same neighbours.
    Rng rng(5);
    double worst = 0.0;
    const Csg<3> exact(op, s.a, s.b);
    for (int k = 0; k < 5000; ++k) {
      const Vec3d x(0.1 + 0.8 * rng.uniform_double(), 0.2 + 0.6 * rng.uniform_double(),
                    0.2 + 0.6 * rng.uniform_double());
      if (std::abs(exact.sdf(x)) > kH) continue;
      const auto p = full.dolbow<kValue>(x.cast<float>()), q = cut.dolbow<kValue>(x.cast<float>());
      REQUIRE(p.valid());
      REQUIRE(q.valid());
      worst = std::max(worst, double(std::abs(p.value - q.value)));
    }
    CHECK(worst < 1e-6);
  }
  // Carving, as a CSG sequence does: a ball of radius 0.2 cut by four
  // large balls (radius 0.35, centres 0.3 from its centre along +-x, +-y).
  // Untrimmed, every cutter's whole band stays in the cloud although most
  // of it lies far outside the result.
  const Sphere<3> ball(Vec3d(0.5, 0.5, 0.5), kR);
  SampleParams<3> sp;
  sp.spacing = kH;
  sp.band = band;
  LevelSetParams lp;
  lp.radius = 2 * kH;
  LevelSet<3> kept(sample_shape<3>(ball, sp), lp);
  LevelSet<3> trimmed = kept;
  CsgParams trim;
  trim.keep_band = band;
  const Vec3d offsets[4] = {{0.3, 0, 0}, {-0.3, 0, 0}, {0, 0.3, 0}, {0, -0.3, 0}};
  for (const Vec3d& o : offsets) {
    const LevelSet<3> cutter(sample_shape<3>(Sphere<3>(Vec3d(0.5, 0.5, 0.5) + o, 0.35), sp), lp);
    kept = csg(kept, cutter, CsgOp::Intersection);
    trimmed = csg(trimmed, cutter, CsgOp::Intersection, trim);
  }
  INFO(trimmed.size(), " points after four trimmed intersections, ", kept.size(), " untrimmed");
  // Measured 17,368 against 136,800 points.
  CHECK(double(trimmed.size()) < 0.5 * double(kept.size()));
  // An operand filled inside keeps its interior: only points that were in
  // their own set's band are trimmed.
  SampleParams<3> fill = sp;
  fill.fill = SampleFill::Inside;
  const LevelSet<3> solid(sample_shape<3>(*s.a, fill), lp);
  const LevelSet<3> u = csg(solid, s.lb, CsgOp::Union, trim);
  size_t deep_in = 0, deep_out = 0;
  for (size_t i = 0; i < solid.size(); ++i) deep_in += solid.points().value[i] < -band;
  for (size_t i = 0; i < u.size(); ++i) deep_out += u.points().value[i] < -band;
  INFO(deep_out, " interior points after the union, ", deep_in, " before");
  CHECK(deep_in > 0);
  CHECK(deep_out >= deep_in);
}

TEST_CASE("csg: a bad keep_band is an error") {
  const Spheres s;
  CsgParams p;
  p.keep_band = kH;  // less than R = 2h
  CHECK_THROWS_AS(csg(s.la, s.lb, CsgOp::Union, p), Error);
  p.keep_band = -1.0f;
  CHECK_THROWS_AS(csg(s.la, s.lb, CsgOp::Union, p), Error);
  p.keep_band = 6 * kH;
  p.remarch = false;
  CHECK_THROWS_AS(csg(s.la, s.lb, CsgOp::Union, p), Error);
}
