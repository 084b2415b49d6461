// Topology changes (thesis sec. 1.2.1: merging and pinching without special
// cases): component counts of the zero set (topology.h) through merging,
// pinching, advection and tearing.
#include "pbls/base/error.h"
#include "pbls/core/sampling.h"
#include "pbls/core/shapes.h"
#include "pbls/evolution/simulation.h"
#include "pbls/evolution/topology.h"
#include "pbls/evolution/volume.h"

#include <doctest/doctest.h>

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

}  // namespace

TEST_CASE("merge probe") {
  Simulation<3> sim(two_spheres(0.02f, 0.3, 0.7), {OperationSpec{"normal_motion", 0.0, INFINITY, {{"speed", "1"}}}});
  for (int f = 1; f <= 4; ++f) {
    sim.step(0.025);
    const ComponentCount c = count_components(sim.level_set(), {0.01f});
    MESSAGE("t = " << sim.time() << ": " << counts(c));
  }
}
