// The particle state (pbls/fluids/particles.h): construction and the
// invariant check that names the offending particle.
#include "pbls/base/error.h"
#include "pbls/fluids/particles.h"

#include <doctest/doctest.h>

#include <limits>

using namespace pbls;

TEST_CASE("particles: made at rest with the given density and radius, in 1D, 2D and 3D") {
  auto f1 = make_fluid_particles<1>({VecD<1>(0.0), VecD<1>(0.5)}, 1000.0, 0.1);
  auto f3 = make_fluid_particles<3>(std::vector<VecD<3>>(5, VecD<3>(1, 2, 3)), 1.0, 0.2);
  CHECK(f1.size() == 2);
  CHECK(f1.density[1] == 1000.0);
  CHECK(f1.radius[0] == 0.1);
  CHECK(f3.velocity[2].size() == 5);
  CHECK(f3.velocity_of(4).norm() == 0.0);
  f3.set_velocity(4, VecD<3>(1, -2, 3));
  CHECK(f3.velocity[1][4] == -2.0);
  CHECK(f3.velocity_of(4) == VecD<3>(1, -2, 3));
}

TEST_CASE("particles: bad state is refused, naming the particle and the quantity") {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH_AS(make_fluid_particles<2>({VecD<2>(0, 0)}, 0.0, 0.1), doctest::Contains("rest density"), Error);
  CHECK_THROWS_WITH_AS(make_fluid_particles<2>({VecD<2>(0, 0)}, 1.0, -1.0), doctest::Contains("kernel radius"), Error);
  CHECK_THROWS_WITH_AS(make_fluid_particles<2>({VecD<2>(0, 0), VecD<2>(nan, 0)}, 1.0, 0.1),
                       "fluid particles: position of particle 1 is not finite (component 0 = nan)", Error);
  auto f = make_fluid_particles<2>(std::vector<VecD<2>>(4, VecD<2>(0, 0)), 1.0, 0.1);
  CHECK_NOTHROW(validate(f, "t"));
  f.velocity[1][3] = nan;
  CHECK_THROWS_WITH_AS(validate(f, "fluid step"), "fluid step: velocity of particle 3 is not finite (component 1 = nan)",
                       Error);
  f.velocity[1][3] = 0.0;
  f.density[2] = -1.0;
  CHECK_THROWS_WITH_AS(validate(f, "t"), "t: density of particle 2 must be positive and finite, got -1", Error);
  f.density[2] = 1.0;
  f.radius[0] = 0.0;
  CHECK_THROWS_WITH_AS(validate(f, "t"), doctest::Contains("kernel radius of particle 0"), Error);
  f.radius[0] = 0.1;
  f.pressure[1] = std::numeric_limits<double>::infinity();
  CHECK_THROWS_WITH_AS(validate(f, "t"), "t: pressure of particle 1 is not finite", Error);
  f.pressure[1] = 0.0;
  f.pressure.pop_back();
  CHECK_THROWS_WITH_AS(validate(f, "t"), "t: pressure has 3 entries for 4 particles", Error);
}
