// pbls bench vs-openvdb: point-based level sets against OpenVDB's grid
// level sets at matched resolution, side by side, in one run:
//   - primary rays: OpenVDB's LevelSetRayIntersector and our level-set
//     geometry (through Embree) on the very same rays, same threads,
//     interleaved repetitions, medians; each silhouette against Embree's
//     triangles of the same surface (intersection over union of the rays
//     that hit), for a torus and one real mesh;
//   - Enright's deformation test: OpenVDB's LevelSetAdvection (HJWENO5 /
//     TVD-RK3) and our advection (bench_evolution.h), volume loss at
//     t = 1.5 and 3;
//   - bytes per sample and wall times of each.
// Matching: our point spacing h is OpenVDB's voxel size; our kernel radius
// is 2h; both keep samples within the same band half-width W h of the
// surface (W = 3, OpenVDB's default narrow band); each side counts what it
// keeps (our points, OpenVDB's active voxels). Our points are jittered by
// up to h/4 per axis (the scene default), OpenVDB's sit on the lattice.
// The Enright runs use each side's own default band (ours 3R = 6h, OpenVDB
// 3 voxels), as their own benchmarks do.
//
// --markdown FILE writes the comparison table (docs/vs-openvdb.md) from the
// results; with --from-json RESULTS.json it does so without running.
// --note TEXT is a line about the machine, kept in the JSON and the table.
#include "bench_evolution.h"
#include "pbls/base/timing.h"
#include "bench_mesh.h"
#include "bench_memory.h"
#include "bench_rays.h"
#include "render/cli/args.h"
#include "render/bench/benchmarks.h"

#include "pbls/base/atomic_file.h"
#include "pbls/mesh/mesh.h"
#include "pbls/mesh/convert.h"
#include "pbls/mesh/generate.h"
#include "pbls/core/sampling.h"
#include "pbls/core/shapes.h"
#include "render/tracing/level_set_geometry.h"
#include "render/tracing/scene.h"

#include <nlohmann/json.hpp>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

namespace pbls::app {

namespace {

// Per coefficient of the stored fits (quadratic.h's layout), the median and
// largest magnitude over the points: the ranges the fit storage's format
// must cover (fit_storage.h; docs/tracing.md sec. 8, memory).
nlohmann::json fit_ranges(const LevelSet<3>& ls) {
  static const char* names[10] = {"a", "g0", "g1", "g2", "H00", "H11", "H22", "H01", "H12", "H02"};
  nlohmann::json out = nlohmann::json::object();
  std::vector<float> v(ls.size());
  for (int k = 0; k < 10; ++k) {
    for (size_t i = 0; i < ls.size(); ++i) v[i] = std::abs(ls.coefficient(k, i));
    if (v.empty()) continue;
    std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(v.size() / 2), v.end());
    const float med = v[v.size() / 2];
    out[names[k]] = {{"median_abs", med}, {"max_abs", *std::max_element(v.begin(), v.end())}};
  }
  return out;
}


using Json = nlohmann::json;
using render::Vec3f;

// Set by --compact-positions: render_level_set (bench_memory.h) then stores
// the positions in 16 bits.
bool g_positions_16bit = false;


// Depth differences where both traces hit, in units of h.
Json depth_agreement(const std::vector<float>& a, const std::vector<float>& ref, double h) {
  std::vector<double> d;
  for (size_t i = 0; i < a.size(); ++i)
    if (a[i] < render::kInf && ref[i] < render::kInf) d.push_back(std::abs(double(a[i]) - double(ref[i])) / h);
  if (d.empty()) return {{"median", nullptr}, {"p99", nullptr}};
  std::sort(d.begin(), d.end());
  return {{"median", d[d.size() / 2]}, {"p99", d[size_t(0.99 * double(d.size() - 1))]}};
}

struct Surface {
  std::string name, description;
  double h = 0.0;                          // our spacing = OpenVDB's voxel size
  std::shared_ptr<const LevelSet<3>> ls;  // ours
  double ours_build_seconds = 0.0;        // sampling or conversion, and the fits
  VdbLevelSet vdb;
  TriangleMesh triangles;  // Embree's reference
  render::CameraParams camera;
};

// Everything measured on one surface's rays.
Json compare_tracing(const Surface& s, int width, int height, int threads, int reps) {
  const auto t0 = Clock::now();
  render::LevelSetGeometryParams gp;
  auto geom = std::make_shared<const render::LevelSetGeometry>(s.ls, gp);
  const double bricks_s = seconds_since(t0);
  render::Scene ours(threads), tri(threads);
  ours.add_level_set(geom, render::Transform{}, 0);
  ours.commit();
  tri.add_mesh(s.triangles, render::Transform{}, 0, -1, true);
  tri.commit();
  const render::Camera cam(s.camera, width, height);
  const std::vector<BenchRay> rays = camera_rays(cam);

  // Interleaved so that a change in the machine's load hits all three.
  std::vector<float> t_ours, t_tri;
  BenchHits vdb_hits;
  std::vector<double> s_ours, s_vdb, s_tri;
  for (int r = 0; r < reps; ++r) {
    s_ours.push_back(trace_rays(ours, rays, threads, t_ours));
    s_vdb.push_back(s.vdb.trace(rays, threads, vdb_hits));
    s_tri.push_back(trace_rays(tri, rays, threads, t_tri));
  }
  const double n = double(rays.size());
  // Everything the renderer keeps for the level set: points, fits, grid,
  // bricks, masks and Embree's BVH over the bricks (SceneStats).
  const size_t ours_bytes = ours.stats().level_set_bytes;
  size_t hits = 0;
  for (float t : t_tri) hits += t < render::kInf;
  return {
      {"surface", s.description},
      {"spacing_h", s.h},
      {"rays", rays.size()},
      {"rays_hitting_triangles", hits},
      {"embree_triangles", {{"count", s.triangles.num_faces()}, {"rays_per_second", n / median(s_tri)}}},
      {"openvdb",
       {{"voxel_size", s.h},
        {"samples", s.vdb.active_voxels()},
        {"bytes", s.vdb.bytes()},
        {"bytes_per_sample", double(s.vdb.bytes()) / double(s.vdb.active_voxels())},
        {"build_seconds", s.vdb.build_seconds()},
        {"trace_seconds_median", median(s_vdb)},
        {"rays_per_second", n / median(s_vdb)},
        {"silhouette_iou_vs_triangles", hit_iou(vdb_hits.t, t_tri)},
        {"depth_vs_triangles_in_h", depth_agreement(vdb_hits.t, t_tri, s.h)}}},
      {"pbls",
       {{"spacing", s.h},
        {"kernel_radius", s.ls->radius()},
        {"samples", s.ls->size()},
        {"bytes", ours_bytes},
        {"bytes_per_sample", double(ours_bytes) / double(s.ls->size())},
        {"bytes_embree_bvh", ours.stats().level_set_bvh_bytes},
        {"bytes_bricks_and_masks", geom->memory_bytes()},
        {"bytes_brick_caches_all_threads", render::LevelSetGeometry::brick_cache_bytes()},
        {"bytes_level_set", s.ls->memory_bytes()},
        {"bytes_fits", s.ls->fits().bytes()},
        {"bytes_per_sample_by_part", memory_per_sample(*s.ls, *geom, ours.stats().level_set_bvh_bytes)},
        {"fit_ranges", fit_ranges(*s.ls)},
        {"bricks", geom->num_bricks()},
        {"build_seconds", s.ours_build_seconds + bricks_s},
        {"trace_seconds_median", median(s_ours)},
        {"rays_per_second", n / median(s_ours)},
        {"silhouette_iou_vs_triangles", hit_iou(t_ours, t_tri)},
        {"depth_vs_triangles_in_h", depth_agreement(t_ours, t_tri, s.h)}}},
      {"pbls_over_openvdb_rays_per_second", median(s_vdb) / median(s_ours)},
  };
}

Surface torus_surface(double h, int half_width, int threads) {
  Surface s;
  s.name = "torus";
  s.description = "torus R = 1, r = 0.4 (exact distance); Embree: 1024 x 512 parametric triangulation";
  s.h = h;
  const Torus torus(Vec3d::Zero(), 1.0, 0.4);
  auto t0 = Clock::now();
  SampleParams<3> sp;
  sp.spacing = float(h);
  sp.band = float(half_width * h);
  LevelSetParams lp;
  lp.radius = float(2.0 * h);
  tbb::task_arena arena(threads);
  arena.execute([&] { s.ls = render_level_set(LevelSet<3>(sample_shape<3>(torus, sp), lp), g_positions_16bit); });
  s.ours_build_seconds = seconds_since(t0);
  const Box<3> b = torus.bounds();
  s.vdb = VdbLevelSet::from_sdf([&](double x, double y, double z) { return torus.sdf(Vec3d(x, y, z)); },
                                {b.lo.x(), b.lo.y(), b.lo.z()}, {b.hi.x(), b.hi.y(), b.hi.z()}, h, half_width);
  // Chordal error (R + r)(1 - cos(pi / 1024)) + r (1 - cos(pi / 512)) =
  // 1.3e-5 + 7.5e-6, far below either level set's error at h >= 0.01.
  s.triangles = make_torus_mesh(Vec3d::Zero(), 1.0, 0.4, 1024, 512);
  s.camera.eye = Vec3f(0.0f, -3.4f, 2.3f);
  s.camera.target = Vec3f(0.0f, 0.0f, -0.15f);
  s.camera.up = Vec3f(0, 0, 1);
  s.camera.fov_degrees = 40.0f;
  return s;
}

Surface mesh_surface(const std::string& path, int half_width, int threads) {
  Surface s;
  pbls::TriangleMesh mesh;
  if (!path.empty()) {
    MeshReport report;
    mesh = load_mesh(path, &report);
    s.name = std::filesystem::path(path).stem().string();
    s.description = s.name + " (" + std::to_string(mesh.num_faces()) + " triangles" +
                    (report.closed() ? ", closed" : ", open") + ")";
  } else {
    mesh = make_box_mesh(Vec3d(-1.0, -0.6, -0.4), Vec3d(1.0, 0.6, 0.4), 32);
    s.name = "box";
    s.description = "generated box 2 x 1.2 x 0.8 with sharp edges (no CGAL mesh found)";
  }
  const BoxD box = mesh.bounds();
  s.h = box.sizes().norm() / 100.0;
  // Ours: the converter at a uniform spacing H = h (no adaptive levels, so
  // the sample densities match), band W spacings, kernel radius 2h.
  auto t0 = Clock::now();
  MeshConvertParams mp;
  mp.spacing = s.h;
  mp.sizing.levels = 0;
  mp.sampling.band = half_width;
  mp.radius_factor = 2.0;
  tbb::task_arena arena(threads);
  arena.execute([&] {
    MeshConversion conv = convert_mesh(mesh, mp);
    s.ls = render_level_set(LevelSet<3>(std::move(conv.cloud), conv.level_set_params), g_positions_16bit);
  });
  s.ours_build_seconds = seconds_since(t0);
  BenchMesh bm;
  for (const Vec3d& v : mesh.vertices) bm.vertices.push_back({float(v.x()), float(v.y()), float(v.z())});
  for (const Face& f : mesh.faces) bm.triangles.push_back({f[0], f[1], f[2]});
  s.vdb = VdbLevelSet::from_mesh(bm, s.h, half_width, threads);
  // From the front-right and above, the bounding sphere filling a 30 degree view.
  const Vec3d c = box.center();
  const double radius = 0.5 * box.sizes().norm();
  const Vec3d dir = Vec3d(0.6, 0.35, 1.0).normalized();
  s.camera.eye = (c + 1.05 * radius / std::sin(M_PI / 12.0) * dir).cast<float>();
  s.camera.target = c.cast<float>();
  s.camera.up = Vec3f(0, 1, 0);
  s.camera.fov_degrees = 30.0f;
  s.triangles = std::move(mesh);
  return s;
}

// ------------------------------------------------------------ markdown ----

std::string fmt(const char* f, double x) {
  char b[64];
  std::snprintf(b, sizeof b, f, x);
  return b;
}

std::string pct(const Json& x) { return fmt("%.1f%%", 100.0 * x.get<double>()); }

std::string markdown(const Json& j) {
  std::ostringstream md;
  md << "# Point-based level sets against OpenVDB\n\n"
     << "Measured by `" << j["command"].get<std::string>() << "` on " << j["threads"].get<int>()
     << " threads; regenerate this file with\n\n"
     << "```sh\npbls bench vs-openvdb --json --markdown docs/vs-openvdb.md > docs/vs-openvdb.json\n"
     << "```\n\n(`--from-json docs/vs-openvdb.json --markdown docs/vs-openvdb.md` rewrites it from the saved "
     << "results; `--quick` runs smaller, `--no-enright` skips the advection).\n\n"
     << "Matching: " << j["matching"].get<std::string>() << "\n\n";
  if (j.contains("note") && !j["note"].get<std::string>().empty()) md << j["note"].get<std::string>() << "\n\n";
  for (const Json& s : j["surfaces"]) {
    const Json &o = s["openvdb"], &p = s["pbls"];
    md << "## " << s["surface"].get<std::string>() << "\n\n"
       << "h = " << fmt("%.4g", s["spacing_h"].get<double>()) << ", " << s["rays"].get<size_t>()
       << " primary rays (one per pixel), " << s["rays_hitting_triangles"].get<size_t>()
       << " hitting Embree's triangles, which trace at "
       << fmt("%.3g", s["embree_triangles"]["rays_per_second"].get<double>()) << " rays/s.\n\n"
       << "| | OpenVDB | pbls |\n|---|---|---|\n"
       << "| samples (active voxels / points) | " << o["samples"].get<size_t>() << " | " << p["samples"].get<size_t>()
       << " |\n"
       << "| bytes per sample | " << fmt("%.1f", o["bytes_per_sample"].get<double>()) << " | "
       << fmt("%.1f", p["bytes_per_sample"].get<double>()) << " |\n"
       << "| build (s) | " << fmt("%.3f", o["build_seconds"].get<double>()) << " | "
       << fmt("%.3f", p["build_seconds"].get<double>()) << " |\n"
       << "| primary rays/s (median of interleaved runs) | " << fmt("%.3g", o["rays_per_second"].get<double>())
       << " | " << fmt("%.3g", p["rays_per_second"].get<double>()) << " |\n"
       << "| silhouette IoU vs Embree's triangles | " << fmt("%.5f", o["silhouette_iou_vs_triangles"].get<double>())
       << " | " << fmt("%.5f", p["silhouette_iou_vs_triangles"].get<double>()) << " |\n"
       << "| depth vs triangles, median / p99 (h) | "
       << fmt("%.3g", o["depth_vs_triangles_in_h"]["median"].get<double>()) << " / "
       << fmt("%.3g", o["depth_vs_triangles_in_h"]["p99"].get<double>()) << " | "
       << fmt("%.3g", p["depth_vs_triangles_in_h"]["median"].get<double>()) << " / "
       << fmt("%.3g", p["depth_vs_triangles_in_h"]["p99"].get<double>()) << " |\n\n";
  }
  if (j.contains("enright")) {
    const Json &e = j["enright"], &o = e["openvdb"], &p = e["pbls"];
    md << "## Enright's deformation test\n\n"
       << e["description"].get<std::string>() << "\n\n"
       << "| | OpenVDB (HJWENO5 / TVD-RK3) | pbls |\n|---|---|---|\n"
       << "| samples at t = 0 | " << o["samples_t0"].get<size_t>() << " | " << p["samples_t0"].get<size_t>() << " |\n"
       << "| bytes per sample at t = 0 | " << fmt("%.1f", o["bytes_per_sample_t0"].get<double>()) << " | "
       << fmt("%.1f", p["bytes_per_sample_t0"].get<double>()) << " |\n"
       << "| volume loss at t = 1.5 | " << pct(o["volume_loss_t1_5"]) << " | " << pct(p["volume_loss_t1_5"]) << " |\n"
       << "| volume loss at t = 3 | " << pct(o["volume_loss_t3"]) << " | " << pct(p["volume_loss_t3"]) << " |\n"
       << "| shape error at t = 3 (h) | " << fmt("%.2f", o["shape_error_t3_in_h"].get<double>()) << " | "
       << fmt("%.2f", p["shape_error_t3_in_h"].get<double>()) << " |\n"
       << "| wall time of the advection (s) | " << fmt("%.1f", o["seconds"].get<double>()) << " | "
       << fmt("%.1f", p["seconds"].get<double>()) << " |\n\n"
       << "The pbls column is the `carry` surface mode, a marker method that the thesis mentions as an option "
          "(sec. 4.1): the surface samples are Lagrangian markers moved with the flow and resampled, and the "
          "field is rebuilt from them. The thesis' own scheme, `regenerate` (copy, project and march at every "
          "rebuild), gains volume instead: +27% at t = 1.5 and +45% at t = 3, shape error 46 h, at h = 0.01; "
          "+90% and +146% at h = 0.02 (`pbls bench enright --both` runs the two side by side). The gain is a "
          "property of that scheme, not a coding error: across a sheet or gap narrower than about two kernel "
          "radii the distance has a fold at its mid-plane, the quadratic fits at each face reach across it and "
          "put the fitted zero set outside the true face, and regenerating re-applies that bias at every "
          "rebuild, even with no flow (a static slab of width h thickens by 0.04 h per rebuild; a rigid "
          "translation drifts only 2.4e-7 per rebuild at h = 0.02, order 4 in h; "
          "tests/evolution/test_regenerate.cpp, pbls/evolution/advection.h).\n\n";
  }
  md << "Total wall time of the benchmark: " << fmt("%.1f", j["seconds"].get<double>()) << " s.\n";
  return md.str();
}

void write_markdown(const std::string& path, const Json& j) {
  const std::string text = markdown(j);
  write_atomically(path, [&](const std::string& tmp) {
    std::ofstream f(tmp);
    f << text;
    if (!f) throw Error("pbls bench vs-openvdb: cannot write " + tmp);
  });
}

}  // namespace

int bench_vs_openvdb(int argc, char** argv) {
  Args args("pbls bench vs-openvdb",
            "Point-based level sets against OpenVDB's grid level sets at matched resolution (our spacing h is its "
            "voxel size), side by side in one run: primary rays through both on the same rays for a torus and a "
            "real mesh, with each silhouette against Embree's triangles; Enright's test with both advections; "
            "bytes per sample and times. Prints the Markdown table (docs/vs-openvdb.md) unless --json.");
  args.add_option("--spacing", "H", "point spacing and voxel size for the torus (the mesh's is 1/100 of its "
                  "bounding box's diagonal)")
      .number(1e-3, 0.2)
      .default_text("0.02, or 0.04 with --quick");
  args.add_option("--half-width", "N", "both sides keep samples within N spacings of the surface")
      .integer(2, 16)
      .default_value(3);
  args.add_option("--mesh", "FILE", "the real mesh")
      .default_text("cgal/armadillo.off from the data search path when fetched, else a generated box");
  args.add_option("--resolution", "WxH", "image size, one ray per pixel")
      .resolution(16384)
      .default_text("640x480, or 320x240 with --quick");
  args.add_option("--reps", "N", "interleaved repetitions; medians are reported")
      .integer(1, 100)
      .default_text("5, or 3 with --quick");
  args.add_option("--enright-spacing", "H", "h of the Enright comparison (1/h voxels across the unit cube)")
      .number(0.004, 0.05)
      .default_text("0.01, or 0.02 with --quick");
  args.add_option("--threads", "N", "threads, the same for both sides").integer(1, 1024).default_text("all cores");
  args.add_flag("--quick", "the smaller defaults above, for a quick check");
  args.add_flag("--no-enright", "leave out the Enright comparison");
  args.add_flag("--compact-positions", "level sets store their positions as 16-bit offsets within their grid cell "
                "(6 bytes per point less; off in the renderer, LevelSet::release_refit_data)");
  args.add_option("--markdown", "FILE", "also write the table to FILE").default_text("none");
  args.add_option("--from-json", "FILE", "write the table from the JSON of an earlier run instead of running")
      .default_text("none")
      .needs("markdown");
  args.add_option("--note", "TEXT", "a line about the machine, kept in the JSON and the table").default_text("none");
  args.add_flag("--json", "print the result as JSON instead of the table");
  args.parse(argc, argv);
  g_positions_16bit = args.flag("compact-positions");
  if (auto from = args.get("from-json")) {
    const auto md = args.get("markdown");
    std::ifstream in(*from);
    if (!in) throw Error("pbls bench vs-openvdb: cannot read " + *from);
    Json j;
    try {
      j = Json::parse(in);
      if (auto note = args.get("note")) j["note"] = *note;
      write_markdown(*md, j);
    } catch (const Json::exception& e) {
      throw Error(*from + ": not the JSON of pbls bench vs-openvdb: " + e.what());
    }
    return 0;
  }
  const bool quick = args.flag("quick");
  const int threads = int(args.get_int("threads").value_or(tbb::this_task_arena::max_concurrency()));
  const int reps = int(args.get_int("reps").value_or(quick ? 3 : 5));
  const double h = args.get_double("spacing").value_or(quick ? 0.04 : 0.02);
  const int half_width = int(args.integer("half-width"));
  const double enright_h = args.get_double("enright-spacing").value_or(quick ? 0.02 : 0.01);
  const Resolution r = args.get_resolution("resolution").value_or(quick ? Resolution{320, 240} : Resolution{640, 480});
  const int width = r.width, height = r.height;
  std::string mesh_path = args.get_or("mesh", "");
  if (!args.get("mesh")) mesh_path = bench_armadillo("pbls bench vs-openvdb", "a generated box with sharp edges");
  std::string command = "pbls bench vs-openvdb";
  for (int i = 0; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--markdown" || a == "--note" || a == "--json") {
      i += a != "--json";
      continue;
    }
    command += " " + a;
  }

  const auto t_start = Clock::now();
  Json surfaces = Json::array();
  {
    const Surface torus = torus_surface(h, half_width, threads);
    surfaces.push_back(compare_tracing(torus, width, height, threads, reps));
  }
  {
    const Surface mesh = mesh_surface(mesh_path, half_width, threads);
    surfaces.push_back(compare_tracing(mesh, width, height, threads, reps));
  }
  char matching[1024];
  std::snprintf(matching, sizeof matching,
                "our point spacing h = OpenVDB's voxel size; our kernel radius 2h; both keep samples within %d h "
                "of the surface (OpenVDB: narrow band of %d voxels; ours: a jittered lattice in the band, and for "
                "the mesh the converter at a uniform spacing, whose surface samples (vertices, edge and face "
                "samples, offsets at +-h/2) come on top of the band lattice); samples are our points and OpenVDB's "
                "active voxels. The mesh's h is 1/100 of its bounding-box diagonal. Same rays, %d threads each, "
                "%d interleaved repetitions, medians.",
                half_width, half_width, threads, reps);
  Json j = {{"benchmark", "vs-openvdb"},
            {"command", command},
            {"threads", threads},
            {"repetitions", reps},
            {"resolution", {width, height}},
            {"half_width", half_width},
            {"matching", matching},
            {"surfaces", surfaces}};
  if (!args.flag("no-enright")) {
    const VdbEnrightResult o = openvdb_enright(enright_h, threads);
    EnrightOptions eo;
    eo.spacing = float(enright_h);
    eo.dt = enright_h;  // 0.01 at h = 0.01, as bench enright
    eo.threads = threads;
    eo.diagnostics = false;
    const Json p = run_enright(eo);
    const size_t p_points = p["points"].get<size_t>(), p_bytes = p["bytes_t0"].get<size_t>();
    char desc[512];
    std::snprintf(desc, sizeof desc,
                  "Sphere r = 0.15 at (0.35, 0.35, 0.35) in the unit cube, T = 3, h = %g (1/h = %.0f voxels across); "
                  "OpenVDB: narrow band of 3 voxels, CFL-limited sub-steps in frames of 0.05; pbls: points in a band "
                  "of 6h, R = 2h, RK4 with dt = %g, resampled surface samples (bench enright's defaults).",
                  enright_h, 1.0 / enright_h, eo.dt);
    j["enright"] = {
        {"description", desc},
        {"spacing_h", enright_h},
        {"openvdb",
         {{"samples_t0", o.active_voxels_t0},
          {"bytes_per_sample_t0", double(o.bytes_t0) / double(o.active_voxels_t0)},
          {"volume_loss_t1_5", o.volume_loss_t1_5},
          {"volume_loss_t3", o.volume_loss_t3},
          {"shape_error_t3_in_h", o.shape_error_t3 / enright_h},
          {"steps", o.steps},
          {"seconds", o.seconds}}},
        {"pbls",
         {{"samples_t0", p_points},
          {"bytes_per_sample_t0", double(p_bytes) / double(p_points)},
          {"volume_loss_t1_5", p["volume_loss_t1_5"]},
          {"volume_loss_t3", p["volume_loss_t3"]},
          {"shape_error_t3_in_h", p["shape_error_t3"].get<double>() / enright_h},
          {"steps", p["stats"]["steps"]},
          // Advection only, as OpenVDB's figure: without the volume and
          // shape measurements.
          {"seconds", p["seconds"].get<double>() - p["seconds_measuring"].get<double>()}}}};
  }
  j["seconds"] = seconds_since(t_start);
  j["note"] = args.get_or("note", "");
  if (auto md = args.get("markdown")) write_markdown(*md, j);
  if (args.flag("json")) std::cout << j.dump(2) << "\n";
  else std::cout << markdown(j);
  return 0;
}

}  // namespace pbls::app
