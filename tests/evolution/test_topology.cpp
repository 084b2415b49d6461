// Topology changes (thesis sec. 1.2.1: merging and pinching without special
// cases): component counts of the zero set (topology.h) through merging,
// pinching, advection and tearing.
#include "pbls/base/error.h"
#include "pbls/core/sampling.h"
#include "pbls/core/shapes.h"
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
  std::string s = std::to_string(c.bodies.size()) + " bodies (";
  for (size_t b : c.bodies) s += std::to_string(b) + " ";
  s += "), " + std::to_string(c.cavities.size()) + " cavities (";
  for (size_t b : c.cavities) s += std::to_string(b) + " ";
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
