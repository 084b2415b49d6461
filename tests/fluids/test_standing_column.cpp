// The thesis' standing water column (sec. 7.6) with the weakly compressible
// fluid: what happens here, pinned. The thesis: "a steady column of water
// was never achieved". Here the column blows up, and how is the finding:
// the failure time scales as 1/c and does not move when dt is halved, so
// the growth is an instability of the MLS space discretisation (an
// acoustic mode growing at a rate proportional to c), not of the time
// step (docs/chapter7.md sec. 7.6).
#include "pbls/fluids/weakly_compressible.h"

#include <doctest/doctest.h>

#include <cctype>
#include <cmath>
#include <cstring>
#include <string>

using namespace pbls;

namespace {

StandingColumnResult column(double c, double cfl, BoxWalls<2>::Mode walls, double gravity = 9.81) {
  StandingColumnParams p;
  p.spacing = 0.1;  // 5 x 10 particles: the behaviour of the 200- and 800-particle runs, in milliseconds
  p.eos.sound_speed = c;
  p.cfl = cfl;
  p.walls = walls;
  p.gravity = gravity;
  p.end_time = 0.5;
  p.sample_interval = 0.005;
  return run_standing_column(p);
}

// The particle index an error message names ("particle N" or "point N"), or -1.
int named_index(const std::string& m) {
  for (const char* key : {"particle ", "point "}) {
    const size_t at = m.rfind(key);
    if (at != std::string::npos && at + std::strlen(key) < m.size() && std::isdigit(m[at + std::strlen(key)]))
      return std::stoi(m.substr(at + std::strlen(key)));
  }
  return -1;
}

}  // namespace

TEST_CASE("standing column: reflection walls, the column blows up at t ~ 1.5 / c, independent of dt") {
  // Measured (h = 0.1, R = 2.5 h, jitter 0.25, seed 7): failure at t =
  // 0.145, 0.07625, 0.04 for c = 10, 20, 40 (c t = 1.45, 1.53, 1.60), at
  // particle 45 of the top row each time (a fit starved of neighbours or
  // a negative density), and
  // the same times to 1% with dt halved. The bounds [1.0, 2.2] on c t and
  // 5% on the dt change leave margin for other seeds' rounding; a stable
  // column (or a time-step instability, whose failure time would halve
  // with dt) fails them.
  double ct[3];
  int k = 0;
  for (double c : {10.0, 20.0, 40.0}) {
    const StandingColumnResult a = column(c, 0.25, BoxWalls<2>::Mode::Reflection);
    const StandingColumnResult b = column(c, 0.125, BoxWalls<2>::Mode::Reflection);
    MESSAGE("c = ", c, ": failed ", a.failed, " at ", a.failure_time, " (dt ", a.dt, "), ", b.failure_time,
            " (dt ", b.dt, "): ", a.failure);
    REQUIRE(a.failed);
    REQUIRE(b.failed);
    // With reflection the free surface goes first: a particle of the top
    // row (indices 45 to 49).
    CHECK(named_index(a.failure) >= 45);
    ct[k++] = c * a.failure_time;
    CHECK(c * a.failure_time > 1.0);
    CHECK(c * a.failure_time < 2.2);
    CHECK(std::abs(b.failure_time - a.failure_time) < 0.05 * a.failure_time);
    // Before it fails the RMS velocity has grown far beyond free fall's
    // g t (the column is not merely falling: it is coming apart).
    const ColumnSample& last = a.samples.back();
    CHECK(last.rms_velocity > 3.0 * 9.81 * last.time);
  }
  // 1/c scaling: the spread of c t over a factor 4 in c stays within 25%.
  CHECK(std::max({ct[0], ct[1], ct[2]}) < 1.25 * std::min({ct[0], ct[1], ct[2]}));
}

TEST_CASE("standing column: collision walls fail too, near the bottom") {
  // Measured: c = 10 fails at t = 0.14, c = 20 at 0.125, with a negative
  // density at a particle of the lower rows (index < 20: the two bottom
  // rows of 5). The thesis tried both walls; neither held the column.
  for (double c : {10.0, 20.0}) {
    const StandingColumnResult r = column(c, 0.25, BoxWalls<2>::Mode::Collision);
    MESSAGE("collision, c = ", c, ": failed at ", r.failure_time, ": ", r.failure);
    REQUIRE(r.failed);
    CHECK(r.failure_time < 0.3);
    const int i = named_index(r.failure);
    CHECK(i >= 0);
    CHECK(i < 20);
  }
}

TEST_CASE("standing column: without gravity the column at rest stays exactly at rest") {
  // rho = rho0, p = 0, u = 0 is an exact steady state of the discrete
  // equations: nothing seeds the unstable modes, so the failure above is
  // started by gravity's forcing, not by the set-up.
  const StandingColumnResult r = column(20.0, 0.25, BoxWalls<2>::Mode::Reflection, 0.0);
  CHECK_FALSE(r.failed);
  CHECK(r.steps > 100);
  for (const ColumnSample& s : r.samples) {
    CHECK(s.rms_velocity == 0.0);
    CHECK(s.density_error_max == 0.0);
  }
}
