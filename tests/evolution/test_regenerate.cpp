// The thesis' regenerate mode (sec. 4.1: copy the near-interface points,
// project them onto the fitted zero set, march, at every rebuild) on rigid
// motions, where it should be nearly exact, and on a static thin slab,
// where the fits' bias is re-applied at every rebuild (advection.h).
#include "pbls/evolution/advection.h"
#include "pbls/core/sampling.h"
#include "pbls/evolution/volume.h"

#include <doctest/doctest.h>

#include <cmath>

using namespace pbls;

namespace {

struct Uniform : VelocityField<3> {
  VecD<3> u;
  explicit Uniform(const VecD<3>& v) : u(v) {}
  VecD<3> velocity(const VecD<3>&, double) const override { return u; }
  MatD<3> jacobian(const VecD<3>&, double) const override { return MatD<3>::Zero(); }
  std::string name() const override { return "uniform"; }
};

LevelSet<3> sampled(const Shape<3>& s, float h) {
  SampleParams<3> sp;
  sp.spacing = h;
  sp.band = 6.0f * h;
  LevelSetParams lp;
  lp.radius = 2.0f * h;
  return LevelSet<3>(sample_shape<3>(s, sp), lp);
}

struct Drift {
  double mean = 0.0;  ///< mean signed sdf of P against the moved sphere (> 0: outward)
  double max = 0.0;   ///< largest |sdf| of P
  double volume = 0.0;  ///< relative volume change of the fitted field
};

// Sphere r = 0.2 moved rigidly by `f`; `centre(t)` is the analytic centre.
template <class Centre>
Drift run(VelocityFieldPtr<3> f, Centre centre, float h, double T, double dt) {
  const double r = 0.2;
  AdvectionParams ap;
  ap.spacing = h;
  ap.surface = SurfaceMode::Regenerate;
  Advector<3> adv(sampled(Sphere<3>(centre(0.0), r), h), f, ap);
  adv.advance_to(T, dt);
  const Sphere<3> s(centre(adv.time()), r);
  Drift d;
  for (size_t i = 0; i < adv.surface().size(); ++i) {
    const double e = s.sdf(adv.surface().position(i).cast<double>());
    d.mean += e;
    d.max = std::max(d.max, std::abs(e));
  }
  d.mean /= double(adv.surface().size());
  d.volume = measure_volume(adv.level_set()).volume / (4.0 / 3.0 * M_PI * r * r * r) - 1.0;
  return d;
}

}  // namespace

TEST_CASE("regenerate: rigid translation and rotation of a sphere drift by O(h^4) per rebuild") {
  // Rigid motions carry a sphere exactly (RK4 is exact on a uniform field
  // and errs by (omega dt)^5 on a rotation), so all drift is the rebuild's:
  // each rebuild re-projects P onto the fitted zero set, whose offset from
  // the sphere (r / R = 2.5 at h = 0.04, 5 at h = 0.02) is kept. Measured
  // per rebuild: mean outward drift 4.5e-6 (h = 0.04) and 2.4e-7 (h = 0.02)
  // under translation, 3.8e-6 and 2.5e-7 under rotation: order 4.0 to 4.2
  // in h. Checked: outward and of order > 3 (a plane-distance march, or any
  // first-order error in the projection, gives order 2 or less); volume and
  // shape within about 2.5x the measured values.
  const VecD<3> c(0.5, 0.5, 0.5), u(1.0, 0.5, 0.25);
  auto moved = [&](double t) { return VecD<3>(c + u * t); };
  const Drift t4 = run(std::make_shared<Uniform>(u), moved, 0.04f, 0.08, 0.01);  // 8 rebuilds
  const Drift t2 = run(std::make_shared<Uniform>(u), moved, 0.02f, 0.08, 0.01);
  INFO("translation: mean drift ", t4.mean, " / ", t2.mean, ", max ", t4.max, " / ", t2.max, ", volume ",
       t4.volume, " / ", t2.volume);
  CHECK(t4.mean > 0.0);
  CHECK(std::log2(t4.mean / t2.mean) > 3.0);
  CHECK(std::abs(t4.volume) < 1.5e-3);  // measured 5.5e-4
  CHECK(std::abs(t2.volume) < 6e-5);    // measured 2.0e-5
  CHECK(t4.max < 0.02 * 0.04);          // measured 2.8e-4 = 0.007 h
  CHECK(t2.max < 0.005 * 0.02);         // measured 4.7e-5 = 0.0024 h

  VelocityFieldSpec fs;
  fs.name = "rotation";
  fs.period = 1.0;
  fs.center.assign(3, 0.5);
  const auto rot = make_velocity_field<3>(fs);
  auto turned = [](double t) {
    const double a = 2.0 * M_PI * t;  // about +z through (0.5, 0.5, 0.5), from (0.5, 0.75, 0.5)
    return VecD<3>(0.5 - 0.25 * std::sin(a), 0.5 + 0.25 * std::cos(a), 0.5);
  };
  const Drift r4 = run(rot, turned, 0.04f, 0.2, 0.02);  // 10 rebuilds, omega dt = 0.126
  const Drift r2 = run(rot, turned, 0.02f, 0.2, 0.02);
  INFO("rotation: mean drift ", r4.mean, " / ", r2.mean, ", max ", r4.max, " / ", r2.max, ", volume ", r4.volume,
       " / ", r2.volume);
  CHECK(r4.mean > 0.0);
  CHECK(std::log2(r4.mean / r2.mean) > 3.0);
  CHECK(std::abs(r4.volume) < 2e-3);    // measured 8.1e-4
  CHECK(std::abs(r2.volume) < 1e-4);    // measured 3.7e-5
  CHECK(r4.max < 0.02 * 0.04);          // measured 4.2e-4 = 0.010 h
  CHECK(r2.max < 0.006 * 0.02);         // measured 5.2e-5 = 0.0026 h
}

TEST_CASE("regenerate: a static slab of thickness h thickens at every rebuild, carry mode keeps it") {
  // Zero velocity, so a rebuild should be a fixed point. The signed distance
  // of a slab |z| - w/2 has a kink on the mid-plane, w/2 from each face; with
  // w = h < 2R the quadratic fits at the faces straddle it, and a parabola
  // through a V lies below it between kink and window ends, so the fitted
  // zero set is outside the face. Measured at h = 0.04: half-thickness of P
  // 0.509 h (carry, the exact faces up to the sampling) and in regenerate
  // mode 0.549 h after the initial rebuild, then +0.04 h per rebuild (0.785 h
  // after 6), against +0.0017 h per rebuild at w = 2h.
  const float h = 0.04f;
  const BoxShape<3> box(VecD<3>(0.5, 0.5, 0.5), VecD<3>(0.3, 0.3, 0.5 * h));
  auto half_thickness = [&](SurfaceMode mode) {
    AdvectionParams ap;
    ap.spacing = h;
    ap.surface = mode;
    Advector<3> adv(sampled(box, h), std::make_shared<Uniform>(VecD<3>::Zero()), ap);
    for (int k = 0; k < 6; ++k) adv.step(0.01);
    double z = 0.0;
    int n = 0;
    for (size_t i = 0; i < adv.surface().size(); ++i) {
      const Vec<3> p = adv.surface().position(i);
      if (std::abs(p[0] - 0.5) < 0.15f && std::abs(p[1] - 0.5) < 0.15f) z += std::abs(p[2] - 0.5), ++n;
    }
    return z / n / h;
  };
  const double carry = half_thickness(SurfaceMode::Carry), regen = half_thickness(SurfaceMode::Regenerate);
  INFO("half-thickness / h after 6 static steps: carry ", carry, ", regenerate ", regen);
  CHECK(std::abs(carry - 0.5) < 0.02);  // exact faces, sampled at h / 2
  CHECK(regen > 0.7);                   // 0.5 + 6 x 0.04 less slack: the bias is re-applied each rebuild
}

TEST_CASE("regenerate: a static gap of width h between two slabs widens at every rebuild") {
  // The mirror case: outside, in the gap, the distance is w/2 - |z| from the
  // mid-plane, a ridge; the parabola through it lies above it near the
  // faces, so the fitted zero set is inside the solids and regenerating
  // eats them (the squeeze test of test_topology.cpp loses volume this way).
  const float h = 0.04f;
  const double g = h, t = 4.0 * h;  // gap, slab thickness
  const BoxShape<3> a(VecD<3>(0.5, 0.5, 0.5 + 0.5 * (g + t)), VecD<3>(0.3, 0.3, 0.5 * t));
  const BoxShape<3> b(VecD<3>(0.5, 0.5, 0.5 - 0.5 * (g + t)), VecD<3>(0.3, 0.3, 0.5 * t));
  const Csg<3> both(CsgOp::Union, std::make_shared<BoxShape<3>>(a), std::make_shared<BoxShape<3>>(b));
  auto half_gap = [&](SurfaceMode mode) {
    AdvectionParams ap;
    ap.spacing = h;
    ap.surface = mode;
    Advector<3> adv(sampled(both, h), std::make_shared<Uniform>(VecD<3>::Zero()), ap);
    for (int k = 0; k < 6; ++k) adv.step(0.01);
    double z = 0.0;
    int n = 0;
    for (size_t i = 0; i < adv.surface().size(); ++i) {
      const Vec<3> p = adv.surface().position(i);
      if (std::abs(p[0] - 0.5) < 0.15f && std::abs(p[1] - 0.5) < 0.15f && std::abs(p[2] - 0.5) < 0.5 * g + 2 * h)
        z += std::abs(p[2] - 0.5), ++n;
    }
    return z / n / h;
  };
  const double carry = half_gap(SurfaceMode::Carry), regen = half_gap(SurfaceMode::Regenerate);
  INFO("half-gap / h after 6 static steps: carry ", carry, ", regenerate ", regen);
  CHECK(std::abs(carry - 0.5) < 0.02);
  CHECK(regen > 0.7);  // measured 0.794 (+0.049 h per rebuild); carry 0.510
}
