// Advection (thesis sec. 4.1): rigid rotation keeps the shape, the vortex
// and Enright's deformation return to the initial shape with little volume
// change, the thesis' regenerate mode accumulates its re-projection bias,
// and bad input is refused.
#include "pbls/evolution/advection.h"
#include "pbls/base/error.h"
#include "pbls/core/sampling.h"
#include "pbls/evolution/volume.h"

#include <doctest/doctest.h>
#include <tbb/global_control.h>

#include <cmath>

using namespace pbls;

namespace {

template <int D>
LevelSet<D> sampled_sphere(const VecD<D>& c, double r, float h) {
  SampleParams<D> sp;
  sp.spacing = h;
  sp.band = 6.0f * h;
  LevelSetParams lp;
  lp.radius = 2.0f * h;
  return LevelSet<D>(sample_shape<D>(Sphere<D>(c, r), sp), lp);
}

struct Outcome {
  double volume_change = 0.0;  ///< relative, at the end
  double carried_error = 0.0;  ///< largest |sdf| of the carried samples P
  double surface_error = 0.0;  ///< largest |sdf| of the final field's zero set
  double mid_volume_change = 0.0;
};

// Runs field `f` on a sphere to time T (and measures at T/2), comparing
// the end state with the initial sphere.
template <int D>
Outcome run(VelocityFieldPtr<D> f, const VecD<D>& c, double r, float h, double T, double dt,
            AdvectionParams ap = {}) {
  const LevelSet<D> ls0 = sampled_sphere<D>(c, r, h);
  const double v0 = measure_volume(ls0).volume;
  ap.spacing = h;
  Advector<D> adv(ls0, f, ap);
  Outcome o;
  adv.advance_to(0.5 * T, dt);
  o.mid_volume_change = measure_volume(adv.level_set()).volume / v0 - 1.0;
  adv.advance_to(T, dt);
  const LevelSet<D> ls = adv.level_set();
  o.volume_change = measure_volume(ls).volume / v0 - 1.0;
  const Sphere<D> s(c, r);
  for (size_t i = 0; i < adv.surface().size(); ++i)
    o.carried_error = std::max(o.carried_error, std::abs(s.sdf(adv.surface().position(i).template cast<double>())));
  const SurfaceSamples<D> P = project_near_interface(ls);
  for (size_t i = 0; i < P.size(); ++i)
    o.surface_error = std::max(o.surface_error, std::abs(s.sdf(P.position(i).template cast<double>())));
  return o;
}

template <int D>
VelocityFieldPtr<D> rotation(double period) {
  VelocityFieldSpec fs;
  fs.name = "rotation";
  fs.period = period;
  fs.center.assign(D, 0.5);
  return make_velocity_field<D>(fs);
}

}  // namespace

TEST_CASE("advection: one revolution of a rigid rotation keeps the disk and the sphere") {
  // 2D: disk r = 0.15 at (0.5, 0.75), h = 0.01, 100 RK4 steps
  // (omega dt = 0.063). Measured: area 2e-6, samples 2.5e-6, zero set 5e-6.
  const Outcome o2 = run<2>(rotation<2>(1.0), VecD<2>(0.5, 0.75), 0.15, 0.01f, 1.0, 0.01);
  INFO("2D: area ", o2.volume_change, " carried ", o2.carried_error, " surface ", o2.surface_error);
  CHECK(std::abs(o2.volume_change) < 2e-5);
  CHECK(o2.carried_error < 1e-5);
  CHECK(o2.surface_error < 3e-5);
  // 3D, coarse: h = 0.03 (r / R = 2.5). Measured: volume 4e-5, 1e-4.
  const Outcome o3 = run<3>(rotation<3>(1.0), VecD<3>(0.5, 0.75, 0.5), 0.15, 0.03f, 1.0, 0.02);
  INFO("3D: volume ", o3.volume_change, " carried ", o3.carried_error, " surface ", o3.surface_error);
  CHECK(std::abs(o3.volume_change) < 2e-4);
  CHECK(o3.surface_error < 3e-4);
}

TEST_CASE("advection: forward Euler at the same step does not keep the shape") {
  // The trajectory error of Euler on a rotation is r (omega dt)^2 / 2 per
  // step, ~0.03 after a revolution here: the integrator matters.
  AdvectionParams ap;
  ap.integrator = Integrator::Euler;
  const Outcome o = run<2>(rotation<2>(1.0), VecD<2>(0.5, 0.75), 0.15, 0.01f, 1.0, 0.01, ap);
  CHECK(o.carried_error > 1e-2);
}

TEST_CASE("advection: the single vortex returns the disk (T = 8, h = 0.01)") {
  // Measured: area change 1.4% at t = 4 (a filament thinner than h, which
  // the fits represent with a bias; the samples hold it exactly) and 1e-5
  // at t = 8; zero set within 1e-5 of the circle. Tolerances are about 10x.
  VelocityFieldSpec fs;
  fs.name = "vortex";
  const Outcome o = run<2>(make_velocity_field<2>(fs), VecD<2>(0.5, 0.75), 0.15, 0.01f, 8.0, 0.02);
  INFO("area change at 4: ", o.mid_volume_change, ", at 8: ", o.volume_change, "; surface error ", o.surface_error);
  CHECK(std::abs(o.mid_volume_change) < 0.03);
  CHECK(std::abs(o.volume_change) < 2e-4);
  CHECK(o.surface_error < 1e-4);
}

TEST_CASE("advection: Enright's deformation returns the sphere at coarse resolution (h = 0.025)") {
  // r / R = 3. Measured: volume change -1.2% at t = 1.5 and -1.3e-4 at
  // t = 3, zero set within 5.6e-4 (0.02 h) of the sphere. OpenVDB's WENO5 on
  // a 100^3 grid loses 35% by t = 3; the tolerance here is 0.5%.
  VelocityFieldSpec fs;
  fs.name = "enright";
  AdvectionParams ap;
  const Outcome o = run<3>(make_velocity_field<3>(fs), VecD<3>(0.35, 0.35, 0.35), 0.15, 0.025f, 3.0, 0.02, ap);
  INFO("volume change at 1.5: ", o.mid_volume_change, ", at 3: ", o.volume_change, "; surface error ",
       o.surface_error, ", carried ", o.carried_error);
  CHECK(std::abs(o.volume_change) < 5e-3);
  CHECK(std::abs(o.mid_volume_change) < 0.05);
  CHECK(o.surface_error < 0.1 * 0.025);
}

TEST_CASE("advection: the thesis' regenerate mode accumulates its re-projection bias and carry mode does not") {
  // The vortex at h = 0.02 for T = 4 (the filament reaches about h): each
  // regenerate rebuild re-projects P onto the fitted zero set, so the thin
  // filament's fit bias is applied again every step and kept.
  VelocityFieldSpec fs;
  fs.name = "vortex";
  fs.period = 4.0;
  AdvectionParams carry, regen;
  regen.surface = SurfaceMode::Regenerate;
  const auto f = make_velocity_field<2>(fs);
  const Outcome oc = run<2>(f, VecD<2>(0.5, 0.75), 0.15, 0.02f, 4.0, 0.02, carry);
  const Outcome og = run<2>(f, VecD<2>(0.5, 0.75), 0.15, 0.02f, 4.0, 0.02, regen);
  INFO("area change at T: carry ", oc.volume_change, ", regenerate ", og.volume_change);
  CHECK(std::abs(og.volume_change) > 10.0 * std::abs(oc.volume_change));
  CHECK(std::abs(oc.volume_change) < 1e-3);
}

TEST_CASE("advection: results do not depend on the number of threads") {
  // Every parallel loop writes per-index results and every reduction or
  // greedy pass (resampling, the heap, volume sums) runs in a fixed order.
  VelocityFieldSpec fs;
  fs.name = "vortex";
  auto run_with = [&](int threads) {
    tbb::global_control gc(tbb::global_control::max_allowed_parallelism, size_t(threads));
    AdvectionParams ap;
    ap.spacing = 0.01f;
    Advector<2> adv(sampled_sphere<2>(VecD<2>(0.5, 0.75), 0.15, 0.01f), make_velocity_field<2>(fs), ap);
    adv.advance_to(1.0, 0.02);
    const LevelSet<2> ls = adv.level_set();
    return std::make_tuple(adv.surface().pos, ls.points().value, measure_volume(ls).volume);
  };
  const auto one = run_with(1), two = run_with(2);
  CHECK(std::get<0>(one) == std::get<0>(two));
  CHECK(std::get<1>(one) == std::get<1>(two));
  CHECK(std::get<2>(one) == std::get<2>(two));
}

TEST_CASE("advection: bad input is refused") {
  const LevelSet<2> ls = sampled_sphere<2>(VecD<2>(0.5, 0.5), 0.2, 0.02f);
  const auto f = rotation<2>(1.0);
  AdvectionParams ap;
  CHECK_THROWS_WITH_AS(Advector<2>(ls, f, ap), "advection: spacing must be positive and finite, got 0", Error);
  ap.spacing = 0.02f;
  ap.rebuild_interval = -1;
  CHECK_THROWS_AS(Advector<2>(ls, f, ap), Error);
  ap.rebuild_interval = 0;
  ap.surface_interval = 0;
  CHECK_THROWS_WITH_AS(Advector<2>(ls, f, ap), "advection: surface_interval must be at least 1, got 0", Error);
  ap = {};
  ap.spacing = 0.02f;
  CHECK_THROWS_WITH_AS(Advector<2>(ls, nullptr, ap), "advection: no velocity field", Error);
  Advector<2> adv(ls, f, ap);
  CHECK_THROWS_WITH_AS(adv.step(-0.1), "advection: time step must be positive and finite, got -0.1", Error);
  CHECK_THROWS_AS(adv.step(0.0), Error);
  CHECK_THROWS_AS(adv.step(std::nan("")), Error);
  CHECK_THROWS_AS(adv.step(std::numeric_limits<double>::infinity()), Error);
  adv.step(0.01);
  CHECK_THROWS_WITH_AS(adv.advance_to(0.0, 0.01), "advection: cannot advance to t = 0 from t = 0.01", Error);
  CHECK_THROWS_AS(adv.advance_to(1.0, -1.0), Error);
  CHECK_THROWS_WITH_AS(parse_surface_mode("keep"), "unknown surface mode 'keep'; valid: carry, regenerate", Error);
  // No zero crossing: nothing to project onto.
  PointCloud<2> pc;
  for (int i = 0; i < 30; ++i) pc.push_back(Vec2f(0.01f * i, 0.0f), 1.0f);
  LevelSetParams lp;
  lp.radius = 0.02f;
  CHECK_THROWS_AS(Advector<2>(LevelSet<2>(pc, lp), f, ap), Error);
}
