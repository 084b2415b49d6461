// pbls bench enright | zalesak | vortex | march: the surface-evolution
// benchmarks, one JSON object each on stdout.
//
// Resolution: --spacing h is the spacing of the points near the interface;
// the points fill only a band of half-width 3R (R = 2h) about it. h = 0.01
// in Enright's unit cube is the spacing of a 100^3 grid's samples, which is
// what OpenVDB's figures (WENO5 + TVD-RK3 on 100^3: 23% of the volume lost
// by t = 1.5, 35% by t = 3; docs/reference-tests.md sec. 8) are measured at.
#include "render/cli/args.h"
#include "pbls/base/timing.h"
#include "bench_evolution.h"
#include "render/bench/benchmarks.h"

#include "pbls/evolution/advection.h"
#include "pbls/evolution/marching.h"
#include "pbls/core/sampling.h"
#include "pbls/evolution/volume.h"

#include <nlohmann/json.hpp>
#include <tbb/global_control.h>
#include <tbb/task_arena.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <numbers>

namespace pbls::app {

namespace {

using Json = nlohmann::json;


// Options every advection benchmark takes.
struct RunOptions {
  float spacing = 0.0f;
  double dt = 0.0;
  AdvectionParams advection;
  int threads = 0;
};

// The defaults of spacing and dt are each benchmark's own.
void add_run_options(Args& args, double spacing, double dt) {
  args.add_option("--spacing", "H", "point spacing h near the interface; the points fill a band of half-width 3R "
                  "about it, R = 2h")
      .number(1e-4, 100.0)
      .default_value(spacing);
  args.add_option("--dt", "T", "largest time step").number(1e-6, 1000.0).default_value(dt);
  args.add_option("--integrator", "NAME", "time integrator of the trajectories (rk3 is ssp_rk3)")
      .choices({"euler", "ssp_rk3", "rk3", "rk4"})
      .default_value("rk4");
  args.add_option("--surface", "MODE", "carry: the surface samples move with the flow and are resampled; "
                  "regenerate: they are projected again from the rebuilt field at every rebuild")
      .choices({"carry", "regenerate"})
      .default_value("carry");
  args.add_option("--surface-interval", "N", "steps between resamplings of the surface samples (carry)")
      .integer(1, 1000)
      .default_value(1);
  args.add_option("--threads", "N", "threads").integer(1, 1024).default_text("all cores");
  args.add_flag("--json", "indent the JSON by two spaces (else by one)");
}

RunOptions read_run_options(const Args& args) {
  RunOptions o;
  o.spacing = float(args.number("spacing"));
  o.dt = args.number("dt");
  o.advection.spacing = o.spacing;
  o.advection.integrator = parse_integrator(args.value("integrator"));
  o.advection.surface = parse_surface_mode(args.value("surface"));
  o.advection.surface_interval = int(args.integer("surface-interval"));
  o.threads = int(args.get_int("threads").value_or(tbb::this_task_arena::max_concurrency()));
  return o;
}

Json method_json(const Advector<3>& a, const RunOptions& o) {
  const AdvectionParams& p = a.params();
  return {{"spacing", o.spacing},
          {"kernel_radius", a.radius()},
          {"band_half_width", 3.0 * a.radius()},
          {"surface_sample_spacing", 0.5 * o.spacing},
          {"dt", o.dt},
          {"integrator", to_string(p.integrator)},
          {"surface_mode", to_string(p.surface)},
          {"surface_interval", p.surface_interval},
          {"threads", o.threads}};
}

template <int D>
Json stats_json(const AdvectionStats& s) {
  return {{"steps", s.steps},
          {"field_rebuilds", s.rebuilds},
          {"surface_samples_inserted", s.surface_inserted},
          {"surface_samples_removed", s.surface_removed},
          {"band_points_inserted", s.band_inserted},
          {"band_points_removed", s.band_removed},
          {"unconnected_points_total", s.unconnected_total},
          {"isolated_points_total", s.isolated_total},
          {"projection_failures", s.projection_failed}};
}

// Distances between the zero set of `ls` and an exact shape, both ways:
// from the level set's surface (its projected near-interface points) to the
// shape, |sdf(p)|; and from the shape's surface (sample points projected
// onto its zero set) to the level set, |phi| / |grad phi| there.
template <int D>
std::pair<double, double> surface_distances(const LevelSet<D>& ls, const Shape<D>& shape, float h) {
  double to_shape = 0.0, to_field = 0.0;
  const SurfaceSamples<D> P = project_near_interface(ls);
  for (size_t i = 0; i < P.size(); ++i)
    to_shape = std::max(to_shape, std::abs(shape.sdf(VecD<D>(P.position(i).template cast<double>()))));
  SampleParams<D> sp;
  sp.spacing = h;
  sp.band = h;
  const PointCloud<D> c = sample_shape<D>(shape, sp);
  for (size_t i = 0; i < c.size(); ++i) {
    // Move the sample onto the exact surface along the sdf gradient.
    VecD<D> x = c.position(i).template cast<double>();
    for (int it = 0; it < 3; ++it) x -= shape.sdf(x) * shape.gradient(x);
    const DolbowSample<D> s = ls.template dolbow<kValue | kGradient>(x.template cast<float>());
    const double g = s.gradient.norm();
    const double d = s.valid() && g > 0.0 ? std::abs(double(s.value)) / g : std::numeric_limits<double>::infinity();
    to_field = std::max(to_field, d);
  }
  return {to_shape, to_field};
}

template <int D>
double carried_error(const SurfaceSamples<D>& P, const Shape<D>& shape) {
  double e = 0.0;
  for (size_t i = 0; i < P.size(); ++i) e = std::max(e, std::abs(shape.sdf(VecD<D>(P.position(i).template cast<double>()))));
  return e;
}

void print(const Args& args, const Json& j) {
  if (args.flag("json")) std::cout << j.dump(2) << "\n";
  else std::cout << j.dump(1) << "\n";
}

}  // namespace

Json run_enright(const EnrightOptions& eo) {
  RunOptions o;
  o.spacing = eo.spacing;
  o.dt = eo.dt;
  o.advection = eo.advection;
  o.advection.spacing = eo.spacing;
  o.threads = eo.threads > 0 ? eo.threads : tbb::this_task_arena::max_concurrency();
  tbb::global_control gc(tbb::global_control::max_allowed_parallelism, size_t(o.threads));
  const auto t_start = Clock::now();
  const Sphere<3> sphere(Vec3d(0.35, 0.35, 0.35), 0.15);
  SampleParams<3> sp;
  sp.spacing = o.spacing;
  sp.band = 6.0f * o.spacing;
  LevelSetParams lp;
  lp.radius = 2.0f * o.spacing;
  const LevelSet<3> ls0(sample_shape<3>(sphere, sp), lp);
  VelocityFieldSpec fs;
  fs.name = "enright";
  fs.period = 3.0;
  Advector<3> adv(ls0, make_velocity_field<3>(fs), o.advection);
  double measure_s = 0.0;
  auto measure = [&](const LevelSet<3>& ls) {
    const auto t0 = Clock::now();
    const VolumeEstimate v = measure_volume(ls);
    measure_s += seconds_since(t0);
    return v;
  };
  const VolumeEstimate v0 = measure(ls0);
  const size_t points0 = ls0.size(), samples0 = adv.surface().size();
  const size_t bytes0 = ls0.memory_bytes();

  adv.advance_to(1.5, o.dt);
  const LevelSet<3> ls15 = adv.level_set();
  const VolumeEstimate v15 = measure(ls15);
  const size_t points15 = ls15.size(), samples15 = adv.surface().size();
  Json diagnostics;
  if (eo.diagnostics) {
    // The thinnest sheets at t = 1.5 are under R thick, where the fits of a
    // distance are biased (the field, not P, is off). Two checks: the same
    // field measured at half the quadrature cell, and the field rebuilt from
    // the same carried samples at half the spacing.
    VolumeParams fine_cell;
    fine_cell.cell = 0.125f * ls15.radius();
    fine_cell.coarse = false;
    auto t_fine = Clock::now();
    const double v15_fine_cell = measure_volume(ls15, fine_cell).volume;
    const LevelSet<3> ls15_half = level_set_from_surface(adv.surface(), 0.5f * o.spacing);
    VolumeParams half_cell;
    half_cell.cell = 0.25f * ls15_half.radius();
    half_cell.coarse = false;
    const double v15_half = measure_volume(ls15_half, half_cell).volume;
    measure_s += seconds_since(t_fine);
    diagnostics = {{"volume_loss_t1_5_quadrature_cell_R_over_8", 1.0 - v15_fine_cell / v0.volume},
                   {"volume_loss_t1_5_rebuilt_at_half_spacing", 1.0 - v15_half / v0.volume},
                   {"points_t1_5_rebuilt_at_half_spacing", ls15_half.size()}};
  }
  adv.advance_to(3.0, o.dt);
  const LevelSet<3> ls3 = adv.level_set();
  const VolumeEstimate v3 = measure(ls3);
  const auto t0 = Clock::now();
  const auto [to_sphere, to_field] = surface_distances<3>(ls3, sphere, o.spacing);
  measure_s += seconds_since(t0);

  Json j = {{"benchmark", "enright"},
            {"resolution", "points at spacing h near the interface (h = 0.01: a 100^3 grid's sample spacing), "
                           "in a band of half-width 3R about it; R = 2h"},
            {"points", points0},
            {"bytes_t0", bytes0},
            {"points_t1_5", points15},
            {"points_t3", ls3.size()},
            {"surface_samples", samples0},
            {"surface_samples_t1_5", samples15},
            {"surface_samples_t3", adv.surface().size()},
            {"volume_exact", sphere.volume()},
            {"volume_initial", v0.volume},
            {"volume_loss_t1_5", 1.0 - v15.volume / v0.volume},
            {"volume_loss_t3", 1.0 - v3.volume / v0.volume},
            {"volume_quadrature_indicator",
             {{"t0", v0.indicator() / v0.volume}, {"t1_5", v15.indicator() / v0.volume}, {"t3", v3.indicator() / v0.volume}}},
            {"shape_error_t3", std::max(to_sphere, to_field)},
            {"shape_error_t3_field_to_sphere", to_sphere},
            {"shape_error_t3_sphere_to_field", to_field},
            {"carried_samples_error_t3", carried_error(adv.surface(), sphere)},
            {"seconds", seconds_since(t_start)},
            {"seconds_measuring", measure_s},
            {"method", method_json(adv, o)},
            {"stats", stats_json<3>(adv.stats())}};
  if (eo.diagnostics) j.update(diagnostics);
  return j;
}

int bench_enright(int argc, char** argv) {
  Args args("pbls bench enright",
            "Enright's 3D deformation test: a sphere of radius 0.15 at (0.35, 0.35, 0.35) through Enright's "
            "field (T = 3); volume loss at t = 1.5 and 3, shape error at t = 3, beside OpenVDB's figures at "
            "100^3 (WENO5, TVD-RK3).");
  add_run_options(args, 0.01, 0.01);
  args.add_flag("--both", "run both surface modes, carry (the top-level figures) and regenerate (under "
                "\"regenerate\"), in one JSON");
  args.parse(argc, argv);
  const RunOptions o = read_run_options(args);
  EnrightOptions eo;
  eo.spacing = o.spacing;
  eo.dt = o.dt;
  eo.advection = o.advection;
  eo.threads = o.threads;
  const bool both = args.flag("both");
  if (both) eo.advection.surface = SurfaceMode::Carry;
  Json j = run_enright(eo);
  j["surface_modes"] =
      "regenerate is the thesis' scheme (sec. 4.1: copy the near-interface points, project them onto the zero set "
      "and march, at every rebuild); carry is a marker method the thesis mentions as an option: the surface "
      "samples are Lagrangian markers moved with the flow and resampled, and the field is rebuilt from them";
  if (both) {
    eo.advection.surface = SurfaceMode::Regenerate;
    const Json r = run_enright(eo);
    j["regenerate"] = {{"volume_loss_t1_5", r["volume_loss_t1_5"]}, {"volume_loss_t3", r["volume_loss_t3"]},
                       {"shape_error_t3", r["shape_error_t3"]}, {"points_t3", r["points_t3"]},
                       {"seconds", r["seconds"]}, {"stats", r["stats"]}};
  }
  j["openvdb_100cubed_weno5_tvdrk3"] = {{"volume_loss_t1_5", 0.23}, {"volume_loss_t3", 0.35}};
  print(args, j);
  return 0;
}

// The 3D Zalesak sphere (Enright et al. 2002, sec. 7.2, as in docs/reference-tests.md
// sec. 3): radius 15 at (50, 75, 50) in [0, 100]^3, a slot 5 wide (|x - 50|
// < 2.5) cut from the bottom of the sphere (y = 60) to a depth of 12.5 (y <
// 72.5) through its whole extent in z, rotated about the axis x = y = 50 (z
// direction) with period 628.
int bench_zalesak(int argc, char** argv) {
  Args args("pbls bench zalesak",
            "The 3D Zalesak sphere (radius 15, slot 5 wide) rotated once about x = y = 50 (period 628): volume "
            "loss and shape error after one revolution.");
  add_run_options(args, 1.0, 628.0 / 400.0);
  args.parse(argc, argv);
  const RunOptions o = read_run_options(args);
  tbb::global_control gc(tbb::global_control::max_allowed_parallelism, size_t(o.threads));
  const auto t_start = Clock::now();
  auto ball = std::make_shared<Sphere<3>>(Vec3d(50, 75, 50), 15.0);
  auto slot = std::make_shared<BoxShape<3>>(Vec3d(50, 61.25, 50), Vec3d(2.5, 11.25, 20));
  const Csg<3> shape(CsgOp::Difference, ball, slot);
  // Exact volume: the ball minus its part in the slot, by Simpson's rule in
  // x over the disk sections (radius rho in the y-z plane) cut below y =
  // 72.5, a chord 2.5 below their centre: segment area rho^2 acos(d / rho) -
  // d sqrt(rho^2 - d^2) for d = 2.5.
  double cut = 0.0;
  {
    const int n = 20000;
    const double a = 47.5, b = 52.5, d = 2.5;
    for (int k = 0; k <= n; ++k) {
      const double x = a + (b - a) * k / n;
      const double rho2 = 225.0 - (x - 50) * (x - 50), rho = std::sqrt(rho2);
      const double seg = rho2 * std::acos(d / rho) - d * std::sqrt(rho2 - d * d);
      cut += seg * (k == 0 || k == n ? 1 : (k % 2 ? 4 : 2));
    }
    cut *= (b - a) / n / 3.0;
  }
  const double exact = ball->volume() - cut;
  SampleParams<3> sp;
  sp.spacing = o.spacing;
  sp.band = 6.0f * o.spacing;
  LevelSetParams lp;
  lp.radius = 2.0f * o.spacing;
  const LevelSet<3> ls0(sample_shape<3>(shape, sp), lp);
  VelocityFieldSpec fs;
  fs.name = "rotation";
  fs.period = 628.0;
  fs.center = {50, 50, 50};
  Advector<3> adv(ls0, make_velocity_field<3>(fs), o.advection);
  const VolumeEstimate v0 = measure_volume(ls0);
  // Largest |phi_initial| / |grad phi_initial| over a field's zero set.
  auto off_initial = [&](const LevelSet<3>& ls) {
    double e = 0.0;
    const SurfaceSamples<3> P = project_near_interface(ls);
    for (size_t i = 0; i < P.size(); ++i) {
      const DolbowSample<3> s = ls0.dolbow<kValue | kGradient>(P.position(i));
      if (s.valid()) e = std::max(e, double(std::abs(s.value)) / double(s.gradient.norm()));
    }
    return e;
  };
  // The field rebuilt from P before any motion: the reconstruction rounds
  // the slot's edges once more than the initial fit did; that is the floor
  // of shape_error_vs_initial_field, and rigid motion must not add to it.
  const double rebuild_t0 = off_initial(adv.level_set());
  adv.advance_to(628.0, o.dt);
  const LevelSet<3> ls = adv.level_set();
  const VolumeEstimate v1 = measure_volume(ls);
  const auto [to_shape, to_field] = surface_distances<3>(ls, shape, o.spacing);
  // Against the initial field's own zero set (what rigid motion must keep).
  const double to_initial = off_initial(ls);
  Json j = {{"benchmark", "zalesak"},
            {"shape", "sphere r 15 at (50,75,50), slot 5 wide, from y = 60 to 72.5, through z; rotation period 628 "
                      "about x = y = 50"},
            {"points", ls0.size()},
            {"surface_samples", adv.surface().size()},
            {"volume_exact", exact},
            {"volume_initial", v0.volume},
            {"volume_initial_vs_exact", v0.volume / exact - 1.0},
            {"volume_loss", 1.0 - v1.volume / v0.volume},
            {"volume_loss_vs_exact", 1.0 - v1.volume / exact},
            {"shape_error", std::max(to_shape, to_field)},
            {"shape_error_vs_initial_field", to_initial},
            {"shape_error_t0_rebuild_vs_initial_field", rebuild_t0},
            {"carried_samples_error", carried_error(adv.surface(), shape)},
            {"seconds", seconds_since(t_start)},
            {"method", method_json(adv, o)},
            {"stats", stats_json<3>(adv.stats())}};
  print(args, j);
  return 0;
}

int bench_vortex(int argc, char** argv) {
  Args args("pbls bench vortex",
            "The 2D single vortex: a circle of radius 0.15 at (0.5, 0.75) stretched until t = 4 and back (T = "
            "8); area loss at t = 4 and 8, shape error at t = 8.");
  add_run_options(args, 0.005, 0.01);
  args.parse(argc, argv);
  const RunOptions o = read_run_options(args);
  tbb::global_control gc(tbb::global_control::max_allowed_parallelism, size_t(o.threads));
  const auto t_start = Clock::now();
  const Sphere<2> disk(VecD<2>(0.5, 0.75), 0.15);
  SampleParams<2> sp;
  sp.spacing = o.spacing;
  sp.band = 6.0f * o.spacing;
  LevelSetParams lp;
  lp.radius = 2.0f * o.spacing;
  const LevelSet<2> ls0(sample_shape<2>(disk, sp), lp);
  VelocityFieldSpec fs;
  fs.name = "vortex";
  fs.period = 8.0;
  Advector<2> adv(ls0, make_velocity_field<2>(fs), o.advection);
  const VolumeEstimate a0 = measure_volume(ls0);
  adv.advance_to(4.0, o.dt);
  const LevelSet<2> ls4 = adv.level_set();
  const VolumeEstimate a4 = measure_volume(ls4);
  const size_t samples4 = adv.surface().size();
  // The filament at t = 4 is thinner than R in places: the same field at a
  // finer quadrature, and the field rebuilt from the carried samples at
  // half the spacing (see bench enright).
  VolumeParams fine_cell;
  fine_cell.cell = 0.0625f * ls4.radius();
  fine_cell.coarse = false;
  const double a4_fine_cell = measure_volume(ls4, fine_cell).volume;
  const LevelSet<2> ls4_half = level_set_from_surface(adv.surface(), 0.5f * o.spacing);
  fine_cell.cell = 0.0625f * ls4_half.radius();
  const double a4_half = measure_volume(ls4_half, fine_cell).volume;
  adv.advance_to(8.0, o.dt);
  const LevelSet<2> ls8 = adv.level_set();
  const VolumeEstimate a8 = measure_volume(ls8);
  const auto [to_disk, to_field] = surface_distances<2>(ls8, disk, o.spacing);
  Json j = {{"benchmark", "vortex"},
            {"shape", "circle r 0.15 at (0.5, 0.75), single vortex, T = 8"},
            {"points", ls0.size()},
            {"points_t4", ls4.size()},
            {"surface_samples_t4", samples4},
            {"area_exact", disk.volume()},
            {"area_initial", a0.volume},
            {"area_loss_t4", 1.0 - a4.volume / a0.volume},
            {"area_loss_t4_quadrature_cell_R_over_16", 1.0 - a4_fine_cell / a0.volume},
            {"area_loss_t4_rebuilt_at_half_spacing", 1.0 - a4_half / a0.volume},
            {"area_loss_t8", 1.0 - a8.volume / a0.volume},
            {"area_quadrature_indicator_t4", a4.indicator() / a0.volume},
            {"shape_error_t8", std::max(to_disk, to_field)},
            {"carried_samples_error_t8", carried_error(adv.surface(), disk)},
            {"seconds", seconds_since(t_start)},
            {"method",
             {{"spacing", o.spacing},
              {"kernel_radius", adv.radius()},
              {"dt", o.dt},
              {"integrator", to_string(adv.params().integrator)},
              {"surface_mode", to_string(adv.params().surface)}}},
            {"stats", stats_json<2>(adv.stats())}};
  print(args, j);
  return 0;
}

// Marching time on filled clouds (every point of a box, a sphere inside)
// growing by 10x, so that most points are reached through the heap.
int bench_march(int argc, char** argv) {
  Args args("pbls bench march",
            "Signed-distance marching time on filled clouds (every point of the unit cube, a sphere of radius "
            "0.3 inside) of N, 10N and 100N points, and the exponent of the time against the size.");
  args.add_option("--points", "N", "points of the smallest cloud").integer(1000, 10000000).default_value(20000);
  args.add_option("--threads", "N", "threads").integer(1, 1024).default_text("all cores");
  args.add_flag("--json", "indent the JSON by two spaces (else by one)");
  args.parse(argc, argv);
  const long long n0 = args.integer("points");
  const int threads = int(args.get_int("threads").value_or(tbb::this_task_arena::max_concurrency()));
  tbb::global_control gc(tbb::global_control::max_allowed_parallelism, size_t(threads));
  const Sphere<3> sphere(Vec3d(0.5, 0.5, 0.5), 0.3);
  Json sizes = Json::array();
  std::vector<double> ns, ts;
  for (int k = 0; k < 3; ++k) {
    const double n = double(n0) * std::pow(10.0, k);
    SampleParams<3> sp;
    sp.spacing = float(1.0 / std::cbrt(n));
    sp.fill = SampleFill::Volume;
    sp.domain.lo = Vec3f::Zero();
    sp.domain.hi = Vec3f::Ones();
    LevelSetParams lp;
    lp.radius = 2.0f * sp.spacing;
    const LevelSet<3> ls(sample_shape<3>(sphere, sp), lp);
    const SurfaceSamples<3> P = project_near_interface(ls);
    // Median of three.
    std::vector<double> t;
    MarchReport rep;
    for (int r = 0; r < 3; ++r) {
      const auto t0 = Clock::now();
      rep = march_distances(ls.points(), ls.grid(), ls.radius(), P).report;
      t.push_back(seconds_since(t0));
    }
    std::sort(t.begin(), t.end());
    ns.push_back(double(ls.size()));
    ts.push_back(t[1]);
    sizes.push_back({{"points", ls.size()},
                     {"surface_samples", P.size()},
                     {"seconds", t[1]},
                     {"seconds_per_n_log2_n", t[1] / (double(ls.size()) * std::log2(double(ls.size())))},
                     {"seeded", rep.seeded},
                     {"heap_pushes", rep.heap_pushes},
                     {"corrected_by_exact_search", rep.corrected},
                     {"unconnected", rep.unconnected}});
  }
  const double exponent = std::log(ts[2] / ts[0]) / std::log(ns[2] / ns[0]);
  const double nlogn = std::log((ns[2] * std::log(ns[2])) / (ns[0] * std::log(ns[0]))) / std::log(ns[2] / ns[0]);
  Json j = {{"benchmark", "march"},
            {"cloud", "every point of the unit cube on a jittered lattice, sphere r 0.3 inside; R = 2h"},
            {"sizes", sizes},
            {"fitted_exponent", exponent},
            {"n_log_n_exponent_over_this_range", nlogn},
            {"threads", threads}};
  print(args, j);
  return 0;
}

}  // namespace pbls::app
