// pbls bench convert: mesh conversion throughput (points per second) and the
// share of each stage, on one thread and on all, as one JSON object. The mesh
// is the CGAL armadillo (52,000 triangles) when it is on the data search
// path, else a generated torus of 51,200 triangles; the spacing is chosen
// (untimed) for at least a million points.
#include "render/cli/args.h"
#include "pbls/base/timing.h"
#include "render/bench/benchmarks.h"
#include "bench_mesh.h"

#include "pbls/mesh/convert.h"
#include "pbls/mesh/generate.h"

#include <nlohmann/json.hpp>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>

namespace pbls::app {

namespace {

struct Run {
  MeshConversion conv;
  double level_set = 0.0;
};

// One full conversion: load (or generate), repair, convert, build the level set.
Run run_once(const std::string& path, const MeshConvertParams& params) {
  Run r;
  if (!path.empty()) {
    r.conv = convert_mesh_file(path, params);
  } else {
    auto t0 = Clock::now();
    TriangleMesh mesh = make_torus_mesh(Vec3d::Zero(), 1.0, 0.35, 320, 80);
    const double t_gen = seconds_since(t0);
    MeshReport report;
    report.source = "generated torus";
    t0 = Clock::now();
    repair_mesh(mesh, report, params.repair);
    const double t_val = seconds_since(t0);
    r.conv = convert_mesh(mesh, params, report);
    r.conv.times.load = t_gen;
    r.conv.times.validate = t_val;
  }
  const auto t0 = Clock::now();
  const LevelSet<3> ls(r.conv.cloud, r.conv.level_set_params);
  r.conv.times.level_set = seconds_since(t0);
  r.level_set = r.conv.times.level_set;
  return r;
}

nlohmann::json stage_json(const ConversionTimes& t) {
  const double total = t.total();
  const std::pair<const char*, double> stages[] = {{"load", t.load},       {"validate", t.validate},
                                                   {"bvh", t.bvh},         {"sizing", t.sizing},
                                                   {"surface", t.surface}, {"band", t.band},
                                                   {"distance_sign", t.distance}, {"level_set", t.level_set}};
  nlohmann::json seconds, share;
  for (const auto& [name, s] : stages) {
    seconds[name] = s;
    share[name] = total > 0.0 ? s / total : 0.0;
  }
  return {{"seconds", seconds}, {"share", share}, {"total_seconds", total}};
}

bool same_cloud(const PointCloud<3>& a, const PointCloud<3>& b) {
  return a.pos == b.pos && a.value == b.value && a.radius == b.radius;
}

}  // namespace

int bench_convert(int argc, char** argv) {
  Args args("pbls bench convert",
            "Mesh conversion throughput (points per second) and the share of each stage, on one thread and on "
            "all, and the cost of signing by pseudo-normals instead of winding numbers. The spacing is chosen, "
            "untimed, for at least --points points.");
  args.add_option("--mesh", "FILE", "the mesh to convert")
      .default_text("cgal/armadillo.off from the data search path when fetched, else a generated torus of "
                    "51,200 triangles");
  args.add_option("--points", "N", "points to aim for").integer(1000, 1000000000).default_value(1000000);
  args.add_option("--threads", "N", "threads of the all-threads run").integer(1, 1024).default_text("all cores");
  args.add_option("--reps", "N", "conversions per thread count; the median is reported")
      .integer(1, 20)
      .default_value(1);
  args.add_flag("--json", "print the whole result as JSON (else a two-line summary)");
  args.parse(argc, argv);
  std::string path = args.get_or("mesh", "");
  if (path.empty()) path = bench_armadillo("pbls bench convert", "a generated torus of 51,200 triangles");
  const size_t target = size_t(args.integer("points"));
  const int max_threads = int(args.get_int("threads").value_or(tbb::this_task_arena::max_concurrency()));
  const int reps = int(args.integer("reps"));

  // Spacing for the budget, chosen once and not timed: the stages below are
  // those of a conversion at a known spacing.
  MeshConvertParams params;
  {
    TriangleMesh mesh = path.empty() ? make_torus_mesh(Vec3d::Zero(), 1.0, 0.35, 320, 80) : load_mesh(path);
    const MeshDistance md(mesh, params.winding);
    MeshConvertParams budget = params;
    // Aim 3% above the target so the count lands at or above it.
    budget.points = size_t(double(target) * 1.03);
    params.spacing = resolve_spacing(mesh, md, budget);
  }

  auto median_run = [&](int threads) {
    std::vector<Run> runs;
    tbb::task_arena arena(threads);
    for (int i = 0; i < reps; ++i) arena.execute([&] { runs.push_back(run_once(path, params)); });
    std::sort(runs.begin(), runs.end(),
              [](const Run& a, const Run& b) { return a.conv.times.total() < b.conv.times.total(); });
    return std::move(runs[runs.size() / 2]);
  };
  Run one = median_run(1);
  Run all = median_run(max_threads);
  const bool identical = same_cloud(one.conv.cloud, all.conv.cloud);

  // The sign by pseudo-normals instead of winding numbers, on all threads:
  // its cost and how many points it signs differently.
  MeshConvertParams pn = params;
  pn.sign = SignMethod::PseudoNormal;
  Run pseudo;
  {
    tbb::task_arena arena(max_threads);
    arena.execute([&] { pseudo = run_once(path, pn); });
  }
  size_t disagree = 0;
  if (pseudo.conv.cloud.size() == all.conv.cloud.size())
    for (size_t i = 0; i < all.conv.cloud.size(); ++i)
      disagree += (all.conv.cloud.value[i] < 0.0f) != (pseudo.conv.cloud.value[i] < 0.0f);

  const ConversionStats& st = all.conv.stats;
  const double pps1 = double(st.points) / one.conv.times.total();
  const double ppsn = double(st.points) / all.conv.times.total();
  // The same without the level-set build (MLS fits of the core library):
  // the conversion's own stages.
  const double conv1 = double(st.points) / (one.conv.times.total() - one.conv.times.level_set);
  const double convn = double(st.points) / (all.conv.times.total() - all.conv.times.level_set);
  nlohmann::json j = {
      {"benchmark", "convert"},
      {"mesh", path.empty() ? "generated torus 320x80" : std::filesystem::path(path).filename().string()},
      {"triangles", all.conv.report.triangles},
      {"closed", all.conv.report.closed()},
      {"points", st.points},
      {"spacing", st.spacing},
      {"finest_spacing", st.finest_spacing},
      {"kernel_radius", st.kernel_radius},
      {"band_spacings", params.sampling.band},
      {"points_by_kind",
       {{"vertex", st.count(SampleKind::Vertex)},
        {"edge", st.count(SampleKind::Edge)},
        {"face", st.count(SampleKind::FaceInterior)},
        {"offset", st.count(SampleKind::Offset)},
        {"band", st.count(SampleKind::Band)}}},
      {"points_by_level", std::vector<size_t>(st.by_level, st.by_level + params.sizing.levels + 1)},
      {"band_candidates", st.candidates},
      {"reps", reps},
      {"threads", max_threads},
      {"points_per_second_single_thread", pps1},
      {"points_per_second_all_threads", ppsn},
      {"speedup", ppsn / pps1},
      {"points_per_second_single_thread_without_level_set", conv1},
      {"points_per_second_all_threads_without_level_set", convn},
      {"single_thread", stage_json(one.conv.times)},
      {"all_threads", stage_json(all.conv.times)},
      {"identical_across_thread_counts", identical},
      {"pseudonormal_distance_sign_seconds_all_threads", pseudo.conv.times.distance},
      {"winding_distance_sign_seconds_all_threads", all.conv.times.distance},
      {"pseudonormal_sign_disagreements", disagree},
  };
  if (args.flag("json")) {
    std::cout << j.dump(2) << "\n";
  } else {
    std::printf("%s: %zu triangles -> %zu points at spacing %.4g\n", j["mesh"].get<std::string>().c_str(),
                all.conv.report.triangles, st.points, st.spacing);
    std::printf("1 thread: %.3g points/s; %d threads: %.3g points/s (x%.2f); identical: %s\n", pps1, max_threads, ppsn,
                ppsn / pps1, identical ? "yes" : "NO");
  }
  return identical ? 0 : 1;
}

}  // namespace pbls::app
