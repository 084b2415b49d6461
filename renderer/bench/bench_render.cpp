// pbls bench render: primary-ray throughput of the level-set user geometry
// against fair baselines on the same surface, a torus (R = 1, r = 0.4),
// one ray per pixel through its centre, closest hit with the normal, in two
// scenes: the whole torus seen at an angle (about a third of the rays hit)
// and a close-up of its tube (almost every ray hits). Contenders, traced on
// the very same rays in one run, interleaved:
//  - the level set sampled from the exact torus at spacing H;
//  - the level set converted from a generated 256 x 128 torus mesh at the
//    same coarse spacing (the path users take: pbls::convert_mesh);
//  - Embree's triangles, at the tessellation whose chordal error matches
//    the level set's measured surface error, and at a production
//    tessellation of 256 x 128;
//  - OpenVDB's LevelSetRayIntersector at voxel size H, in its default mode
//    and with secant iterations, and at the voxel size that gives it our
//    surface error (docs/tracing.md sec. 8).
// Every contender is checked against the exact torus (sphere tracing its
// sdf in double).
#include "render/cli/args.h"
#include "pbls/base/timing.h"
#include "render/bench/benchmarks.h"
#include "bench_memory.h"
#include "bench_rays.h"

#include "pbls/core/sampling.h"
#include "pbls/mesh/convert.h"
#include "pbls/mesh/generate.h"
#include "pbls/core/shapes.h"
#include "render/tracing/camera.h"
#include "render/tracing/scene.h"

#include <nlohmann/json.hpp>
#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <functional>
#include <iostream>
#include <string>

namespace pbls::app {

namespace {

using render::Vec3f;
using Json = nlohmann::json;

// Set by --compact-positions: render_level_set (bench_memory.h) then stores
// the positions in 16 bits.
bool g_positions_16bit = false;

struct Frame {
  std::vector<float> depth;  // kInf where the ray misses
  std::vector<Vec3f> point;
  std::vector<Vec3f> normal;
  render::MarchCounters march;
};

// One ray per pixel through its centre; returns seconds.
// Camera rays, so coherent queries (Scene::intersect) unless `incoherent`.
double trace(const render::Scene& scene, const render::Camera& cam, int threads, Frame& out,
             bool incoherent = false) {
  const int w = cam.width(), h = cam.height();
  out.depth.assign(size_t(w) * size_t(h), render::kInf);
  out.normal.assign(size_t(w) * size_t(h), Vec3f::Zero());
  out.point.assign(size_t(w) * size_t(h), Vec3f::Zero());
  tbb::enumerable_thread_specific<render::MarchCounters> counters;
  tbb::task_arena arena(threads);
  const auto t0 = Clock::now();
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<int>(0, h, 4), [&](const tbb::blocked_range<int>& rows) {
      render::MarchCounters& c = counters.local();
      for (int y = rows.begin(); y != rows.end(); ++y) {
        for (int x = 0; x < w; ++x) {
          const render::Ray ray = cam.generate_ray(render::Vec2f(float(x) + 0.5f, float(y) + 0.5f), render::Vec2f::Zero());
          render::SurfaceHit hit;
          if (scene.intersect(ray, &hit, &c, !incoherent)) {
            out.depth[size_t(y) * size_t(w) + size_t(x)] = hit.t;
            out.normal[size_t(y) * size_t(w) + size_t(x)] = hit.ns;
            out.point[size_t(y) * size_t(w) + size_t(x)] = hit.p;
          }
        }
      }
    });
  });
  const double s = seconds_since(t0);
  out.march = render::MarchCounters{};
  for (const auto& c : counters) out.march += c;
  return s;
}

// The same rays through OpenVDB's LevelSetRayIntersector
// (openvdb_reference.h), as a frame.
double trace_vdb(const VdbLevelSet& grid, const std::vector<BenchRay>& rays, int threads, Frame& out,
                 int secant_iterations = 0) {
  BenchHits hits;
  const double s = grid.trace(rays, threads, hits, secant_iterations);
  out.depth = hits.t;
  out.point.resize(rays.size());
  out.normal.resize(rays.size());
  for (size_t i = 0; i < rays.size(); ++i) {
    out.point[i] = Vec3f(hits.point[i][0], hits.point[i][1], hits.point[i][2]);
    out.normal[i] = Vec3f(hits.normal[i][0], hits.normal[i][1], hits.normal[i][2]);
  }
  return s;
}

// Exact first hit with the analytic torus: sphere tracing its exact sdf in
// double converges to the surface from outside.
double exact_hit(const Shape<3>& shape, const render::Ray& ray) {
  const Vec3d o = ray.o.cast<double>(), d = ray.d.cast<double>().normalized();
  double t = 0.0;
  for (int i = 0; i < 100000 && t < 100.0; ++i) {
    const double s = shape.sdf(Vec3d(o + t * d));
    if (s < 1e-9) return t;
    t += s;
  }
  return render::kInf;
}

struct Comparison {
  double iou = 0.0, max_depth = 0.0, rms_depth = 0.0, p99_depth = 0.0, max_normal_deg = 0.0;
};

// Pixels covered by a and b (IoU) and depth differences where both hit.
Comparison compare(const Frame& a, const Frame& b) {
  size_t inter = 0, uni = 0;
  std::vector<double> dd;
  double sq = 0.0, max_angle = 0.0;
  for (size_t i = 0; i < a.depth.size(); ++i) {
    const bool ha = a.depth[i] < render::kInf, hb = b.depth[i] < render::kInf;
    if (ha || hb) ++uni;
    if (ha && hb) {
      ++inter;
      const double e = std::abs(double(a.depth[i]) - double(b.depth[i]));
      dd.push_back(e);
      sq += e * e;
      if (!a.normal.empty() && !b.normal.empty() && !a.normal[i].isZero() && !b.normal[i].isZero()) {
        const double c = std::clamp(double(a.normal[i].dot(b.normal[i])), -1.0, 1.0);
        max_angle = std::max(max_angle, std::acos(c) * 180.0 / M_PI);
      }
    }
  }
  Comparison c;
  c.iou = uni ? double(inter) / double(uni) : 1.0;
  if (!dd.empty()) {
    std::sort(dd.begin(), dd.end());
    c.max_depth = dd.back();
    c.p99_depth = dd[size_t(0.99 * double(dd.size() - 1))];
    c.rms_depth = std::sqrt(sq / double(dd.size()));
  }
  c.max_normal_deg = max_angle;
  return c;
}

// Distance of the hit points from the exact surface: the geometric error
// of a representation, without the 1/cos amplification of depth errors.
std::pair<double, double> surface_error(const Shape<3>& shape, const Frame& f) {
  double mx = 0.0, sq = 0.0;
  size_t n = 0;
  for (size_t i = 0; i < f.depth.size(); ++i) {
    if (!(f.depth[i] < render::kInf)) continue;
    const double e = std::abs(shape.sdf(Vec3d(f.point[i].cast<double>())));
    mx = std::max(mx, e);
    sq += e * e;
    ++n;
  }
  return {mx, n ? std::sqrt(sq / double(n)) : 0.0};
}

// Chordal error of the nu x nu/2 parametric torus triangulation:
// (R + r)(1 - cos(pi/nu)) around the axis plus r (1 - cos(pi/nv)) around
// the tube, an upper bound of its distance from the exact torus.
double torus_chordal(double major, double minor, int nu, int nv) {
  return (major + minor) * (1.0 - std::cos(M_PI / nu)) + minor * (1.0 - std::cos(M_PI / nv));
}

// One way of tracing the benchmark's rays.
struct Contender {
  std::string name;
  std::function<double(int threads, Frame&)> run;  // returns seconds
  Frame frame;
  std::vector<double> t1, tn;
};

double median_of(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

size_t hit_count(const Frame& f) {
  size_t n = 0;
  for (float d : f.depth) n += d < render::kInf;
  return n;
}

Frame exact_frame(const Shape<3>& shape, const render::Camera& cam) {
  Frame f;
  const int w = cam.width(), h = cam.height();
  f.depth.assign(size_t(w) * size_t(h), render::kInf);
  tbb::parallel_for(0, h, [&](int y) {
    for (int x = 0; x < w; ++x)
      f.depth[size_t(y) * size_t(w) + size_t(x)] = float(
          exact_hit(shape, cam.generate_ray(render::Vec2f(float(x) + 0.5f, float(y) + 0.5f), render::Vec2f::Zero())));
  });
  return f;
}

nlohmann::json accuracy_json(const Shape<3>& shape, const Frame& f, const Frame& exact) {
  const Comparison c = compare(f, exact);
  const auto [smax, srms] = surface_error(shape, f);
  return {{"iou_vs_exact", c.iou},           {"max_depth_error_vs_exact", c.max_depth},
          {"rms_depth_error_vs_exact", c.rms_depth}, {"surface_error_max", smax},
          {"surface_error_rms", srms}};
}

}  // namespace

int bench_render(int argc, char** argv) {
  Args args("pbls bench render",
            "Primary rays (one per pixel, closest hit with the normal) on a torus (R = 1, r = 0.4), seen whole and "
            "in a close-up: the level-set user geometry (sampled from the exact torus, and converted from a "
            "mesh) against Embree's triangles at equal surface error and at a production tessellation, and "
            "OpenVDB's level-set ray intersector (default, with secant iterations, and at equal surface error); "
            "rays per second per ray and per hit, on one thread and on all; silhouettes, depth and surface "
            "errors against the exact torus.");
  args.add_option("--spacing", "H", "point spacing of the level set (kernel radius R = 2H, band +-3R)")
      .number(1e-3, 0.2)
      .default_value(0.04);
  args.add_option("--vdb-voxel", "H", "voxel size of OpenVDB's grid").number(1e-4, 1.0).default_text("the spacing H");
  args.add_option("--vdb-secant", "N", "secant iterations of OpenVDB's refined intersector")
      .integer(1, VdbLevelSet::kMaxSecantIterations)
      .default_value(3);
  args.add_option("--resolution", "WxH", "image size, one ray per pixel").resolution(16384).default_value("640x480");
  args.add_option("--threads", "N", "threads of the all-threads runs").integer(1, 1024).default_text("all cores");
  args.add_option("--reps", "N", "interleaved repetitions; medians are reported").integer(1, 100).default_value(5);
  args.add_option("--brick-cells", "N", "brick edge, in cells of the level set's grid").integer(1, 4).default_value(1);
  args.add_option("--min-step", "F", "smallest sphere-tracing step, in kernel radii")
      .number(1e-4, 1.0)
      .default_value(0.05);
  args.add_option("--segments", "N",
                  "equal-error triangulation: segments around the torus's axis (half as many around its tube)")
      .integer(16, 1 << 14)
      .default_text("the fewest whose chordal error is at most the level set's measured surface error");
  args.add_flag("--packed-gather", "level sets gather from a packed copy of their points (64 more bytes per point)");
  args.add_flag("--compact-positions", "level sets store their positions as 16-bit offsets within their grid cell "
                "(6 bytes per point less; off in the renderer, LevelSet::release_refit_data)");
  args.add_flag("--compare-grid-gather",
                "also trace the level set gathering from the grid's rows instead of the per-thread brick cache "
                "(contender level_set_grid_gather)");
  args.add_flag("--compare-core-faces",
                "also trace the level set with brick-face samples and hit normals from the core's grid query "
                "instead of the brick's block (contender level_set_core_faces: block_faces = never, the marcher "
                "before camera rays took them from the block)");
  args.add_flag("--compare-incoherent",
                "also trace the level set's rays as incoherent queries, as a path tracer's bounces are (contender "
                "level_set_incoherent: block_after applies, level_set_geometry.h)");
  args.add_flag("--json", "print the whole result as JSON (else a summary)");
  args.parse(argc, argv);
  g_positions_16bit = args.flag("compact-positions");
  const double h = args.number("spacing");
  const double vdb_voxel = args.get_double("vdb-voxel").value_or(h);
  const int secant = int(args.integer("vdb-secant"));
  const int max_threads = int(args.get_int("threads").value_or(tbb::this_task_arena::max_concurrency()));
  const int reps = int(args.integer("reps"));
  const int brick_cells = int(args.integer("brick-cells"));
  const double min_step_factor = args.number("min-step");
  const Resolution res = args.resolution("resolution");
  const int width = res.width, height = res.height;
  const double rays = double(width) * double(height);

  // The surface: the torus of the core benchmark, in the xy plane.
  const double major = 1.0, minor = 0.4;
  const Torus torus(Vec3d::Zero(), major, minor);
  const float R = float(2.0 * h);
  SampleParams<3> sp;
  sp.spacing = float(h);
  sp.band = 3.0f * R;
  auto t0 = Clock::now();
  LevelSetParams lp;
  lp.radius = R;
  auto ls = render_level_set(LevelSet<3>(sample_shape<3>(torus, sp), lp), g_positions_16bit);
  const double fit_s = seconds_since(t0);
  render::LevelSetGeometryParams gp;
  gp.brick_cells = brick_cells;
  gp.min_step = float(min_step_factor) * R;
  gp.packed_gather = args.flag("packed-gather");
  auto geom = std::make_shared<const render::LevelSetGeometry>(ls, gp);

  // The production tessellation and, converted at the same coarse spacing
  // with uniform sizing (levels = 0, so the spacing really is the same), the
  // mesh-converted level set.
  const int prod_u = 256, prod_v = 128;
  MeshShading prod_normals;
  const TriangleMesh prod_mesh = make_torus_mesh(Vec3d::Zero(), major, minor, prod_u, prod_v, &prod_normals);
  MeshConvertParams mcp;
  mcp.spacing = h;
  mcp.sizing.levels = 0;
  t0 = Clock::now();
  MeshConversion conv = convert_mesh(prod_mesh, mcp);
  auto conv_ls = render_level_set(LevelSet<3>(std::move(conv.cloud), conv.level_set_params), g_positions_16bit);
  const double conv_s = seconds_since(t0);
  render::LevelSetGeometryParams cgp = gp;
  cgp.min_step = float(min_step_factor) * conv_ls->radius();
  auto conv_geom = std::make_shared<const render::LevelSetGeometry>(conv_ls, cgp);

  // The same level set and bricks, gathering from the grid's rows (the
  // marcher before the brick cache), for a before/after in one run.
  const bool compare_grid = args.flag("compare-grid-gather");
  render::LevelSetGeometryParams ggp = gp;
  ggp.brick_cache = false;
  std::shared_ptr<const render::LevelSetGeometry> grid_geom;
  if (compare_grid) grid_geom = std::make_shared<const render::LevelSetGeometry>(ls, ggp);
  render::Scene grid_scene(max_threads);
  if (grid_geom) {
    grid_scene.add_level_set(grid_geom, render::Transform{}, 0);
    grid_scene.commit();
  }
  // The same with faces and normals from the core (block_faces = never).
  const bool compare_core_faces = args.flag("compare-core-faces");
  render::LevelSetGeometryParams fgp = gp;
  fgp.block_faces = render::LevelSetGeometryParams::BlockFaces::never;
  render::Scene core_faces_scene(max_threads);
  if (compare_core_faces) {
    core_faces_scene.add_level_set(std::make_shared<const render::LevelSetGeometry>(ls, fgp), render::Transform{}, 0);
    core_faces_scene.commit();
  }
  const bool compare_incoherent = args.flag("compare-incoherent");
  render::Scene ls_scene(max_threads), conv_scene(max_threads), prod_scene(max_threads);
  ls_scene.add_level_set(geom, render::Transform{}, 0);
  ls_scene.commit();
  conv_scene.add_level_set(conv_geom, render::Transform{}, 0);
  conv_scene.commit();
  prod_scene.add_mesh(prod_mesh, render::Transform{}, 0, -1, false, &prod_normals);
  prod_scene.commit();

  struct View {
    const char* name;
    render::CameraParams cp;
  };
  std::vector<View> views(2);
  views[0].name = "whole";
  views[0].cp.eye = Vec3f(0.0f, -3.4f, 2.3f);
  views[0].cp.target = Vec3f(0.0f, 0.0f, -0.15f);
  views[0].cp.up = Vec3f(0, 0, 1);
  views[0].cp.fov_degrees = 40.0f;
  // Close to the tube's outer side, looking along it: nearly every ray hits
  // the near tube wall at grazing to frontal angles.
  views[1].name = "close_up";
  views[1].cp.eye = Vec3f(0.0f, -2.2f, 0.35f);
  views[1].cp.target = Vec3f(0.0f, -1.2f, 0.0f);
  views[1].cp.up = Vec3f(0, 0, 1);
  views[1].cp.fov_degrees = 30.0f;
  const render::Camera cam0(views[0].cp, width, height);
  const Frame exact0 = exact_frame(torus, cam0);

  // The level set's surface error on the whole view (untimed), which sets
  // the equal-error tessellation.
  Frame probe;
  trace(ls_scene, cam0, max_threads, probe);
  const double ls_err = surface_error(torus, probe).first;
  int segments = 16;
  if (const auto s = args.get_int("segments")) {
    segments = int(*s);
  } else {
    while (segments < (1 << 14) && torus_chordal(major, minor, segments, segments / 2) > ls_err) segments += 2;
  }
  MeshShading eq_normals;
  const TriangleMesh eq_mesh = make_torus_mesh(Vec3d::Zero(), major, minor, segments, segments / 2, &eq_normals);
  const double chordal = torus_chordal(major, minor, segments, segments / 2);
  render::Scene eq_scene(max_threads);
  eq_scene.add_mesh(eq_mesh, render::Transform{}, 0, -1, false, &eq_normals);
  eq_scene.commit();

  // OpenVDB's default narrow band: 3 voxels each side.
  const Box<3> tb = torus.bounds();
  auto make_grid = [&](double voxel) {
    return VdbLevelSet::from_sdf([&](double x, double y, double z) { return torus.sdf(Vec3d(x, y, z)); },
                                 {tb.lo.x(), tb.lo.y(), tb.lo.z()}, {tb.hi.x(), tb.hi.y(), tb.hi.z()}, voxel, 3);
  };
  const VdbLevelSet grid = make_grid(vdb_voxel);
  // The voxel size for our surface error: the trilinear grid's error falls
  // as the voxel size squared, so from the refined intersector's error at
  // vdb_voxel (measured on the whole view, untimed) one step of that model
  // gives the voxel; its measured error is reported beside it. Clamped to
  // vdb_voxel / 16 (4096 times the voxels) to bound the memory.
  const std::vector<BenchRay> rays0 = camera_rays(cam0);
  Frame vprobe;
  trace_vdb(grid, rays0, max_threads, vprobe, secant);
  const double vdb_err = surface_error(torus, vprobe).first;
  const double eq_voxel = std::clamp(vdb_voxel * std::sqrt(ls_err / vdb_err), vdb_voxel / 16.0, vdb_voxel);
  const VdbLevelSet eq_grid = make_grid(eq_voxel);

  nlohmann::json scenes = nlohmann::json::object();
  std::string summary;
  for (const View& v : views) {
    const render::Camera cam(v.cp, width, height);
    const std::vector<BenchRay> rays_px = camera_rays(cam);
    const Frame exact = &v == &views[0] ? exact0 : exact_frame(torus, cam);
    std::vector<Contender> cs;
    auto add_scene = [&](const char* name, const render::Scene& sc) {
      cs.push_back({name, [&sc, &cam](int th, Frame& f) { return trace(sc, cam, th, f); }, {}, {}, {}});
    };
    auto add_vdb = [&](const char* name, const VdbLevelSet& g, int it) {
      cs.push_back(
          {name, [&g, &rays_px, it](int th, Frame& f) { return trace_vdb(g, rays_px, th, f, it); }, {}, {}, {}});
    };
    add_scene("level_set", ls_scene);
    add_scene("mesh_converted_level_set", conv_scene);
    add_scene("triangles_equal_error", eq_scene);
    add_scene("triangles_production", prod_scene);
    add_vdb("openvdb_default", grid, 0);
    add_vdb("openvdb_secant", grid, secant);
    add_vdb("openvdb_equal_error", eq_grid, secant);
    if (compare_grid) add_scene("level_set_grid_gather", grid_scene);
    if (compare_core_faces) add_scene("level_set_core_faces", core_faces_scene);
    if (compare_incoherent)
      cs.push_back({"level_set_incoherent", [&cam, &ls_scene](int th, Frame& f) { return trace(ls_scene, cam, th, f, true); },
                    {}, {}, {}});
    // Interleaved, so that a change in the machine's load hits all alike.
    for (int r = 0; r < reps; ++r)
      for (Contender& c : cs) {
        c.t1.push_back(c.run(1, c.frame));
        c.tn.push_back(c.run(max_threads, c.frame));
      }
    nlohmann::json js;
    const double ls_n = median_of(cs[0].tn);
    const double ls_1 = median_of(cs[0].t1);
    for (const Contender& c : cs) {
      const double tn = median_of(c.tn), t1 = median_of(c.t1);
      const size_t hits = hit_count(c.frame);
      nlohmann::json e = accuracy_json(torus, c.frame, exact);
      e["rays_per_second"] = rays / tn;
      e["rays_per_second_single_thread"] = rays / t1;
      e["hit_fraction"] = double(hits) / rays;
      e["hits_per_second"] = double(hits) / tn;
      e["hits_per_second_single_thread"] = double(hits) / t1;
      // Level set's speed over this contender's: > 1 means the level set is faster.
      e["level_set_speed_ratio"] = tn / ls_n;
      e["level_set_speed_ratio_single_thread"] = t1 / ls_1;
      js[c.name] = e;
    }
    const Comparison ls_vs_tri = compare(cs[0].frame, cs[2].frame);
    js["level_set_vs_equal_error_triangles"] = {{"silhouette_iou", ls_vs_tri.iou},
                                                {"max_depth_error", ls_vs_tri.max_depth},
                                                {"p99_depth_error", ls_vs_tri.p99_depth},
                                                {"rms_depth_error", ls_vs_tri.rms_depth},
                                                {"max_normal_error_degrees", ls_vs_tri.max_normal_deg}};
    const render::MarchCounters& m = cs[0].frame.march;
    const double hits = double(hit_count(cs[0].frame));
    js["level_set_work"] = {
        {"evaluations_per_ray", double(m.evaluations) / rays},
        {"evaluations_per_hit", hits > 0 ? double(m.evaluations) / hits : 0.0},
        {"refinements_per_hit", hits > 0 ? double(m.refinements) / hits : 0.0},
        {"points_gathered_per_run", m.gathers ? double(m.gathered) / double(m.gathers) : 0.0},
        {"runs_per_hit", hits > 0 ? double(m.gathers) / hits : 0.0},
        {"brick_blocks_built_per_run", m.gathers ? double(m.block_builds) / double(m.gathers) : 0.0},
        {"brick_blocks_built_per_ray", double(m.block_builds) / rays},
        {"core_samples_per_ray", double(m.core_samples) / rays},
        {"bricks_marched_per_ray", double(m.bricks) / rays}};
    scenes[v.name] = js;
    char line[512];
    std::snprintf(line, sizeof line, "%s (%.0f%% hit):", v.name, 100.0 * hits / rays);
    summary += line;
    for (const Contender& c : cs) {
      std::snprintf(line, sizeof line, " %s %.3g rays/s;", c.name.c_str(), rays / median_of(c.tn));
      summary += line;
    }
    summary += "\n";
  }

  nlohmann::json j = {
      {"benchmark", "render"},
      {"resolution", {width, height}},
      {"threads", max_threads},
      {"reps", reps},
      {"scenes", scenes},
      {"level_set",
       {{"points", ls->size()},
        {"spacing", h},
        {"kernel_radius", R},
        {"bricks", geom->num_bricks()},
        {"brick_cells", brick_cells},
        {"packed_gather", gp.packed_gather},
        {"brick_cache", gp.brick_cache},
        {"block_after", geom->params().block_after},
        {"brick_cache_blocks_per_thread", render::LevelSetGeometry::kBrickCacheSlots},
        {"brick_cache_bytes_all_threads", render::LevelSetGeometry::brick_cache_bytes()},
        {"marched_subcell_fraction", geom->marched_fraction()},
        {"min_step", geom->min_step()},
        {"tolerance", geom->tolerance()},
        {"fit_seconds", fit_s},
        {"brick_build_seconds", geom->build_seconds()},
        // Points, fits, grid, bricks, masks and Embree's BVH.
        {"bytes", ls_scene.stats().level_set_bytes},
        {"bytes_per_point_by_part", memory_per_sample(*ls, *geom, ls_scene.stats().level_set_bvh_bytes)},
        {"bytes_per_point", double(ls_scene.stats().level_set_bytes) / double(ls->size())},
        {"bytes_embree_bvh", ls_scene.stats().level_set_bvh_bytes},
        {"surface_error_max_whole_view", ls_err}}},
      {"mesh_converted_level_set",
       {{"mesh", "generated torus " + std::to_string(prod_u) + "x" + std::to_string(prod_v)},
        {"triangles", prod_mesh.num_faces()},
        {"coarse_spacing", h},
        {"sizing_levels", 0},
        {"points", conv_ls->size()},
        {"kernel_radius", conv_ls->radius()},
        {"bricks", conv_geom->num_bricks()},
        {"conversion_seconds", conv_s},
        {"bytes", conv_scene.stats().level_set_bytes},
        {"bytes_per_point", double(conv_scene.stats().level_set_bytes) / double(conv_ls->size())},
        {"bytes_per_point_by_part", memory_per_sample(*conv_ls, *conv_geom, conv_scene.stats().level_set_bvh_bytes)}}},
      {"triangles_equal_error",
       {{"segments", {segments, segments / 2}},
        {"triangles", eq_mesh.num_faces()},
        {"chordal_error", chordal},
        {"matched_to", "the level set's largest surface error on the whole view"},
        {"segments_chosen", args.get_int("segments") ? "by --segments" : "automatically"}}},
      {"triangles_production",
       {{"segments", {prod_u, prod_v}},
        {"triangles", prod_mesh.num_faces()},
        {"chordal_error", torus_chordal(major, minor, prod_u, prod_v)}}},
      {"openvdb",
       {{"voxel_size", vdb_voxel},
        {"active_voxels", grid.active_voxels()},
        {"bytes", grid.bytes()},
        {"secant_iterations", secant},
        {"secant_surface_error_max_whole_view", vdb_err},
        {"equal_error_voxel_size", eq_voxel},
        {"equal_error_voxel_rule",
         "voxel * sqrt(level set error / secant error at voxel), clamped to [voxel/16, voxel]"},
        {"equal_error_active_voxels", eq_grid.active_voxels()},
        {"equal_error_bytes", eq_grid.bytes()}}},
  };
  if (args.flag("json")) {
    std::cout << j.dump(2) << "\n";
  } else {
    std::printf("level set: %zu points, %zu bricks; equal-error triangles: %zu (%d x %d); "
                "OpenVDB equal-error voxel %.4g\n",
                ls->size(), geom->num_bricks(), eq_mesh.num_faces(), segments, segments / 2, eq_voxel);
    std::fputs(summary.c_str(), stdout);
  }
  return 0;
}

}  // namespace pbls::app
