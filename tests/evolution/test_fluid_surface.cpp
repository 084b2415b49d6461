// The free-surface builder (pbls/evolution/fluid_surface.h) against
// analytic shapes: particles on the lattice of spacing h filling a ball or a
// box, the level set's volume against the fluid's N h^3 and its zero set
// against the exact surface, at three spacings halving each time.
#include "pbls/evolution/fluid_surface.h"
#include "pbls/evolution/topology.h"
#include "pbls/evolution/volume.h"

#include <doctest/doctest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <cstdio>
#include <functional>
#include <random>

using namespace pbls;

namespace {

constexpr double kPi = 3.14159265358979323846;

// Cell centres (i + 1/2) h of the lattice where inside(x) holds, over [lo, hi]^3.
std::vector<Vec3d> lattice(double h, double lo, double hi, const std::function<bool(const Vec3d&)>& inside) {
  std::vector<Vec3d> x;
  const int n0 = int(std::floor(lo / h)) - 1, n1 = int(std::ceil(hi / h)) + 1;
  for (int k = n0; k <= n1; ++k)
    for (int j = n0; j <= n1; ++j)
      for (int i = n0; i <= n1; ++i) {
        const Vec3d p((i + 0.5) * h, (j + 0.5) * h, (k + 0.5) * h);
        if (inside(p)) x.push_back(p);
      }
  return x;
}

// Mean |phi| on the exact surface: at n points of a Fibonacci sphere.
double ball_surface_error(const LevelSet<3>& ls, const Vec3d& c, double r) {
  const int n = 400;
  double sum = 0.0;
  for (int i = 0; i < n; ++i) {
    const double z = 1.0 - (2.0 * i + 1.0) / n, s = std::sqrt(1.0 - z * z), a = 2.399963229728653 * i;
    const Vec3d p = c + r * Vec3d(s * std::cos(a), s * std::sin(a), z);
    sum += std::abs(double(ls.value(p.cast<float>())));
  }
  return sum / n;
}

struct BallResult {
  double volume_error;  // relative, against N h^3
  double surface_error; // mean |phi| on the exact sphere, in units of r
};

BallResult ball(double h, bool correction) {
  const Vec3d c(0.0137, -0.0071, 0.0093);  // off the lattice's symmetry
  const double r = 0.3;
  const auto x = lattice(h, -0.4, 0.4, [&](const Vec3d& p) { return (p - c).norm() < r; });
  FluidSurfaceParams fp;
  fp.spacing = h;
  fp.curvature_correction = correction;
  fp.volume_correction = false;  // the construction's own accuracy (the correction is tested below)
  const FluidSurface s = build_fluid_surface(x, {}, fp);
  const double fluid = double(x.size()) * h * h * h;
  VolumeParams vp;
  vp.coarse = false;
  const double v = measure_volume(s.level_set, vp).volume;
  return {v / fluid - 1.0, ball_surface_error(s.level_set, c, r) / r};
}

}  // namespace

// Why these tolerances. The fluid is the union of the particles' cells; on
// a ball that union is a staircase within h of the sphere, so the zero set
// can only approach the sphere at first order in h: the test asks for an
// observed order of at least 0.8 in the mean |phi| on the exact sphere
// (measured 0.085 h, 0.086 h, 0.088 h at h = r/5, r/10, r/20: order 1.0).
// The volume must track the fluid's N h^3 within 1% at every spacing (the
// issue's bound; measured +0.47%, +0.36%, +0.20%, of which the particles'
// balls add +0.17%, +0.07%, +0.03%: staircase particles just outside the
// indicator's smooth surface). Without the curvature correction the
// threshold's shrinkage shows: measured -0.28% at r/20, the sign the
// heat-flow argument of fluid_surface.h predicts.
TEST_CASE("fluid surface: a ball of particles, volume and surface against exact, convergence as h halves") {
  BallResult b[3];
  const double h0 = 0.3 / 5.0;
  for (int k = 0; k < 3; ++k) {
    b[k] = ball(h0 / double(1 << k), true);
    std::printf("ball h = r/%d: volume %+.5f, mean |phi| on the sphere %.5f r\n", 5 << k, b[k].volume_error,
                b[k].surface_error);
    CHECK(std::abs(b[k].volume_error) < 0.01);
  }
  const double order1 = std::log2(b[0].surface_error / b[1].surface_error);
  const double order2 = std::log2(b[1].surface_error / b[2].surface_error);
  CHECK(order1 > 0.8);
  CHECK(order2 > 0.8);
  // At r/20 the surface is within 0.15 h of the sphere on average.
  CHECK(b[2].surface_error < 0.15 * (h0 / 4) / 0.3);
  const BallResult plain = ball(h0 / 4, false);
  std::printf("without the curvature correction, r/20: volume %+.5f\n", plain.volume_error);
  CHECK(plain.volume_error < 0.0);  // the shrinkage the correction removes
  CHECK(plain.volume_error < b[2].volume_error);
}

// (The ball, box and ball-design tests measure the surface without its
// volume correction: what they guard is the construction's own accuracy,
// which the correction would hide; the correction has its own tests at the
// end.)
// A box of side a filled exactly by the lattice: N h^3 = a^3. The faces are
// flat, where the half-space inversion is exact: the zero set at each face
// centre within 0.02 h (the lattice sum's aliasing, 0.3% of F at R_F = 3 h,
// is 0.01 h there). The smoothing rounds the twelve edges and eight
// corners, a loss of order h^2 / a^2 without the particles' balls (+0.32%,
// +0.057%, +0.022% at a/8, a/16, a/32); the edge and corner particles then
// lie outside the indicator's surface and their balls restore most of it:
// measured +0.097%, +0.006%, +0.009% (the last two at the quadrature's own
// error, about 1e-4). Asked: within 0.2% at a/8, 0.05% from a/16, and
// smaller at a/16 than at a/8.
TEST_CASE("fluid surface: a box of particles, faces exact and the edge rounding converging") {
  const double a = 0.4;
  double loss[3];
  for (int k = 0; k < 3; ++k) {
    const double h = a / double(8 << k);
    const auto x = lattice(h, 0.0, a, [&](const Vec3d& p) {
      return p[0] > 0 && p[0] < a && p[1] > 0 && p[1] < a && p[2] > 0 && p[2] < a;
    });
    REQUIRE(std::abs(double(x.size()) * h * h * h - a * a * a) < 1e-9);
    FluidSurfaceParams fp;
    fp.spacing = h;
    fp.volume_correction = false;  // the construction's own accuracy
    const FluidSurface s = build_fluid_surface(x, {}, fp);
    const float m = float(a / 2);
    const Vec<3> faces[6] = {{0, m, m}, {float(a), m, m}, {m, 0, m}, {m, float(a), m}, {m, m, 0}, {m, m, float(a)}};
    for (const Vec<3>& f : faces) CHECK(std::abs(s.level_set.value(f)) < 0.02 * h);
    VolumeParams vp;
    vp.coarse = false;
    loss[k] = 1.0 - measure_volume(s.level_set, vp).volume / (a * a * a);
    std::printf("box h = a/%d: volume loss %+.5f\n", 8 << k, loss[k]);
    CHECK(std::abs(loss[k]) < (k == 0 ? 0.002 : 0.0005));
  }
  CHECK(std::abs(loss[1]) < std::abs(loss[0]));
}

TEST_CASE("fluid surface: two separate blobs are two components, touching ones are one") {
  const double h = 0.02, r = 0.1;
  for (const double gap : {0.1, -0.02}) {  // centre distance 2 r + gap
    const Vec3d c0(0, 0, 0), c1(2 * r + gap, 0.003, -0.002);
    const auto x = lattice(h, -0.2, 0.5, [&](const Vec3d& p) { return (p - c0).norm() < r || (p - c1).norm() < r; });
    std::vector<Vec3d> v(x.size(), Vec3d(1.0, -2.0, 0.5));
    FluidSurfaceParams fp;
    fp.spacing = h;
    const FluidSurface s = build_fluid_surface(x, v, fp);
    const ComponentCount cc = count_components(s.level_set);
    CHECK(cc.bodies.size() == (gap > 0 ? 2u : 1u));
    CHECK(cc.cavities.empty());
    // Every point carries a velocity; a uniform flow is reproduced exactly
    // (a weighted mean of equal vectors).
    REQUIRE(s.level_set.points().has_velocity());
    for (size_t i = 0; i < s.level_set.size(); i += 97)
      CHECK((s.level_set.points().velocity_of(i) - Vec<3>(1.0f, -2.0f, 0.5f)).norm() < 1e-5f);
    // The particles come first in input order, with their own positions.
    const PointCloud<3> in = input_order_points(s.level_set);
    REQUIRE(s.particles == x.size());
    for (size_t i = 0; i < x.size(); i += 31) CHECK((in.position(i) - x[i].cast<float>()).norm() == 0.0f);
  }
}

TEST_CASE("fluid surface: bad input is an error naming the particle") {
  FluidSurfaceParams fp;
  fp.spacing = 0.1;
  std::vector<Vec3d> x = {Vec3d(0, 0, 0), Vec3d(0.1, 0, 0), Vec3d(NAN, 0, 0)};
  CHECK_THROWS_WITH(build_fluid_surface(x, {}, fp), doctest::Contains("particle 2 has a non-finite position"));
  CHECK_THROWS_WITH(build_fluid_surface({}, {}, fp), doctest::Contains("no particles"));
  fp.spacing = 0.0;
  CHECK_THROWS_WITH(build_fluid_surface({Vec3d(0, 0, 0)}, {}, fp), doctest::Contains("spacing"));
}

// The particles' own balls (fluid_surface.h, "Balls"): what the indicator
// alone loses, measured on the interpolated level set (the thing rendered
// and measured), h = 1 cm. Seeded jitter, so the cases are fixed.
namespace {

struct Enclosed {
  double volume;   // measured, in N h^3
  size_t outside;  // particles with phi > 0 at their own position
};

Enclosed enclosed(const std::vector<Vec3d>& x, double h, float ball_radius = FluidSurfaceParams{}.ball_radius) {
  FluidSurfaceParams fp;
  fp.spacing = h;
  fp.ball_radius = ball_radius;
  fp.volume_correction = false;  // what the balls do (the correction would hide it; tested below)
  const FluidSurface s = build_fluid_surface(x, {}, fp);
  VolumeParams vp;
  vp.coarse = false;
  size_t outside = 0;
  for (const Vec3d& p : x) outside += s.level_set.value(p.cast<float>()) > 0.0f;
  return {measure_volume(s.level_set, vp).volume / (double(x.size()) * h * h * h), outside};
}

// nx x ny x nz particles on the cell centres of spacing h, each moved by
// up to +-jitter h / 2 per axis.
std::vector<Vec3d> slab(double h, int nx, int ny, int nz, double jitter, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  std::vector<Vec3d> x;
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const double a = jitter * u(rng), b = jitter * u(rng), c = jitter * u(rng);
        x.push_back(Vec3d((i + 0.5 + a) * h, (j + 0.5 + b) * h, (k + 0.5 + c) * h));
      }
  return x;
}

}  // namespace

// Spray: one particle alone, at six offsets from the node lattice. Without
// the balls its indicator peaks at 0.12 (no surface at all, and the fits
// beyond the band made 10 to 24 h^3 of spurious inside). With r0 = 0.5 h
// it must be inside its surface and enclose h^3 on average within 15%
// (measured 0.75 to 1.08 h^3, mean 0.88: a ball under h on nodes of spacing
// h with a kernel radius of 2 h depends on where it sits), each offset
// within [0.5, 1.5] h^3. The radius of the particle's own volume, 0.62 h,
// encloses 1.48 to 1.76 h^3 (the interpolation fattens it): the mean test
// rejects it.
TEST_CASE("fluid surface: an isolated particle is inside its surface and encloses its own volume") {
  const double h = 0.01;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  double mean = 0.0;
  for (int t = 0; t < 6; ++t) {
    const double a = u(rng), b = u(rng), c = u(rng);
    const Vec3d x(0.3 + a * h, 0.2 + b * h, 0.1 + c * h);
    const Enclosed e = enclosed({x}, h);
    std::printf("isolated particle, offset %d: %.3f h^3, outside %zu\n", t, e.volume, e.outside);
    CHECK(e.outside == 0);
    CHECK(e.volume > 0.5);
    CHECK(e.volume < 1.5);
    mean += e.volume / 6.0;
  }
  std::printf("isolated particle: mean %.3f h^3\n", mean);
  CHECK(std::abs(mean - 1.0) < 0.15);
}

// A sheet one particle thick, disordered (+-h/4 per axis, the state of
// the dam break's sheets after the impact): the indicator alone loses two
// thirds of it (measured 0.37 N h^3, 159 of the 256 particles outside);
// with the balls it encloses N h^3 within 10% (measured +2.5%: the kernel
// radius of 2 h cannot carry a body thinner than about h, and rounds it
// up), and at most 2% of the particles lie outside (measured 4 of 256:
// every particle's own sample is inside, but the fits blended from its
// neighbours' can put the zero set just inside a particle of a sheet this
// thin; restoring -r_p at those samples after the march did not move
// them and cost 7% more volume). A filament of 20 particles in a
// row (a jet breaking up): inside, within 25% (measured 0.83 N h^3; 1.61
// without balls, all of it spurious, every particle outside).
TEST_CASE("fluid surface: a disordered one-particle sheet and a filament keep their particles inside") {
  const double h = 0.01;
  const std::vector<Vec3d> sheet = slab(h, 16, 16, 1, 0.5, 11);
  const Enclosed s = enclosed(sheet, h), s0 = enclosed(sheet, h, 0.0f);
  std::printf("disordered sheet: %.4f N h^3, outside %zu (without balls %.4f, outside %zu)\n", s.volume, s.outside,
              s0.volume, s0.outside);
  CHECK(double(s.outside) <= 0.02 * double(sheet.size()));
  CHECK(std::abs(s.volume - 1.0) < 0.10);
  const Enclosed f = enclosed(slab(h, 20, 1, 1, 0.0, 1), h);
  std::printf("filament: %.4f N h^3, outside %zu\n", f.volume, f.outside);
  CHECK(f.outside == 0);
  CHECK(std::abs(f.volume - 1.0) < 0.25);
}

// The balls must not make a body the indicator already carries bulge. A
// rest block of 10^3 particles on the lattice (the indicator's surface
// lies h/2 beyond the outermost layer, exactly the cells' faces): within
// 0.3% of N h^3 (measured -0.03%; balls of 0.5 h on every particle, not
// tapered: +1.2%, which fails). The same block disordered by +-h/4: within
// 1% (measured +0.08%).
TEST_CASE("fluid surface: the balls leave a rest block as the indicator makes it") {
  const double h = 0.01;
  const Enclosed b = enclosed(slab(h, 10, 10, 10, 0.0, 1), h), j = enclosed(slab(h, 10, 10, 10, 0.5, 5), h);
  std::printf("rest block: %.5f N h^3, disordered %.5f\n", b.volume, j.volume);
  CHECK(std::abs(b.volume - 1.0) < 0.003);
  CHECK(b.outside == 0);
  CHECK(std::abs(j.volume - 1.0) < 0.01);
  CHECK(j.outside == 0);
}

// The surface with its balls is finite and the same for any thread count:
// a disordered block with a disordered sheet above it and a few isolated
// particles (every branch of the builder), built on 1 and on 4 threads,
// every point's value bit for bit.
TEST_CASE("fluid surface: finite and identical for any thread count") {
  const double h = 0.01;
  std::vector<Vec3d> x = slab(h, 8, 8, 4, 0.5, 21);
  for (const Vec3d& p : slab(h, 8, 8, 1, 0.5, 22)) x.push_back(p + Vec3d(0, 0, 7 * h));
  for (int i = 0; i < 4; ++i) x.push_back(Vec3d((2 + 1.7 * i) * h, 3.3 * h, 12.4 * h));
  FluidSurfaceParams fp;
  fp.spacing = h;
  std::vector<float> values[2];
  for (const int threads : {1, 4}) {
    tbb::global_control gc(tbb::global_control::max_allowed_parallelism, size_t(threads));
    values[threads == 4] = input_order_points(build_fluid_surface(x, {}, fp).level_set).value;
  }
  REQUIRE(values[0].size() == values[1].size());
  size_t differ = 0, nonfinite = 0;
  for (size_t i = 0; i < values[0].size(); ++i) {
    differ += values[0][i] != values[1][i];
    nonfinite += !std::isfinite(values[0][i]);
  }
  CHECK(differ == 0);
  CHECK(nonfinite == 0);
}

// The volume correction (fluid_surface.h, "Volume correction").
//
// On a lattice ball of radius r = 10 h the uncorrected surface encloses
// +0.36% of N h^3 (the ball test above). The offset must be the one the
// geometry predicts, c = (V_before - N h^3) / A with A = 4 pi r_N^2 the
// area of the sphere of volume N h^3 (V(c) = V(0) - A c to first order),
// within 5% (the second-order term is c / r ~ 1e-4 of it; 5% allows the
// surface's own wobble of 0.09 h about the sphere, which changes its area
// by less than 1%); afterwards the volume within 1e-4 relative (the
// correction's tolerance); every value moved by exactly c (the fits
// reproduce constants: float rounding of the values, 1e-6 h); no particle
// outside.
TEST_CASE("fluid surface: the volume correction offsets a ball by the amount its area predicts") {
  const double h = 0.03, r = 0.3;
  const Vec3d ctr(0.0137, -0.0071, 0.0093);
  const auto x = lattice(h, -0.4, 0.4, [&](const Vec3d& p) { return (p - ctr).norm() < r; });
  FluidSurfaceParams fp;
  fp.spacing = h;
  fp.volume_correction = false;
  const FluidSurface plain = build_fluid_surface(x, {}, fp);
  fp.volume_correction = true;
  const FluidSurface s = build_fluid_surface(x, {}, fp);
  const FluidVolumeCorrection& vc = s.volume;
  const double target = double(x.size()) * h * h * h, rN = std::cbrt(3.0 * target / (4.0 * kPi));
  const double predicted = (vc.before - target) / (4.0 * kPi * rN * rN);
  std::printf("ball volume correction: before %+.5f, after %+.2e, offset %.5f h (predicted %.5f h), %d measures\n",
              vc.before / target - 1.0, vc.after / target - 1.0, vc.offset / h, predicted / h, vc.evaluations);
  REQUIRE(vc.applied);
  CHECK(!vc.clamped);
  CHECK(vc.target == doctest::Approx(target).epsilon(1e-12));
  CHECK(std::abs(vc.before / target - 1.0) > 1e-3);  // there is something to correct
  CHECK(std::abs(vc.offset - predicted) < 0.05 * std::abs(predicted));
  CHECK(std::abs(vc.after / target - 1.0) < 1e-4);
  VolumeParams vp;
  vp.coarse = false;
  CHECK(std::abs(measure_volume(s.level_set, vp).volume / target - 1.0) < 1e-4);
  const std::vector<float> a = input_order_points(plain.level_set).value, b = input_order_points(s.level_set).value;
  REQUIRE(a.size() == b.size());
  double worst = 0.0;
  for (size_t i = 0; i < a.size(); ++i) worst = std::max(worst, std::abs(double(b[i]) - double(a[i]) - vc.offset));
  CHECK(worst < 1e-6 * h);
  size_t outside = 0;
  for (const Vec3d& p : x) outside += s.level_set.value(p.cast<float>()) > 0.0f;
  CHECK(outside == 0);
}

// Where the construction is furthest off: the disordered one-particle
// sheet (+2.5% uncorrected) and a disordered block with a sheet above it
// and three isolated particles (+0.29%). Corrected: within 1e-4 of N h^3,
// the offset a small fraction of h (the sheet's excess over its two faces,
// 2 N h^2: 0.0125 h predicted, 0.0094 h measured), asked under 0.1 h, and
// the particles left outside at most 2% (measured 4 of 256 and 1 of 323).
// With a clamp of 0.001 h the correction stops there and says so.
TEST_CASE("fluid surface: the volume correction on a disordered sheet, spray, and its clamp") {
  const double h = 0.01;
  std::vector<Vec3d> mixed = slab(h, 8, 8, 4, 0.5, 21);
  for (const Vec3d& p : slab(h, 8, 8, 1, 0.5, 22)) mixed.push_back(p + Vec3d(0, 0, 7 * h));
  for (int i = 0; i < 3; ++i) mixed.push_back(Vec3d((2 + 2.7 * i) * h, 3.3 * h, 12.4 * h));
  for (const std::vector<Vec3d>& x : {slab(h, 16, 16, 1, 0.5, 11), mixed}) {
    FluidSurfaceParams fp;
    fp.spacing = h;
    const FluidSurface s = build_fluid_surface(x, {}, fp);
    const FluidVolumeCorrection& vc = s.volume;
    size_t outside = 0;
    for (const Vec3d& p : x) outside += s.level_set.value(p.cast<float>()) > 0.0f;
    std::printf("%zu particles: before %+.5f, after %+.2e, offset %.4f h, %d measures, outside %zu\n", x.size(),
                vc.before / vc.target - 1.0, vc.after / vc.target - 1.0, vc.offset / h, vc.evaluations, outside);
    CHECK(std::abs(vc.before / vc.target - 1.0) > 1e-3);
    CHECK(std::abs(vc.after / vc.target - 1.0) < 1e-4);
    CHECK(std::abs(vc.offset) < 0.1 * h);
    CHECK(!vc.clamped);
    CHECK(double(outside) <= 0.02 * double(x.size()));
    fp.max_volume_offset = 0.001f;
    const FluidSurface c = build_fluid_surface(x, {}, fp);
    CHECK(c.volume.clamped);
    CHECK(std::abs(c.volume.offset) == doctest::Approx(0.001 * h).epsilon(1e-9));
    CHECK(std::abs(c.volume.after - vc.target) > std::abs(vc.after - vc.target));
  }
}
