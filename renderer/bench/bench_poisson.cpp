// pbls bench poisson: the MLS Poisson solve (thesis sec. 7.7.2, 7.7.4) on
// manufactured solutions at three resolutions, Dirichlet and periodic, and
// the approximate projection (sec. 7.7.1, 7.7.5) of a perturbed periodic
// Taylor-Green vortex; one JSON object on stdout.
//
// Points: the unit square's lattice at spacing h = 1/n, 2n, 4n (n =
// --coarse, default 16), interior points jittered by +-jitter h per axis
// (--jitter, default 0.3), kernel radius --radius h (default 2.5). The same
// problems as tests/fluids.
#include "render/cli/args.h"
#include "render/bench/benchmarks.h"

#include "pbls/fluids/poisson.h"

#include <nlohmann/json.hpp>
#include <tbb/global_control.h>
#include <tbb/task_arena.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <numbers>

namespace pbls::app {

namespace {

using Json = nlohmann::json;
using V2 = VecD<2>;
using I2 = Eigen::Matrix<int, 2, 1>;
constexpr double kPi = std::numbers::pi;

struct Options {
  int coarse = 16;
  double jitter = 0.3;
  double radius = 2.5;
  SolverParams solver;
};

struct Level {
  Json json;
  double error_max = 0.0, error_rms = 0.0;
};

Level finish(const std::vector<double>& u, const std::vector<double>& exact, const PoissonStats& st, int n,
             size_t points) {
  Level l;
  for (size_t i = 0; i < u.size(); ++i) {
    const double d = std::abs(u[i] - exact[i]);
    l.error_max = std::max(l.error_max, d);
    l.error_rms += d * d;
  }
  l.error_rms = std::sqrt(l.error_rms / double(u.size()));
  l.json = {{"n", n},
            {"spacing", 1.0 / n},
            {"points", points},
            {"error_max", l.error_max},
            {"error_rms", l.error_rms},
            {"assembly_seconds", st.assembly_seconds},
            {"assembly_points_per_second", double(points) / st.assembly_seconds},
            {"solve_seconds", st.solve_seconds},
            {"solver_iterations", st.iterations},
            {"relative_residual", st.residual},
            {"max_neighbors", st.max_neighbors},
            {"laplacian_nonzeros", st.nonzeros}};
  return l;
}

// lap u = f with u = sin(pi x) sin(pi y) on the unit square, Dirichlet.
Level dirichlet(int n, const Options& o) {
  const double h = 1.0 / n;
  PoissonProblem<2> p;
  p.points = jittered_lattice<2>(V2::Zero(), h, I2(n + 1, n + 1), o.jitter, 1, false, false);
  p.mls.radius = o.radius * h;
  std::vector<double> exact;
  for (const V2& x : p.points) {
    const double u = std::sin(kPi * x[0]) * std::sin(kPi * x[1]);
    const bool b = x[0] == 0.0 || x[1] == 0.0 || x[0] == 1.0 || x[1] == 1.0;
    exact.push_back(u);
    p.boundary.push_back(b);
    p.boundary_value.push_back(b ? u : 0.0);
    p.rhs.push_back(-2.0 * kPi * kPi * u);
  }
  PoissonStats st;
  const std::vector<double> u = solve_poisson(p, o.solver, &st);
  return finish(u, exact, st, n, p.points.size());
}

// lap u = f with u = sin(2 pi x) cos(2 pi y), periodic unit box, mean fixed
// to the exact solution's mean over the points.
Level periodic(int n, const Options& o) {
  const double h = 1.0 / n;
  PoissonProblem<2> p;
  p.points = jittered_lattice<2>(V2::Zero(), h, I2(n, n), o.jitter, 2, true, true);
  p.mls.radius = o.radius * h;
  p.mls.periodic = true;
  std::vector<double> exact;
  for (const V2& x : p.points) {
    exact.push_back(std::sin(2 * kPi * x[0]) * std::cos(2 * kPi * x[1]));
    p.mean += exact.back() / double(p.points.size());
    p.rhs.push_back(-8.0 * kPi * kPi * exact.back());
  }
  PoissonStats st;
  const std::vector<double> u = solve_poisson(p, o.solver, &st);
  return finish(u, exact, st, n, p.points.size());
}

// Taylor-Green (divergence free) plus grad(sin(2 pi x) cos(4 pi y) / 2 pi).
Json projection(int n, const Options& o, double* error_out) {
  const double h = 1.0 / n;
  const std::vector<V2> pts = jittered_lattice<2>(V2::Zero(), h, I2(n, n), o.jitter, 3, true, true);
  std::array<std::vector<double>, 2> v, tg;
  for (const V2& x : pts) {
    const double sx = std::sin(2 * kPi * x[0]), cx = std::cos(2 * kPi * x[0]);
    const double sy = std::sin(2 * kPi * x[1]), cy = std::cos(2 * kPi * x[1]);
    tg[0].push_back(sx * cy);
    tg[1].push_back(-cx * sy);
    v[0].push_back(tg[0].back() + cx * std::cos(4 * kPi * x[1]));
    v[1].push_back(tg[1].back() - 2.0 * sx * std::sin(4 * kPi * x[1]));
  }
  MlsOperatorParams<2> mp;
  mp.radius = o.radius * h;
  mp.periodic = true;
  ProjectionStats st;
  const auto u = project_velocity<2>(pts, v, mp, o.solver, &st);
  double err = 0.0;
  for (int k = 0; k < 2; ++k)
    for (size_t i = 0; i < pts.size(); ++i) err = std::max(err, std::abs(u[k][i] - tg[k][i]));
  *error_out = err;
  return {{"n", n},
          {"points", pts.size()},
          {"velocity_error_max", err},
          {"divergence_rms_before", st.divergence_rms_before},
          {"divergence_rms_after", st.divergence_rms_after},
          {"divergence_reduction", st.divergence_rms_before / st.divergence_rms_after},
          {"assembly_seconds", st.poisson.assembly_seconds},
          {"solve_seconds", st.poisson.solve_seconds}};
}

template <class F>
Json study(const Options& o, F&& run) {
  Json levels = Json::array();
  std::vector<Level> ls;
  for (int m = 1; m <= 4; m *= 2) {
    ls.push_back(run(o.coarse * m, o));
    levels.push_back(ls.back().json);
  }
  Json orders_max = Json::array(), orders_rms = Json::array();
  for (size_t i = 0; i + 1 < ls.size(); ++i) {
    orders_max.push_back(std::log2(ls[i].error_max / ls[i + 1].error_max));
    orders_rms.push_back(std::log2(ls[i].error_rms / ls[i + 1].error_rms));
  }
  return {{"levels", levels}, {"order_max", orders_max}, {"order_rms", orders_rms}};
}

}  // namespace

int bench_poisson(int argc, char** argv) {
  Options o;
  Args args("pbls bench poisson",
            "The 2D MLS Poisson solve (thesis sec. 7.7.2, 7.7.4) on manufactured solutions, Dirichlet and "
            "periodic, at lattice spacings h = 1/n, 1/2n and 1/4n: errors, orders and timings; and the "
            "approximate projection of a perturbed periodic Taylor-Green vortex.");
  args.add_option("--coarse", "N", "points per unit length of the coarsest lattice, n")
      .integer(4, 256)
      .default_value(o.coarse);
  args.add_option("--jitter", "J", "interior points are moved by up to +-J h per axis")
      .number(0.0, 0.49)
      .default_value(o.jitter);
  args.add_option("--radius", "F", "kernel radius, in spacings h").number(1.5, 6.0).default_value(o.radius);
  args.add_option("--solver", "NAME", "sparselu (sparse LU factorisation) or bicgstab (iterative, relative "
                  "residual 1e-10)")
      .choices({"sparselu", "bicgstab"})
      .default_value("sparselu");
  args.add_option("--threads", "N", "threads").integer(1, 1024).default_text("all cores");
  args.add_flag("--json", "print the whole result as JSON (else the orders and the projection's divergence cut)");
  args.parse(argc, argv);
  o.coarse = int(args.integer("coarse"));
  o.jitter = args.number("jitter");
  o.radius = args.number("radius");
  const std::string solver = args.value("solver");
  if (solver == "bicgstab") o.solver.method = SolverParams::Method::BiCGSTAB;
  const int threads = int(args.get_int("threads").value_or(tbb::this_task_arena::max_concurrency()));
  tbb::global_control gc(tbb::global_control::max_allowed_parallelism, size_t(threads));

  const Json d = study(o, dirichlet), p = study(o, periodic);
  Json proj = Json::array();
  std::vector<double> perr;
  for (int m = 1; m <= 4; m *= 2) {
    double e = 0.0;
    proj.push_back(projection(o.coarse * m, o, &e));
    perr.push_back(e);
  }
  const Json j = {
      {"benchmark", "poisson"},
      {"method",
       {{"kernel_radius_over_h", o.radius},
        {"jitter_over_h", o.jitter},
        {"solver", solver},
        {"solver_tolerance", o.solver.method == SolverParams::Method::BiCGSTAB ? o.solver.tolerance : 0.0},
        {"threads", threads}}},
      {"dirichlet", {{"problem", "lap u = f, u = sin(pi x) sin(pi y), unit square"}, {"study", d}}},
      {"periodic", {{"problem", "lap u = f, u = sin(2 pi x) cos(2 pi y), periodic unit box, mean fixed"}, {"study", p}}},
      {"projection",
       {{"problem", "Taylor-Green + grad(sin(2 pi x) cos(4 pi y) / 2 pi), periodic unit box"},
        {"levels", proj},
        {"order_velocity_error", {std::log2(perr[0] / perr[1]), std::log2(perr[1] / perr[2])}}}},
  };
  if (args.flag("json")) {
    std::cout << j.dump(2) << "\n";
  } else {
    std::printf("Dirichlet orders (max): %.2f %.2f\n", double(d["order_max"][0]), double(d["order_max"][1]));
    std::printf("periodic orders (max):  %.2f %.2f\n", double(p["order_max"][0]), double(p["order_max"][1]));
    std::printf("projection divergence reduction at n = %d: %.3g\n", 4 * o.coarse,
                double(proj[2]["divergence_reduction"]));
  }
  return 0;
}

}  // namespace pbls::app
