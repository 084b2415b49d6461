// Topology changes (thesis sec. 1.2.1: merging and pinching without special
// cases): component counts of the zero set (topology.h) through merging,
// pinching, advection and tearing.
#include "pbls/base/error.h"
#include "pbls/core/sampling.h"
#include "pbls/core/shapes.h"
#include "pbls/evolution/advection.h"
#include "pbls/evolution/simulation.h"
#include "pbls/evolution/surface_samples.h"
#include "pbls/evolution/topology.h"
#include "pbls/evolution/volume.h"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

using namespace pbls;

namespace {

std::string counts(const ComponentCount& c) {
  auto at = [](const std::array<float, 3>& p) {
    return "@(" + std::to_string(p[0]) + "," + std::to_string(p[1]) + "," + std::to_string(p[2]) + ") ";
  };
  std::string s = std::to_string(c.bodies.size()) + " bodies (";
  for (size_t k = 0; k < c.bodies.size(); ++k) s += std::to_string(c.bodies[k]) + (k ? at(c.body_nodes[k]) : " ");
  s += "), " + std::to_string(c.cavities.size()) + " cavities (";
  for (size_t k = 0; k < c.cavities.size(); ++k) s += std::to_string(c.cavities[k]) + at(c.cavity_nodes[k]);
  return s + ")";
}

LevelSet<3> two_spheres(float h, double r, double gap_centres) {
  auto a = std::make_shared<Sphere<3>>(Vec3d(-gap_centres / 2, 0, 0), r);
  auto b = std::make_shared<Sphere<3>>(Vec3d(gap_centres / 2, 0, 0), r);
  const Csg<3> u(CsgOp::Union, a, b);
  SampleParams<3> sp;
  sp.spacing = h;
  sp.band = 6.0f * h;  // the scene file's default, 3 kernel radii
  LevelSetParams lp;
  lp.radius = 2.0f * h;
  return LevelSet<3>(sample_shape<3>(u, sp), lp);
}


// Surface samples of the zero set against the exact union of two spheres
// of radius r centred at (-+c, 0, 0): the largest distance from the exact
// surface and the largest angle between the sample's normal and the exact
// normal, away from the crease circle (farther than `skip` from it) and
// over the neck region (|x| < neck).
struct UnionError {
  double far_dist = 0, far_angle = 0, neck_dist = 0, neck_roughness = 0, neck_rms = 0;
  size_t far = 0, neck = 0;
};

UnionError union_error(const LevelSet<3>& ls, double r, double c, double skip, double neck) {
  UnionError e;
  const SurfaceSamples<3> P = project_near_interface(ls);
  const double crease_r = std::sqrt(std::max(0.0, r * r - c * c));
  std::vector<size_t> in_neck;
  for (size_t i = 0; i < P.size(); ++i) {
    const Vec3d x = P.position(i).cast<double>();
    const Vec3d ctr(x.x() < 0 ? -c : c, 0, 0);
    const double dist = std::abs((x - ctr).norm() - r);
    const double to_crease = std::hypot(x.x(), std::hypot(x.y(), x.z()) - crease_r);
    if (std::abs(x.x()) < neck) {
      in_neck.push_back(i);
      e.neck_dist = std::max(e.neck_dist, dist);
    }
    if (to_crease > skip) {
      ++e.far;
      e.far_dist = std::max(e.far_dist, dist);
      const Vec3d n_exact = (x - ctr).normalized();
      const double cosang = std::clamp(n_exact.dot(P.normal_of(i).cast<double>()), -1.0, 1.0);
      e.far_angle = std::max(e.far_angle, std::acos(cosang));
    }
  }
  // Roughness in the neck: the exact shape there (a surface of revolution
  // about x) has normals in the plane of x and the radial direction, so
  // the angle of a normal out of that plane is 0 for any rotationally
  // symmetric neck, rounded or not; ripples of the point spacing tilt it.
  e.neck = in_neck.size();
  for (size_t i : in_neck) {
    const Vec3d x = P.position(i).cast<double>();
    const Vec3d radial = Vec3d(0, x.y(), x.z()).normalized();
    const Vec3d azimuth = Vec3d::UnitX().cross(radial);
    const double a = std::asin(std::min(1.0, std::abs(azimuth.dot(P.normal_of(i).cast<double>()))));
    e.neck_roughness = std::max(e.neck_roughness, a);
    e.neck_rms += a * a;
  }
  e.neck_rms = std::sqrt(e.neck_rms / std::max<size_t>(1, e.neck));
  return e;
}

double union_volume(double r, double d) {
  const double lens = d < 2 * r ? M_PI * (4 * r + d) * (2 * r - d) * (2 * r - d) / 12.0 : 0.0;
  return 2.0 * 4.0 / 3.0 * M_PI * r * r * r - lens;
}

}  // namespace

TEST_CASE("topology: count_components on shapes of known topology") {
  const float h = 0.02f;
  auto sample = [&](const Shape<3>& shape, SampleFill fill) {
    SampleParams<3> sp;
    sp.spacing = h;
    sp.fill = fill;
    LevelSetParams lp;
    lp.radius = 2.0f * h;
    return LevelSet<3>(sample_shape<3>(shape, sp), lp);
  };
  auto big = std::make_shared<Sphere<3>>(Vec3d(0, 0, 0), 0.4);
  auto small = std::make_shared<Sphere<3>>(Vec3d(0, 0, 0), 0.2);
  // A narrow band has an empty core that no support reaches: it must be
  // inside (the nearest point's extrapolation), not a cavity.
  const ComponentCount ball = count_components(sample(*big, SampleFill::Band));
  INFO("ball: " << counts(ball));
  CHECK(ball.bodies.size() == 1);
  CHECK(ball.cavities.empty());
  CHECK(ball.unsupported > 0);
  // A hollow shell: one body, one cavity, two surfaces.
  const ComponentCount shell = count_components(sample(Csg<3>(CsgOp::Difference, big, small), SampleFill::Inside));
  INFO("shell: " << counts(shell));
  CHECK(shell.bodies.size() == 1);
  CHECK(shell.cavities.size() == 1);
  CHECK(shell.surfaces() == 2);
  // Two balls 0.06 (3 h) apart are two bodies; the gap's nodes link the outside.
  auto a = std::make_shared<Sphere<3>>(Vec3d(-0.23, 0, 0), 0.2);
  auto b = std::make_shared<Sphere<3>>(Vec3d(0.23, 0, 0), 0.2);
  const ComponentCount two = count_components(sample(Csg<3>(CsgOp::Union, a, b), SampleFill::Band));
  INFO("two: " << counts(two));
  CHECK(two.bodies.size() == 2);
  CHECK(two.cavities.empty());
  CHECK_THROWS_AS(count_components(LevelSet<3>{}), Error);
}

TEST_CASE("topology: two spheres merge under normal motion into one smooth body") {
  // The case of issue 16 as a scene file gives it: r = 0.3, centres 0.7
  // apart, h = 0.02 (R = 2h, band 3R), speed 1, one simulation step per
  // frame of 1/40 s. The fronts meet at t = 0.05.
  const double r0 = 0.3, d = 0.7;
  Simulation<3> sim(two_spheres(0.02f, r0, d), {OperationSpec{"normal_motion", 0.0, INFINITY, {{"speed", "1"}}}});
  for (int f = 1; f <= 4; ++f) {
    sim.step(0.025);
    const double r = r0 + sim.time();
    // Components on a lattice of h / 2 (a speck of one point spacing is
    // several nodes): two before contact, then one body and no cavity.
    const ComponentCount c = count_components(sim.level_set(), {0.01f});
    INFO("t = " << sim.time() << ": " << counts(c));
    CHECK(c.cavities.empty());
    if (f == 2) {  // t = 0.05: the spheres touch; one body or two are both right
      CHECK(c.bodies.size() >= 1);
      CHECK(c.bodies.size() <= 2);
      continue;
    }
    CHECK(c.bodies.size() == (f == 1 ? 2u : 1u));
    if (f == 1) continue;
    // Away from the crease (4 R from it) the surface is the union of the
    // grown spheres: measured 2e-5 from it (0.001 h) and 0.001 rad off its
    // normal; the bounds leave a factor 5 to 10. The old SSP-RK3 scheme on
    // the fitted gradient: 0.026 and 3 rad.
    const UnionError e = union_error(sim.level_set(), r, d / 2, 4 * 0.04, 0.08);
    MESSAGE("t = " << sim.time() << ": far from the crease " << e.far_dist << ", " << e.far_angle << " rad; neck RMS "
                   << e.neck_rms << " rad");
    CHECK(e.far > 10000);
    CHECK(e.far_dist < 1e-4);
    CHECK(e.far_angle < 0.01);
    // The neck against a converged reference: the exact union of the grown
    // spheres has a crease that no MLS fit of radius R resolves, so the best
    // this spacing can do is the exact union sampled directly, whose neck
    // scatters out of the plane of the meridian by 0.023 rad RMS (a rotationally
    // symmetric surface has 0). Measured after evolving: 0.031 at t = 0.075,
    // 0.030 at t = 0.1 (0.33 with the old scheme, which left ripples of the
    // point spacing). Bound: 2.5 times the reference.
    if (f == 4) {
      const UnionError ref = union_error(two_spheres(0.02f, r, d), r, d / 2, 4 * 0.04, 0.08);
      MESSAGE("reference neck RMS " << ref.neck_rms << " rad");
      CHECK(e.neck > 1000);
      CHECK(e.neck_rms < 2.5 * ref.neck_rms);
    }
  }
  // Volume against the exact union of spheres of radius r0 + t: the MLS fill
  // of the crease (a ring of section ~R^2) and the fits' error; measured
  // 8e-5 relative; bound 1e-3.
  const double r = r0 + sim.time();
  const VolumeEstimate v = measure_volume(sim.level_set(), {});
  MESSAGE("volume " << v.volume << ", exact union " << union_volume(r, d));
  CHECK(std::abs(v.volume / union_volume(r, d) - 1) < 1e-3);
}

TEST_CASE("topology: a dumbbell pinches into two bodies under mean curvature flow") {
  // Two balls r0 = 0.25 at x = -+0.45 joined by a bar of radius rho = 0.07
  // (exposed over |x| < 0.2, about 6 rho: a short neck between big balls is
  // a saddle of small mean curvature and need not pinch at all).
  // A cylinder of radius rho under mean curvature flow (kappa = 1 / rho)
  // follows rho^2 - 2t and pinches at t = rho^2 / 2 = 0.00245; the balls
  // shrink as r0^2 - 4t. h = 0.0175 (R = 0.035, rho = 4 h): the bar is
  // resolved by two kernel radii and the flow runs ~60 steps of 0.1 R^2.
  const float h = 0.0175f;
  const double r0 = 0.25, c = 0.45, rho = 0.07, T = 0.006;
  auto a = std::make_shared<Sphere<3>>(Vec3d(-c, 0, 0), r0);
  auto b = std::make_shared<Sphere<3>>(Vec3d(c, 0, 0), r0);
  auto bar = std::make_shared<Capsule<3>>(Vec3d(-c, 0, 0), Vec3d(c, 0, 0), rho);
  const Csg<3> dumbbell(CsgOp::Union, std::make_shared<Csg<3>>(CsgOp::Union, a, b), bar);
  SampleParams<3> sp;
  sp.spacing = h;
  sp.band = 6.0f * h;
  LevelSetParams lp;
  lp.radius = 2.0f * h;
  LevelSet<3> ls(sample_shape<3>(dumbbell, sp), lp);
  REQUIRE(count_components(ls).bodies.size() == 1);
  // The bar pinches between t = 0.002 and 0.004 (measured; the cylinder
  // estimate, 0.00245, ignores the junctions).
  Simulation<3> sim(std::move(ls), {OperationSpec{"mean_curvature", 0.0, INFINITY, {}}});
  for (int f = 1; f <= 3; ++f) {
    sim.step(T / 3);
    const ComponentCount cc = count_components(sim.level_set());
    MESSAGE("t = " << sim.time() << ": " << counts(cc));
    if (f >= 2) {
      // Two balls, equal (symmetric about x = 0) to a few lattice nodes.
      REQUIRE(cc.bodies.size() >= 2);
      CHECK(cc.bodies[1] > 6000);
      CHECK(std::abs(double(cc.bodies[0]) - double(cc.bodies[1])) < 0.02 * double(cc.bodies[0]));
      CHECK(cc.cavities.empty());
      // Known defect, not fixed (issue 16 notes): one speck of a single
      // lattice node appears 3R off the bar's junction, at the band's outer
      // edge, where the one-sided fits give garbage curvature speeds between
      // redistancings (a narrow-band cutoff of the speed removed it but broke
      // the sphere convergence test). Bounded here so that it cannot grow.
      CHECK(cc.bodies.size() <= 3);
      for (size_t k = 2; k < cc.bodies.size(); ++k) CHECK(cc.bodies[k] <= 2);
    }
  }
  // The far caps (x beyond the ball centres, away from the bar's stump)
  // against the shrinking sphere r^2 = r0^2 - 4t, and smooth: the normal
  // within a few degrees of the exact radial one. Tolerances: the sphere
  // test of test_normal_flow.cpp measures ~1e-3 at this spacing; 3e-3 and
  // 0.05 rad leave room for the bar's influence.
  const SurfaceSamples<3> P = project_near_interface(sim.level_set());
  const double r = std::sqrt(r0 * r0 - 4.0 * sim.time());
  double worst = 0, worst_angle = 0;
  size_t n = 0;
  for (size_t i = 0; i < P.size(); ++i) {
    const Vec3d x = P.position(i).cast<double>();
    if (std::abs(x.x()) < c + 0.05) continue;
    const Vec3d ctr(x.x() < 0 ? -c : c, 0, 0);
    ++n;
    worst = std::max(worst, std::abs((x - ctr).norm() - r));
    worst_angle = std::max(worst_angle, std::acos(std::clamp((x - ctr).normalized().dot(P.normal_of(i).cast<double>()), -1.0, 1.0)));
  }
  MESSAGE("far caps: " << n << " samples, radius error " << worst << ", normal " << worst_angle << " rad");
  CHECK(n > 1000);
  CHECK(worst < 3e-3);
  CHECK(worst_angle < 0.05);
}

namespace {

// Pushes the two half-spaces x < 0 and x > 0 towards each other and back:
// u = (-V tanh(x / eps) cos(pi t / T), 0, 0). Far from x = 0 it translates
// (each ball moves V T / pi by t = T / 2); near x = 0 it compresses, so two
// facing caps approach exponentially and never touch (the exact flow is a
// diffeomorphism), and at t = T everything is back where it started.
class SqueezeField : public VelocityField<3> {
 public:
  SqueezeField(double speed, double width, double period) : V_(speed), eps_(width), T_(period) {}
  Vec3d velocity(const Vec3d& x, double t) const override {
    return Vec3d(-V_ * std::tanh(x.x() / eps_) * std::cos(M_PI * t / T_), 0, 0);
  }
  MatD<3> jacobian(const Vec3d& x, double t) const override {
    MatD<3> J = MatD<3>::Zero();
    const double ch = std::cosh(x.x() / eps_);
    J(0, 0) = -V_ / (eps_ * ch * ch) * std::cos(M_PI * t / T_);
    return J;
  }
  std::string name() const override { return "squeeze"; }

 private:
  double V_, eps_, T_;
};

}  // namespace

TEST_CASE("topology: two balls advected into contact and apart separate again") {
  // Balls r = 0.3 at x = -+0.35 (caps 0.1 apart), h = 0.02. V = 2,
  // eps = 0.05, T = 0.3: the caps come within h / 8 of each other at
  // t = T / 2, below what kernels of radius R = 2h resolve, so the level
  // set merges them; the flow then pulls them apart and at t = T the exact
  // solution is the two balls again.
  const double r0 = 0.3, d = 0.7, T = 0.3;
  auto field = std::make_shared<SqueezeField>(2.0, 0.05, T);
  // The exact gap at T / 2, by RK4 on the cap point x = d / 2 - r0.
  double cap = d / 2 - r0;
  for (int k = 0; k < 1500; ++k) cap = advance_point<3>(*field, Integrator::Rk4, Vec3d(cap, 0, 0), k * T / 3000, T / 3000).x();
  AdvectionParams ap;
  ap.spacing = 0.02f;
  Advector<3> adv(two_spheres(0.02f, r0, d), field, ap);
  adv.advance_to(T / 2, 0.01);
  const ComponentCount mid = count_components(adv.level_set(), {0.01f});
  MESSAGE("t = T/2: exact gap " << 2 * cap << ", " << counts(mid));
  // A gap of h / 8 is under-resolved: one body, and no speck or bubble.
  CHECK(cap < 0.0025);
  CHECK(mid.bodies.size() == 1);
  CHECK(mid.cavities.empty());
  adv.advance_to(T, 0.01);
  const LevelSet<3> end = adv.level_set();
  const ComponentCount c = count_components(end, {0.01f});
  MESSAGE("t = T: " << counts(c));
  CHECK(c.bodies.size() == 2);
  CHECK(c.cavities.empty());
  // Back to the balls: the carried surface samples P are the exactly
  // transported interface (advection.h); the rebuilt zero set should lie
  // within a small fraction of h of the balls, also at the caps that
  // touched (the reconstruction there lost the gap and regained it from P).
  // Measured 3.2e-5 (0.0016 h) and 0.0014 rad; volume 4e-6 relative.
  // Bounds 3e-4 (h / 70) and 1e-4.
  const UnionError e = union_error(end, r0, d / 2, 0.0, 0.0);
  MESSAGE("t = T: largest distance from the balls " << e.far_dist << ", normal " << e.far_angle << " rad");
  CHECK(e.far > 10000);
  CHECK(e.far_dist < 3e-4);
  const VolumeEstimate v = measure_volume(end, {});
  MESSAGE("volume " << v.volume << " exact " << union_volume(r0, d));
  CHECK(std::abs(v.volume / union_volume(r0, d) - 1) < 1e-4);
}

TEST_CASE("topology: Enright's sheet tears at t = 1.5 and closes again by t = 3") {
  // Enright's test (docs/reference-tests.md): the ball r = 0.15 is drawn
  // into a sheet thinner than the spacing near t = T / 2 = 1.5, where the
  // level set tears it into pieces; the carried surface samples keep the
  // whole interface, so the ball comes back whole at t = 3. h = 0.02 (a
  // coarse run: seconds; the benchmark runs h = 0.01).
  auto ball = std::make_shared<Sphere<3>>(Vec3d(0.35, 0.35, 0.35), 0.15);
  SampleParams<3> sp;
  sp.spacing = 0.02f;
  sp.band = 6.0f * sp.spacing;
  LevelSetParams lp;
  lp.radius = 2.0f * sp.spacing;
  AdvectionParams ap;
  ap.spacing = sp.spacing;
  Advector<3> adv(LevelSet<3>(sample_shape<3>(*ball, sp), lp), std::make_shared<EnrightField>(3.0), ap);
  adv.advance_to(1.5, 0.02);
  const ComponentCount torn = count_components(adv.level_set());
  size_t specks = 0;
  for (size_t b : torn.bodies) specks += b <= 2;
  // Reported, not asserted: how the sheet tears depends on h (measured at
  // h = 0.02: 74 bodies, the two largest 820 and 778 nodes, 44 of at most 2
  // nodes, no cavity).
  MESSAGE("t = 1.5, h = 0.02: " << torn.bodies.size() << " bodies (largest " << torn.bodies[0] << " nodes, " << specks
                                << " of at most 2 nodes), " << torn.cavities.size() << " cavities");
  CHECK(torn.bodies.size() >= 1);
  adv.advance_to(3.0, 0.02);
  const LevelSet<3> end = adv.level_set();
  const ComponentCount c = count_components(end);
  MESSAGE("t = 3: " << counts(c));
  CHECK(c.bodies.size() == 1);
  CHECK(c.cavities.empty());
  const VolumeEstimate v = measure_volume(end, {});
  const double exact = 4.0 / 3.0 * M_PI * 0.15 * 0.15 * 0.15;
  MESSAGE("t = 3: volume " << v.volume << " exact " << exact);
  // Measured 4e-5 relative (the carried samples return the ball; the fits
  // at R / r = 0.27 and the quadrature); bound 1e-3.
  CHECK(std::abs(v.volume / exact - 1) < 1e-3);
}
