// pbls bench render: primary-ray throughput of the level-set user geometry
// against Embree's own triangles on the same surface, a torus (R = 1,
// r = 0.4) seen at an angle: one ray per pixel through its centre, closest
// hit with the normal. The mesh is a parametric triangulation whose chordal
// error is far below the level set's own error, and both are checked
// against the exact torus (sphere tracing its sdf in double). For context
// the same rays are traced, in the same run, through OpenVDB's level-set
// ray intersector on a narrow-band grid of the exact torus with voxels as
// large as the point spacing.
#include "render/cli/args.h"
#include "pbls/base/timing.h"
#include "render/bench/benchmarks.h"
#include "bench_rays.h"

#include "pbls/core/sampling.h"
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
#include <iostream>

namespace pbls::app {

namespace {

using render::Vec3f;

struct Frame {
  std::vector<float> depth;  // kInf where the ray misses
  std::vector<Vec3f> point;
  std::vector<Vec3f> normal;
  render::MarchCounters march;
};

// One ray per pixel through its centre; returns seconds.
double trace(const render::Scene& scene, const render::Camera& cam, int threads, Frame& out) {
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
          if (scene.intersect(ray, &hit, &c)) {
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
double trace_vdb(const VdbLevelSet& grid, const std::vector<BenchRay>& rays, int threads, Frame& out) {
  BenchHits hits;
  const double s = grid.trace(rays, threads, hits);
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

}  // namespace

int bench_render(int argc, char** argv) {
  Args args("pbls bench render",
            "Primary rays (one per pixel, closest hit with the normal) on a torus (R = 1, r = 0.4): the level-set "
            "user geometry against Embree's triangles of the same surface and OpenVDB's level-set ray "
            "intersector, on one thread and on all; rays per second, silhouettes, depth and surface errors "
            "against the exact torus.");
  args.add_option("--spacing", "H", "point spacing of the level set (kernel radius R = 2H, band +-3R)")
      .number(1e-3, 0.2)
      .default_value(0.04);
  args.add_option("--vdb-voxel", "H", "voxel size of OpenVDB's grid").number(1e-4, 1.0).default_text("the spacing H");
  args.add_option("--resolution", "WxH", "image size, one ray per pixel").resolution(16384).default_value("640x480");
  args.add_option("--threads", "N", "threads of the all-threads runs").integer(1, 1024).default_text("all cores");
  args.add_option("--reps", "N", "interleaved repetitions; medians are reported").integer(1, 100).default_value(5);
  args.add_option("--brick-cells", "N", "brick edge, in cells of the level set's grid").integer(1, 16).default_value(1);
  args.add_option("--min-step", "F", "smallest sphere-tracing step, in kernel radii")
      .number(1e-4, 1.0)
      .default_value(0.05);
  args.add_option("--segments", "N", "triangulation: segments around the torus's axis (half as many around its tube)")
      .integer(16, 1 << 14)
      .default_value(2048);
  args.add_flag("--json", "print the whole result as JSON (else a summary)");
  args.parse(argc, argv);
  // h = 0.04 (R = 0.08, 118k points) puts the level set's surface error at
  // about 4e-5 and the 2048 x 1024 triangulation's chordal error at 3.5e-6,
  // ten times below it (finer level sets need tens of millions of triangles).
  const double h = args.number("spacing");
  const double vdb_voxel = args.get_double("vdb-voxel").value_or(h);
  const int max_threads = int(args.get_int("threads").value_or(tbb::this_task_arena::max_concurrency()));
  const int reps = int(args.integer("reps"));
  const int brick_cells = int(args.integer("brick-cells"));
  const double min_step_factor = args.number("min-step");
  const int segments = int(args.integer("segments"));
  const Resolution res = args.resolution("resolution");
  const int width = res.width, height = res.height;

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
  auto ls = std::make_shared<const LevelSet<3>>(sample_shape<3>(torus, sp), lp);
  const double fit_s = seconds_since(t0);
  render::LevelSetGeometryParams gp;
  gp.brick_cells = brick_cells;
  gp.min_step = float(min_step_factor) * R;
  auto geom = std::make_shared<const render::LevelSetGeometry>(ls, gp);

  // Chordal error of the triangulation: (R + r)(1 - cos(pi/n)) around the
  // axis, r (1 - cos(pi/m)) around the tube; n = 2m keeps them comparable.
  const int n_major = segments, n_minor = segments / 2;
  MeshShading normals;
  const TriangleMesh mesh = make_torus_mesh(Vec3d::Zero(), major, minor, n_major, n_minor, &normals);
  const double chordal = (major + minor) * (1.0 - std::cos(M_PI / n_major)) + minor * (1.0 - std::cos(M_PI / n_minor));

  render::Scene ls_scene(max_threads), tri_scene(max_threads);
  ls_scene.add_level_set(geom, render::Transform{}, 0);
  ls_scene.commit();
  tri_scene.add_mesh(mesh, render::Transform{}, 0, -1, false, &normals);
  tri_scene.commit();

  render::CameraParams cp;
  cp.eye = Vec3f(0.0f, -3.4f, 2.3f);
  cp.target = Vec3f(0.0f, 0.0f, -0.15f);
  cp.up = Vec3f(0, 0, 1);
  cp.fov_degrees = 40.0f;
  const render::Camera cam(cp, width, height);

  // OpenVDB's default narrow band: 3 voxels each side.
  const Box<3> tb = torus.bounds();
  const VdbLevelSet grid = VdbLevelSet::from_sdf(
      [&](double x, double y, double z) { return torus.sdf(Vec3d(x, y, z)); },
      {tb.lo.x(), tb.lo.y(), tb.lo.z()}, {tb.hi.x(), tb.hi.y(), tb.hi.z()}, vdb_voxel, 3);
  const std::vector<BenchRay> rays_px = camera_rays(cam);

  // Interleaved, so that a change in the machine's load hits all three.
  Frame f_ls, f_tri, f_vdb;
  std::vector<double> t_ls1, t_tri1, t_vdb1, t_lsn, t_trin, t_vdbn;
  for (int r = 0; r < reps; ++r) {
    t_ls1.push_back(trace(ls_scene, cam, 1, f_ls));
    t_tri1.push_back(trace(tri_scene, cam, 1, f_tri));
    t_vdb1.push_back(trace_vdb(grid, rays_px, 1, f_vdb));
    t_lsn.push_back(trace(ls_scene, cam, max_threads, f_ls));
    t_trin.push_back(trace(tri_scene, cam, max_threads, f_tri));
    t_vdbn.push_back(trace_vdb(grid, rays_px, max_threads, f_vdb));
  }
  auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
  };
  const double ls_1 = median(t_ls1), tri_1 = median(t_tri1), vdb_1 = median(t_vdb1);
  const double ls_n = median(t_lsn), tri_n = median(t_trin), vdb_n = median(t_vdbn);
  const double rays = double(width) * double(height);

  // The exact torus, for the absolute errors of both.
  Frame f_exact;
  f_exact.depth.assign(f_ls.depth.size(), render::kInf);
  tbb::parallel_for(0, height, [&](int y) {
    for (int x = 0; x < width; ++x)
      f_exact.depth[size_t(y) * size_t(width) + size_t(x)] = float(
          exact_hit(torus, cam.generate_ray(render::Vec2f(float(x) + 0.5f, float(y) + 0.5f), render::Vec2f::Zero())));
  });
  const Comparison ls_vs_tri = compare(f_ls, f_tri);
  const Comparison ls_vs_exact = compare(f_ls, f_exact);
  const Comparison tri_vs_exact = compare(f_tri, f_exact);
  const Comparison vdb_vs_exact = compare(f_vdb, f_exact);
  const auto [vdb_surf_max, vdb_surf_rms] = surface_error(torus, f_vdb);
  const auto [ls_surf_max, ls_surf_rms] = surface_error(torus, f_ls);
  const auto [tri_surf_max, tri_surf_rms] = surface_error(torus, f_tri);
  size_t hits = 0;
  for (float d : f_ls.depth) hits += d < render::kInf;

  const render::MarchCounters& m = f_ls.march;
  nlohmann::json j = {
      {"benchmark", "render"},
      {"resolution", {width, height}},
      {"threads", max_threads},
      {"level_set_rays_per_second", rays / ls_n},
      {"triangle_rays_per_second", rays / tri_n},
      {"ratio", tri_n / ls_n},
      {"level_set_rays_per_second_single_thread", rays / ls_1},
      {"triangle_rays_per_second_single_thread", rays / tri_1},
      {"ratio_single_thread", tri_1 / ls_1},
      {"silhouette_iou", ls_vs_tri.iou},
      {"max_depth_error", ls_vs_tri.max_depth},
      {"p99_depth_error", ls_vs_tri.p99_depth},
      {"rms_depth_error", ls_vs_tri.rms_depth},
      {"max_normal_error_degrees", ls_vs_tri.max_normal_deg},
      {"level_set_vs_exact", {{"iou", ls_vs_exact.iou}, {"max_depth_error", ls_vs_exact.max_depth},
                              {"rms_depth_error", ls_vs_exact.rms_depth},
                              {"surface_error_max", ls_surf_max}, {"surface_error_rms", ls_surf_rms}}},
      {"mesh_vs_exact", {{"iou", tri_vs_exact.iou}, {"max_depth_error", tri_vs_exact.max_depth},
                         {"rms_depth_error", tri_vs_exact.rms_depth},
                         {"surface_error_max", tri_surf_max}, {"surface_error_rms", tri_surf_rms}}},
      {"openvdb", {{"rays_per_second", rays / vdb_n},
                   {"rays_per_second_single_thread", rays / vdb_1},
                   {"ratio", tri_n / vdb_n},
                   {"ratio_single_thread", tri_1 / vdb_1},
                   {"voxel_size", vdb_voxel},
                   {"active_voxels", grid.active_voxels()},
                   {"iou_vs_exact", vdb_vs_exact.iou},
                   {"max_depth_error_vs_exact", vdb_vs_exact.max_depth},
                   {"surface_error_max", vdb_surf_max},
                   {"surface_error_rms", vdb_surf_rms}}},
      {"points", ls->size()},
      {"spacing", h},
      {"kernel_radius", R},
      {"bricks", geom->num_bricks()},
      {"brick_cells", brick_cells},
      {"marched_subcell_fraction", geom->marched_fraction()},
      {"min_step", geom->min_step()},
      {"tolerance", geom->tolerance()},
      {"triangles", mesh.num_faces()},
      {"chordal_error", chordal},
      {"pixels_hit", hits},
      {"evaluations_per_ray", double(m.evaluations) / rays},
      {"evaluations_per_hit", hits ? double(m.evaluations) / double(hits) : 0.0},
      {"refinements_per_hit", hits ? double(m.refinements) / double(hits) : 0.0},
      {"points_gathered_per_run", m.gathers ? double(m.gathered) / double(m.gathers) : 0.0},
      {"runs_per_hit", hits ? double(m.gathers) / double(hits) : 0.0},
      {"bricks_marched_per_ray", double(m.bricks) / rays},
      {"level_set_fit_seconds", fit_s},
      {"brick_build_seconds", geom->build_seconds()},
      {"level_set_bytes", ls->memory_bytes() + geom->memory_bytes()},
  };
  if (args.flag("json")) {
    std::cout << j.dump(2) << "\n";
  } else {
    std::printf("level set: %.3g rays/s (%d threads), %.3g rays/s (1 thread); %zu points, %zu bricks\n", rays / ls_n,
                max_threads, rays / ls_1, ls->size(), geom->num_bricks());
    std::printf("triangles: %.3g rays/s (%d threads), %.3g rays/s (1 thread); %zu triangles\n", rays / tri_n,
                max_threads, rays / tri_1, mesh.num_faces());
    std::printf("ratio %.3f (1 thread %.3f), silhouette IoU %.5f, max depth error %.3g\n", tri_n / ls_n,
                tri_1 / ls_1, ls_vs_tri.iou, ls_vs_tri.max_depth);
    std::printf("OpenVDB:   %.3g rays/s (%d threads), ratio %.3f (1 thread %.3f)\n", rays / vdb_n, max_threads,
                tri_n / vdb_n, tri_1 / vdb_1);
  }
  return 0;
}

}  // namespace pbls::app
