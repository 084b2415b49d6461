// pbls bench core: throughput of the point-based level set core and the
// convergence orders of its Dolbow interpolation, as one JSON object.
#include "render/cli/args.h"
#include "pbls/base/timing.h"
#include "render/bench/benchmarks.h"

#include "pbls/testing/accuracy.h"
#include "pbls/base/rng.h"

#include <nlohmann/json.hpp>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <chrono>
#include <cstdio>
#include <iostream>

namespace pbls::app {

namespace {


nlohmann::json study_json(const ConvergenceStudy& st) {
  nlohmann::json levels = nlohmann::json::array();
  for (const auto& l : st.levels)
    levels.push_back({{"spacing", l.spacing},
                      {"points", l.points},
                      {"value_error_max", l.accuracy.value.max},
                      {"value_error_rms", l.accuracy.value.rms},
                      {"gradient_error_max", l.accuracy.gradient.max},
                      {"gradient_error_rms", l.accuracy.gradient.rms},
                      {"curvature_error_max", l.accuracy.curvature.max},
                      {"curvature_error_rms", l.accuracy.curvature.rms}});
  return {{"value_order", st.value_order},
          {"gradient_order", st.gradient_order},
          {"curvature_order", st.curvature_order},
          {"levels", levels}};
}

}  // namespace

int bench_core(int argc, char** argv) {
  Args args("pbls bench core",
            "Throughput of MLS fits, Dolbow evaluations (value, value and gradient; queries in cell order and "
            "shuffled) and neighbour queries on one thread and on all, on a band of points about the unit "
            "sphere; and the convergence orders of value, gradient and curvature on a sphere and a torus.");
  args.add_option("--spacing", "H", "point spacing of the throughput cloud (kernel radius R = 2H, band +-3R)")
      .number(1e-4, 1.0)
      .default_value(0.012);
  args.add_option("--queries", "N", "query points, uniform in the band |sdf| < R")
      .integer(1000, 100000000)
      .default_value(1000000);
  args.add_option("--threads", "N", "threads of the all-threads measurement")
      .integer(1, 1024)
      .default_text("all cores");
  args.add_flag("--json", "print the whole result as JSON (else a summary)");
  args.parse(argc, argv);
  const double h = args.number("spacing");
  const long long nq = args.integer("queries");
  const int max_threads = int(args.get_int("threads").value_or(tbb::this_task_arena::max_concurrency()));

  // Convergence: unit sphere and a torus at h = 0.1, 0.05, 0.025, R = 2h.
  ConvergenceParams cp;
  const Sphere<3> sphere(Vec3d::Zero(), 1.0);
  const Torus torus(Vec3d::Zero(), 1.0, 0.4);
  const ConvergenceStudy s_sphere = convergence_study<3>(sphere, cp);
  const ConvergenceStudy s_torus = convergence_study<3>(torus, cp);

  // Throughput cloud: a narrow band (+-3R) about the unit sphere.
  const float R = float(2.0 * h);
  SampleParams<3> sp;
  sp.spacing = float(h);
  sp.band = 3.0f * R;
  auto t0 = Clock::now();
  PointCloud<3> cloud = sample_shape<3>(sphere, sp);
  const double sample_s = seconds_since(t0);
  LevelSetParams lp;
  lp.radius = R;
  t0 = Clock::now();
  LevelSet<3> ls(cloud, lp);
  const double build_s = seconds_since(t0);

  // Query points: uniform in the band |sdf| < R, where rays and surface
  // operations evaluate. `q` is in cell order, as a ray marcher's or a
  // surface sweep's queries are (each step lands near the previous one);
  // `q_random` is the same set shuffled, the cache-hostile extreme.
  std::vector<Vec3f> q;
  q.reserve(size_t(nq));
  Rng rng(3, 4);
  while (q.size() < size_t(nq)) {
    const Vec3f x(rng.uniform(-1.1f, 1.1f), rng.uniform(-1.1f, 1.1f), rng.uniform(-1.1f, 1.1f));
    if (std::abs(x.norm() - 1.0f) < R) q.push_back(x);
  }
  const std::vector<Vec3f> q_random = q;
  std::stable_sort(q.begin(), q.end(), [&](const Vec3f& a, const Vec3f& b) {
    return ls.grid().linear(ls.grid().cell_of(a)) < ls.grid().linear(ls.grid().cell_of(b));
  });

  double checksum = 0;
  auto run_fits = [&] { ls.refit(); };
  auto run_dolbow = [&](auto need, const std::vector<Vec3f>& qs) {
    constexpr unsigned N = decltype(need)::value;
    std::vector<float> out(qs.size());
    tbb::parallel_for(tbb::blocked_range<size_t>(0, qs.size(), 4096), [&](const auto& r) {
      for (size_t i = r.begin(); i != r.end(); ++i) {
        const auto d = ls.template dolbow<N>(qs[i]);
        out[i] = d.value + d.gradient.x();
      }
    });
    for (size_t i = 0; i < out.size(); i += 997) checksum += out[i];
  };
  auto run_queries = [&] {
    std::vector<size_t> counts(q.size());
    tbb::parallel_for(tbb::blocked_range<size_t>(0, q.size(), 4096), [&](const auto& r) {
      std::vector<uint32_t> nb;
      for (size_t i = r.begin(); i != r.end(); ++i) {
        ls.grid().radius_query(ls.points(), q[i], R, nb);
        counts[i] = nb.size();
      }
    });
    double s = 0;
    for (size_t c : counts) s += double(c);
    checksum += s;
    return s / double(counts.size());
  };

  struct Rates {
    double fits, dolbow_vg, dolbow_v, dolbow_vg_random, dolbow_v_random, queries;
  };
  auto measure = [&](int threads) {
    Rates r{};
    tbb::task_arena arena(threads);
    arena.execute([&] {
      const double tf = median_seconds(3, run_fits);
      using VG = std::integral_constant<unsigned, kValue | kGradient>;
      using V = std::integral_constant<unsigned, kValue>;
      const double tvg = median_seconds(3, [&] { run_dolbow(VG{}, q); });
      const double tv = median_seconds(3, [&] { run_dolbow(V{}, q); });
      const double tvgr = median_seconds(3, [&] { run_dolbow(VG{}, q_random); });
      const double tvr = median_seconds(3, [&] { run_dolbow(V{}, q_random); });
      const double tq = median_seconds(3, run_queries);
      r.fits = double(ls.size()) / tf;
      r.dolbow_vg = double(q.size()) / tvg;
      r.dolbow_v = double(q.size()) / tv;
      r.dolbow_vg_random = double(q.size()) / tvgr;
      r.dolbow_v_random = double(q.size()) / tvr;
      r.queries = double(q.size()) / tq;
    });
    return r;
  };
  double mean_neighbors = 0;
  {
    tbb::task_arena a1(1);
    a1.execute([&] { mean_neighbors = run_queries(); });
  }
  const Rates one = measure(1);
  const Rates all = measure(max_threads);

  const FitReport& fr = ls.report();
  nlohmann::json j = {
      {"benchmark", "core"},
      {"phi_order", s_sphere.value_order},
      {"grad_order", s_sphere.gradient_order},
      {"curvature_order", s_sphere.curvature_order},
      {"torus_phi_order", s_torus.value_order},
      {"torus_grad_order", s_torus.gradient_order},
      {"torus_curvature_order", s_torus.curvature_order},
      {"fits_per_second_per_thread", one.fits},
      {"dolbow_evals_per_second_per_thread", one.dolbow_vg},
      {"dolbow_value_evals_per_second_per_thread", one.dolbow_v},
      {"dolbow_evals_per_second_per_thread_random_order", one.dolbow_vg_random},
      {"dolbow_value_evals_per_second_per_thread_random_order", one.dolbow_v_random},
      {"dolbow_query_order", "cell order (coherent, as ray marching and surface sweeps query); *_random_order: shuffled"},
      {"dolbow_evaluates", "value and gradient (eq. 2.9, 2.11); dolbow_value_*: value only"},
      {"neighbor_queries_per_second_per_thread", one.queries},
      {"threads", max_threads},
      {"fits_per_second_all_threads", all.fits},
      {"dolbow_evals_per_second_all_threads", all.dolbow_vg},
      {"neighbor_queries_per_second_all_threads", all.queries},
      {"fit_scaling_efficiency", all.fits / (one.fits * max_threads)},
      {"dolbow_scaling_efficiency", all.dolbow_vg / (one.dolbow_vg * max_threads)},
      {"points", ls.size()},
      {"spacing", h},
      {"kernel_radius", R},
      {"queries", q.size()},
      {"mean_neighbors_per_query", mean_neighbors},
      {"grid_cells", ls.grid().num_cells()},
      {"sample_seconds", sample_s},
      {"build_seconds", build_s},
      {"bytes_per_point", double(ls.memory_bytes()) / double(ls.size())},
      {"fits", {{"quadratic", fr.count(FitKind::Quadratic)},
                {"widened", fr.count(FitKind::Widened)},
                {"linear", fr.count(FitKind::Linear)},
                {"degenerate", fr.count(FitKind::Degenerate)},
                {"min_neighbors", fr.min_neighbors},
                {"max_radius", fr.max_radius}}},
      {"sphere_convergence", study_json(s_sphere)},
      {"torus_convergence", study_json(s_torus)},
      {"checksum", checksum},
  };
  if (args.flag("json")) {
    std::cout << j.dump(2) << "\n";
  } else {
    std::printf("points %zu, R %.4g\n", ls.size(), R);
    std::printf("orders (sphere): value %.2f  gradient %.2f  curvature %.2f\n", s_sphere.value_order,
                s_sphere.gradient_order, s_sphere.curvature_order);
    std::printf("orders (torus):  value %.2f  gradient %.2f  curvature %.2f\n", s_torus.value_order,
                s_torus.gradient_order, s_torus.curvature_order);
    std::printf("per thread: %.3g fits/s, %.3g Dolbow/s, %.3g queries/s\n", one.fits, one.dolbow_vg, one.queries);
    std::printf("%d threads: %.3g fits/s, %.3g Dolbow/s, %.3g queries/s\n", max_threads, all.fits, all.dolbow_vg,
                all.queries);
  }
  return 0;
}

}  // namespace pbls::app
