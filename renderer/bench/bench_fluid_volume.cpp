// pbls bench fluid-volume: the volume enclosed by a fluid scene's free
// surface, frame by frame (issue 13 item 2, docs/fluids.md sec. 7).
//
// The scene runs through the real plumbing (render_sequence with
// --simulate-only: the solver, the per-frame surface build of
// pbls/evolution/fluid_surface.h, the point caches). Each frame's cache is
// read back and its level set measured:
//   - volume: measure_volume (pbls/evolution/volume.h), the region phi < 0
//     by a smoothed-Heaviside quadrature at cells of R / 4 = h / 2 (R the
//     level set's kernel radius, 2 h by default), what no point reaches
//     outside (unsupported_outside: the particles sample all of the water);
//   - components: count_components (topology.h) at cells of R / 2 = h;
//   - the particles' own volume, h^3 sum_i rho0 / rho_i (each particle has
//     the mass rho0 h^3 of its lattice cell): the fluid's compression,
//     reported apart from the surface's offset from the particles.
//   - the particles outside their own surface (phi > 0 at the particle).
//   - the packing at the floor (the domain face gravity points at, if a
//     wall): particles within 2 h of it over the two lattice layers that
//     fill that slab, and those pinned on it by the solver's clamp.
// --rebuild measures instead the level set rebuilt from each cache's
// particles by the builder as it is now (its defaults but the scene's
// spacing: the shipped scenes set no "surface" key) with --ball-radius
// and --kernel-radius:
// one simulation (--dir) then serves to compare surface designs, since
// the particles do not depend on the surface.
// Each frame also reports the builder's volume correction
// (fluid_surface.h): the volume before the offset (its ratio to frame 0's,
// "uncorrected_volume_ratio") and the offset in h, from rebuilding the
// frame's surface; --no-volume-correction rebuilds without it and
// --measure-only measures existing caches without simulating.
// The particle count times h^3 is constant by construction (no inflow, no
// particle leaving) and proves nothing about the surface; it is printed
// only to show what the level set is compared with.
//
// Before the scenes, the measure itself on an analytic sphere at two cells.
#include "render/bench/benchmarks.h"
#include "render/cli/args.h"
#include "render/tracing/sequence.h"

#include "pbls/base/error.h"
#include "pbls/base/timing.h"
#include "pbls/core/sampling.h"
#include "pbls/core/shapes.h"
#include "pbls/evolution/fluid_surface.h"
#include "pbls/evolution/topology.h"
#include "pbls/evolution/volume.h"

#include <nlohmann/json.hpp>
#include <tbb/global_control.h>
#include <tbb/task_arena.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>

namespace pbls::app {

namespace fs = std::filesystem;
using Json = nlohmann::json;
using namespace pbls::render;

namespace {

// The measure on a sphere of radius r (the splash's drop, 5 spacings):
// the quadrature alone on the exact sdf, and on a level set sampled with
// the fluid surface's kernel radius 2 h, at cells h / 2 (what the scenes
// use) and h / 4.
Json measure_check(double h) {
  const double r = 5.0 * h;
  const Sphere<3> s(Vec3d(0.0123 * h, -0.0311 * h, 0.0207 * h), r);  // off the lattice's symmetry
  SampleParams<3> sp;
  sp.spacing = float(h);
  sp.fill = SampleFill::Inside;
  LevelSetParams lp;
  lp.radius = float(2.0 * h);
  const LevelSet<3> ls(sample_shape<3>(s, sp), lp);
  Json cells = Json::array();
  double prev_exact = 0.0, prev_sampled = 0.0;
  for (const double c : {0.5 * h, 0.25 * h}) {
    VolumeParams vp;
    vp.cell = float(c);
    vp.coarse = false;
    const double e_exact = measure_volume<3>(s, vp).volume / s.volume() - 1.0;
    const double e_sampled = measure_volume(ls, vp).volume / s.volume() - 1.0;
    Json j = {{"cell", c}, {"cell_in_h", c / h}, {"exact_sdf_rel_error", e_exact}, {"sampled_rel_error", e_sampled}};
    if (prev_exact != 0.0) {
      j["exact_sdf_order"] = std::log2(std::abs(prev_exact) / std::abs(e_exact));
      j["sampled_order"] = std::log2(std::abs(prev_sampled) / std::abs(e_sampled));
    }
    prev_exact = e_exact;
    prev_sampled = e_sampled;
    cells.push_back(j);
  }
  return {{"shape", "sphere"}, {"radius", r}, {"spacing", h}, {"kernel_radius", 2.0 * h}, {"cells", cells}};
}

// The floor of a fluid scene's domain: the face gravity points at (its
// largest component), when that face is a wall. Lets the bench count the
// particles packed against it (docs/fluids.md sec. 7.2, the settled pool).
struct Floor {
  bool on = false;
  int axis = 1;
  double plane = 0.0, area = 0.0, sign = -1.0;  // sign: -1 floor at the domain's min
};

// /sequence/fluid/spacing, density (default 1000) and floor of a scene file.
void fluid_keys(const fs::path& scene, double& h, double& rho0, Floor& floor) {
  std::ifstream f(scene);
  if (!f) throw Error("bench fluid-volume: cannot open " + scene.string());
  const Json j = Json::parse(f, nullptr, /*allow_exceptions=*/false, /*ignore_comments=*/true);
  if (j.is_discarded() || !j.contains("sequence") || !j["sequence"].contains("fluid"))
    throw Error("bench fluid-volume: " + scene.string() + " has no /sequence/fluid");
  const Json& fl = j["sequence"]["fluid"];
  h = fl.at("spacing").get<double>();
  rho0 = fl.value("density", 1000.0);
  floor = Floor{};
  if (fl.contains("gravity") && fl.contains("domain") && fl["domain"].contains("min") && fl["domain"].contains("max")) {
    const std::vector<double> g = fl["gravity"].get<std::vector<double>>(),
                              lo = fl["domain"]["min"].get<std::vector<double>>(),
                              hi = fl["domain"]["max"].get<std::vector<double>>();
    if (g.size() == 3 && lo.size() == 3 && hi.size() == 3) {
      int a = 0;
      for (int k = 1; k < 3; ++k)
        if (std::abs(g[size_t(k)]) > std::abs(g[size_t(a)])) a = k;
      const char* names = "xyz";
      const std::string face = std::string(g[size_t(a)] < 0.0 ? "-" : "+") + names[a];
      bool open = false;
      for (const Json& o : fl["domain"].value("open", Json::array())) open = open || (o.is_string() && o.get<std::string>() == face);
      if (g[size_t(a)] != 0.0 && !open) {
        floor.on = true;
        floor.axis = a;
        floor.sign = g[size_t(a)] < 0.0 ? -1.0 : 1.0;
        floor.plane = floor.sign < 0.0 ? lo[size_t(a)] : hi[size_t(a)];
        floor.area = (hi[size_t((a + 1) % 3)] - lo[size_t((a + 1) % 3)]) * (hi[size_t((a + 2) % 3)] - lo[size_t((a + 2) % 3)]);
      }
    }
  }
}

// How each frame's level set is obtained: the cache's own (what was
// rendered), or rebuilt from the cache's particles with the builder as it
// is now and a chosen ball radius (to compare surface designs on one
// simulation: the particles do not depend on the surface).
struct Rebuild {
  bool on = false;
  double ball_radius = FluidSurfaceParams{}.ball_radius;
  double radius_factor = FluidSurfaceParams{}.radius_factor;
  bool volume_correction = FluidSurfaceParams{}.volume_correction;
  bool measure_only = false;  // --measure-only: no simulation, the caches in --dir as they are
};

Json run_scene(const fs::path& scene, const fs::path& out, const std::optional<std::string>& frames,
               const Rebuild& rebuild) {
  double h = 0.0, rho0 = 0.0;
  Floor floor;
  fluid_keys(scene, h, rho0, floor);
  SequenceOptions opt;
  opt.out = out;
  opt.simulate_only = true;
  opt.claim = false;
  opt.frames = frames;
  const auto t0 = Clock::now();
  SequenceReport rep;
  if (rebuild.measure_only) {
    // The caches already in `out`, frames 0, 1, ... while they exist (their
    // fingerprint unchecked: the particles are what is measured).
    rep.range.first = 0;
    rep.range.last = -1;
    while (fs::exists(frame_file(out, scene.stem().string(), rep.range.last + 1, "ply"))) ++rep.range.last;
    if (rep.range.last < 0) throw Error("bench fluid-volume: --measure-only: no frame 0 cache in " + out.string());
  } else {
    rep = render_sequence(scene.string(), opt);
  }
  const double sim_seconds = seconds_since(t0);
  const std::string name = scene.stem().string();
  Json list = Json::array();
  double v0 = 0.0, p0 = 0.0, worst = 0.0, worst_p = 0.0, worst_offset = 0.0;
  double u0 = 0.0, worst_u = 0.0, worst_c = 0.0;  // the uncorrected volume, the offset
  size_t clamped = 0;
  int worst_frame = -1;
  size_t bodies_min = SIZE_MAX, bodies_max = 0, merges = 0, splits = 0, last_bodies = 0;
  const auto t1 = Clock::now();
  for (int k = rep.range.first; k <= rep.range.last; ++k) {
    PointCache c = read_point_cache(frame_file(out, name, k, "ply").string());
    if (c.particles < 0) throw Error("bench fluid-volume: frame " + std::to_string(k) + "'s cache has no particles");
    const PointCloud<3> in = input_order_points(c.level_set);
    std::vector<Vec3d> x(size_t(c.particles));
    for (size_t i = 0; i < x.size(); ++i) x[i] = in.position(i).cast<double>();
    // The builder's own report of its volume correction (the volume before
    // the offset, the offset): from a rebuild, which with the cached
    // surface is the same builder on the same particles.
    FluidSurfaceParams fp;
    fp.spacing = h;
    if (rebuild.on) {
      fp.ball_radius = float(rebuild.ball_radius);
      fp.radius_factor = float(rebuild.radius_factor);
      fp.volume_correction = rebuild.volume_correction;
    }
    FluidSurface built = build_fluid_surface(x, {}, fp);
    const FluidVolumeCorrection vc = built.volume;
    if (rebuild.on) c.level_set = std::move(built.level_set);
    VolumeParams vp;
    vp.unsupported_outside = true;  // particles sample all of the water (volume.h)
    const VolumeEstimate ve = measure_volume(c.level_set, vp);
    const ComponentCount cc = count_components(c.level_set);
    // Particles outside their own surface (phi > 0 at the particle).
    size_t outside = 0;
    for (const Vec3d& p : x) outside += c.level_set.value(p.cast<float>()) > 0.0f;
    // Packing at the floor: the particles within 2 h of it against the
    // two lattice layers that fill that slab (2 area / h^2; meaningful once
    // the water covers the floor, as a settled pool does), and those pinned
    // on the floor plane by the solver's position clamp (1e-3 h from a
    // wall, fluid_solver_walls.cpp; counted within 2e-3 h).
    size_t near_floor = 0, pinned = 0;
    if (floor.on)
      for (const Vec3d& p : x) {
        const double d = floor.sign * (floor.plane - p[floor.axis]);  // height above the floor
        near_floor += d < 2.0 * h;
        pinned += d < 2e-3 * h;
      }
    double inv = 0.0;
    for (const double d : c.density) inv += rho0 / d;
    const double pv = h * h * h * inv, nv = double(c.particles) * h * h * h;
    // Uncorrected: the builder's volume before its offset, or the measured
    // one when the correction is off (the surface measured is then that).
    const double before = vc.applied ? vc.before : ve.volume;
    if (k == rep.range.first) v0 = ve.volume, p0 = pv, u0 = before;
    const double uratio = before / u0;
    worst_u = std::max(worst_u, std::abs(uratio - 1.0));
    worst_c = std::max(worst_c, std::abs(vc.offset) / h);
    clamped += vc.clamped;
    const double ratio = ve.volume / v0, pratio = pv / p0;
    if (std::abs(ratio - 1.0) > worst) worst = std::abs(ratio - 1.0), worst_frame = k;
    worst_p = std::max(worst_p, std::abs(pratio - 1.0));
    worst_offset = std::max(worst_offset, std::abs(ve.volume / pv - 1.0));
    // Bodies of more than 8 nodes (h^3 each): a speck of a node or two is
    // counted apart, so that a merge or split is one of real water.
    size_t bodies = 0, specks = 0;
    for (const size_t b : cc.bodies) (b > 8 ? bodies : specks) += 1;
    if (k > rep.range.first) {
      if (bodies < last_bodies) merges += last_bodies - bodies;
      if (bodies > last_bodies) splits += bodies - last_bodies;
    }
    last_bodies = bodies;
    bodies_min = std::min(bodies_min, bodies);
    bodies_max = std::max(bodies_max, bodies);
    list.push_back({{"frame", k},
                    {"time", c.time},
                    {"particles", c.particles},
                    {"particles_outside_surface", outside},
                    {"volume", ve.volume},
                    {"volume_ratio", ratio},
                    {"quadrature_indicator", ve.indicator() / ve.volume},
                    {"uncorrected_volume_ratio", uratio},
                    {"volume_offset_in_h", vc.offset / h},
                    {"volume_correction_clamped", vc.clamped},
                    {"particle_volume_ratio", pratio},
                    {"surface_over_particle_volume", ve.volume / pv},
                    {"surface_over_n_h3", ve.volume / nv},
                    {"bodies", bodies},
                    {"specks", specks},
                    {"cavities", cc.cavities.size()}});
    if (floor.on) {
      list.back()["particles_within_2h_of_floor_over_lattice"] = double(near_floor) / (2.0 * floor.area / (h * h));
      list.back()["particles_pinned_on_floor"] = pinned;
    }
  }
  return {{"scene", scene.string()},
          {"spacing", h},
          {"rebuilt", rebuild.on},
          {"ball_radius_in_h", rebuild.on ? Json(rebuild.ball_radius) : Json("as cached")},
          {"kernel_radius_in_h", rebuild.on ? Json(rebuild.radius_factor) : Json("as cached")},
          {"particles_first", list.front()["particles"]},
          {"particles_last", list.back()["particles"]},
          {"density", rho0},
          {"frames", list},
          {"simulate_seconds", sim_seconds},
          {"measure_seconds", seconds_since(t1)},
          {"solver_steps", rep.fluid_steps},
          {"max_abs_volume_dev", worst},
          {"max_abs_volume_dev_frame", worst_frame},
          {"max_abs_particle_volume_dev", worst_p},
          {"volume_correction", rebuild.on ? Json(rebuild.volume_correction) : Json("as cached")},
          {"max_abs_uncorrected_volume_dev", worst_u},
          {"max_abs_volume_offset_in_h", worst_c},
          {"frames_clamped", clamped},
          {"max_abs_surface_vs_particle_volume", worst_offset},
          {"bodies_min", bodies_min},
          {"bodies_max", bodies_max},
          {"merges", merges},
          {"splits", splits}};
}

}  // namespace

int bench_fluid_volume(int argc, char** argv) {
  Args args("pbls bench fluid-volume",
            "The volume enclosed by a fluid scene's free surface (phi < 0 of the level set each point cache holds), "
            "frame by frame against frame 0, with its connected components and, apart, the particles' own volume "
            "h^3 sum rho0 / rho (the fluid's compression). Runs the scenes with --simulate-only (several minutes "
            "for the two shipped ones); first checks the measure on a sampled sphere at two cells.");
  args.add_option("--scene", "FILE", "one fluid scene file").default_text("scenes/dam_break.json and scenes/splash.json");
  args.add_option("--frames", "A-B", "frames to simulate and measure (from frame 0)").default_text("every frame");
  args.add_option("--dir", "DIR", "where the point caches go (kept; a second run resumes from them)")
      .default_text("a temporary folder, removed");
  args.add_option("--threads", "N", "threads").integer(1, 1024).default_text("all cores");
  args.add_flag("--rebuild",
                "measure each frame's level set rebuilt from the cache's particles by the current builder (its "
                "defaults, the scene's spacing; with --dir: compare surface designs on one simulation) instead of "
                "the cached one");
  args.add_option("--ball-radius", "R", "with --rebuild: each particle's ball radius in h (0: none)")
      .number(0.0, 2.0)
      .default_text("the builder's default");
  args.add_option("--kernel-radius", "R", "with --rebuild: the level set's kernel radius in h")
      .number(1.0, 4.0)
      .default_text("the builder's default");
  args.add_flag("--no-volume-correction", "with --rebuild: leave out the builder's volume correction");
  args.add_flag("--measure-only",
                "with --rebuild and --dir: simulate nothing, measure the caches already in DIR/<scene name> (from "
                "frame 0 while they exist, whatever solver wrote them)");
  args.add_flag("--json", "print JSON (always JSON)");
  args.parse(argc, argv);
  tbb::global_control gc(tbb::global_control::max_allowed_parallelism,
                         size_t(args.get_int("threads").value_or(tbb::this_task_arena::max_concurrency())));
  Rebuild rebuild;
  rebuild.on = args.flag("rebuild");
  if (args.get("ball-radius")) rebuild.ball_radius = args.number("ball-radius");
  if (args.get("kernel-radius")) rebuild.radius_factor = args.number("kernel-radius");
  if (args.flag("no-volume-correction")) rebuild.volume_correction = false;
  rebuild.measure_only = args.flag("measure-only");
  if (rebuild.measure_only && (!rebuild.on || !args.get("dir")))
    throw Error("bench fluid-volume: --measure-only needs --rebuild and --dir (it measures existing caches)");
  const std::vector<std::string> scenes =
      args.get("scene") ? std::vector<std::string>{*args.get("scene")}
                        : std::vector<std::string>{"scenes/dam_break.json", "scenes/splash.json"};
  const bool keep = args.get("dir").has_value();
  const fs::path dir = keep ? fs::path(*args.get("dir"))
                            : fs::temp_directory_path() / ("pbls-bench-fluid-volume-" + std::to_string(getpid()));
  Json out = {{"benchmark", "fluid-volume"}, {"measure_check", measure_check(0.01)}};
  Json runs = Json::array();
  for (const std::string& s : scenes) {
    try {
      runs.push_back(run_scene(s, dir / fs::path(s).stem(), args.get("frames"), rebuild));
    } catch (const Error& e) {
      runs.push_back({{"scene", s}, {"failed", true}, {"error", e.what()}});
    }
  }
  out["scenes"] = runs;
  if (!keep) {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
  std::cout << out.dump(2) << std::endl;
  return 0;
}

}  // namespace pbls::app
