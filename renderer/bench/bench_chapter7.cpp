// The thesis' chapter 7 boundary, projection and Poisson experiments, each
// printing one JSON object (docs/chapter7.md):
//   chapter7-walls    fig. 7.2: one gravity step in a 2D tank with walls by
//                     ghost points, pressure against rho g (H - y); then many
//                     steps and the growth of |u|;
//   chapter7-eigen    figs. 7.3, 7.4: the dense map u* -> u, its |lambda|
//                     sorted, for periodic, wall and two-phase domains, with
//                     and without the smoothing of u*;
//   chapter7-poisson  sec. 7.7.2: Dirichlet orders in 1D, 2D and 3D with the
//                     Dirichlet points outside the domain (sec. 7.7.4), and
//                     assembly and solve time per particle at 10^3, 10^4 and
//                     10^5 particles in 2D and 3D for each solver.
// With --plots DIR each writes its PNGs there (docs/images/chapter7/ holds
// the committed copies).
#include "render/bench/benchmarks.h"
#include "render/cli/args.h"
#include "render/imaging/plot.h"

#include "pbls/base/error.h"
#include "pbls/base/timing.h"
#include "pbls/fluids/projection.h"

#include <nlohmann/json.hpp>
#include <tbb/global_control.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <numbers>

namespace pbls::app {

namespace {

using Json = nlohmann::json;
using V2 = VecD<2>;
using I2 = Eigen::Matrix<int, 2, 1>;
using render::PlotAxes;
using render::PlotSeries;
constexpr double kPi = std::numbers::pi;
constexpr double kGravity = 9.81;
constexpr double kWater = 1000.0;  // kg m^-3
constexpr double kAir = 1.0;       // the thesis' air/water ratio is unstated; 1/1000 is the physical one

const render::Rgb kColors[] = {{0.0f, 0.35f, 0.75f}, {0.85f, 0.33f, 0.1f}, {0.1f, 0.6f, 0.2f},
                               {0.6f, 0.2f, 0.7f},   {0.0f, 0.0f, 0.0f},   {0.5f, 0.5f, 0.5f}};

std::string plot_dir(const Args& args) {
  const auto d = args.get("plots");
  if (!d) return {};
  std::filesystem::create_directories(*d);
  return *d;
}

std::vector<std::array<double, 2>> as_points(const std::vector<V2>& x) {
  std::vector<std::array<double, 2>> p;
  for (const V2& v : x) p.push_back({v[0], v[1]});
  return p;
}

std::vector<std::array<double, 2>> as_vectors(const std::array<std::vector<double>, 2>& u) {
  std::vector<std::array<double, 2>> p;
  for (size_t i = 0; i < u[0].size(); ++i) p.push_back({u[0][i], u[1][i]});
  return p;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

const char* rule_name(GhostVelocity r) { return r == GhostVelocity::Reflected ? "reflected" : "copied"; }

// ------------------------------------------------------------- walls ----

struct WallSetup {
  Tank tank;
  double radius = 0.0;
};

BoundaryDomain<2> tank_domain(const WallSetup& s, GhostVelocity rule, bool two_phase, const Shape<2>* water) {
  BoundaryDomain<2> d;
  d.mls.radius = s.radius;
  d.wall = s.tank.wall.get();
  d.dirichlet_points = s.tank.air;
  d.ghost_velocity = rule;
  d.density_inside = kWater;
  if (two_phase) {
    d.phase = water;
    d.density_outside = kAir;
  }
  return d;
}

// Hydrostatic pressure rho g (H - y) (single phase, water) or, with the
// interface at y = y_i, air above and water below.
double hydrostatic(const V2& x, double H, bool two_phase, double yi) {
  if (!two_phase) return kWater * kGravity * (H - x[1]);
  return x[1] >= yi ? kAir * kGravity * (H - x[1]) : kAir * kGravity * (H - yi) + kWater * kGravity * (yi - x[1]);
}

}  // namespace

int bench_chapter7_walls(int argc, char** argv) {
  Args args("pbls bench chapter7-walls",
            "Fig. 7.2's experiment (thesis sec. 7.7.5): water at rest in a 2D tank (walls by reflected ghost points, "
            "eq. 7.19-7.21; free surface held by Dirichlet points above it), one gravity step and the approximate "
            "projection: pressure against rho g (H - y) and the velocity left; then many steps and the growth of "
            "max |u|. Both ghost velocity rules, with and without the smoothing of u*.");
  args.add_option("--n", "N", "particles per side of the unit tank (chapter7-eigen uses the same tank)").integer(8, 64).default_value(20);
  args.add_option("--radius", "F", "kernel radius in spacings h").number(2.5, 5.0).default_value(3.0);
  args.add_option("--dt", "S", "time step, seconds").number(1e-5, 0.1).default_value(1e-3);
  args.add_option("--steps", "K", "steps of the growth experiment").integer(1, 100000).default_value(300);
  args.add_option("--plots", "DIR", "write the PNG figures into DIR").default_text("none");
  args.add_option("--threads", "N", "threads").integer(1, 1024).default_text("all cores");
  args.add_flag("--json", "print the whole result as JSON");
  args.parse(argc, argv);
  const int n = int(args.integer("n"));
  const double dt = args.number("dt");
  const int steps = int(args.integer("steps"));
  const int threads = int(args.get_int("threads").value_or(tbb::this_task_arena::max_concurrency()));
  tbb::global_control gc(tbb::global_control::max_allowed_parallelism, size_t(threads));
  const std::string plots = plot_dir(args);

  WallSetup s;
  s.radius = args.number("radius") / n;
  s.tank = make_tank(n, n, 1.0 / n, 0.3, 11, s.radius);
  const double H = s.tank.height, yi = 0.5 * H;
  const BoxShape<2> water(V2(0.5, 0.0), V2(10.0, yi));  // phase level set: phi < 0 below y_i
  const size_t np = s.tank.particles.size();

  // One step from rest, every variant.
  Json one = Json::array();
  for (const bool two : {false, true})
    for (const GhostVelocity rule : {GhostVelocity::Reflected, GhostVelocity::Copied})
      for (const bool smooth : {true, false}) {
        const BoundaryDomain<2> d = tank_domain(s, rule, two, &water);
        const auto t0 = Clock::now();
        const Projection<2> proj(s.tank.particles, d, dt, smooth);
        std::vector<double> air;
        for (const V2& x : s.tank.air) air.push_back(hydrostatic(x, H, two, yi));
        const std::array<std::vector<double>, 2> us{std::vector<double>(np, 0.0),
                                                    std::vector<double>(np, -kGravity * dt)};
        std::vector<double> p;
        const auto u = proj.apply(us, air, &p);
        const double secs = seconds_since(t0);
        double emax = 0.0, erms = 0.0, umax = 0.0, pref = 0.0;
        for (size_t i = 0; i < np; ++i) {
          const double e = p[i] - hydrostatic(s.tank.particles[i], H, two, yi);
          emax = std::max(emax, std::abs(e));
          erms += e * e;
          umax = std::max(umax, std::hypot(u[0][i], u[1][i]));
          pref = std::max(pref, hydrostatic(s.tank.particles[i], H, two, yi));
        }
        erms = std::sqrt(erms / double(np));
        one.push_back({{"phases", two ? 2 : 1},
                       {"ghost_velocity", rule_name(rule)},
                       {"smoothing", smooth},
                       {"pressure_error_max_relative", emax / pref},
                       {"pressure_error_rms_relative", erms / pref},
                       {"velocity_max_over_g_dt", umax / (kGravity * dt)},
                       {"ghosts", proj.operators().ghosts.size()},
                       {"seconds", secs}});
        if (!plots.empty() && !two && smooth) {
          const std::string tag = rule_name(rule);
          const auto pts = as_points(s.tank.particles);
          PlotAxes a;
          a.width = a.height = 520;
          a.x_label = "x (m)";
          a.y_label = "y (m)";
          // Vector plots carry no title (their caption line holds the
          // largest arrow); docs/chapter7.md names each figure.
          a.title = " ";  // keeps the title line for the caption
          if (rule == GhostVelocity::Reflected) render::write_vector_field_png(plots + "/walls_ustar.png", a, pts, as_vectors(us));
          a.title = std::string("pressure (Pa), ghost velocity ") + tag;
          render::write_scalar_field_png(plots + "/walls_pressure_" + tag + ".png", a, pts, p, 5);
          std::array<std::vector<double>, 2> gp;
          // dt grad p / rho = u~ - u: what the projection subtracts.
          Eigen::VectorXd stacked(Eigen::Index(2 * np));
          for (int k = 0; k < 2; ++k)
            for (size_t i = 0; i < np; ++i) stacked[Eigen::Index(size_t(k) * np + i)] = us[size_t(k)][i];
          const Eigen::VectorXd ust = proj.operators().smooth * stacked;
          for (int k = 0; k < 2; ++k)
            for (size_t i = 0; i < np; ++i) gp[size_t(k)].push_back(ust[Eigen::Index(size_t(k) * np + i)] - u[size_t(k)][i]);
          a.title = " ";  // keeps the title line for the caption
          render::write_vector_field_png(plots + "/walls_gradp_" + tag + ".png", a, pts, as_vectors(gp));
          a.title = " ";  // keeps the title line for the caption
          render::write_vector_field_png(plots + "/walls_u_" + tag + ".png", a, pts, as_vectors(u));
        }
      }

  // Many steps: u* = u + g dt, u = P u*, x += u dt, single phase.
  Json growth = Json::array();
  std::vector<PlotSeries> series;
  int color = 0;
  for (const GhostVelocity rule : {GhostVelocity::Reflected, GhostVelocity::Copied})
    for (const bool smooth : {true, false}) {
      std::vector<V2> x = s.tank.particles;
      std::array<std::vector<double>, 2> u{std::vector<double>(np, 0.0), std::vector<double>(np, 0.0)};
      std::vector<double> umax_steps, step_seconds;
      std::string stopped;
      std::vector<double> air;
      for (const V2& a : s.tank.air) air.push_back(hydrostatic(a, H, false, yi));
      for (int k = 0; k < steps; ++k) {
        try {
          const auto t0 = Clock::now();
          for (size_t i = 0; i < np; ++i) u[1][i] -= kGravity * dt;
          const Projection<2> proj(x, tank_domain(s, rule, false, &water), dt, smooth);
          u = proj.apply(u, air);
          step_seconds.push_back(seconds_since(t0));
        } catch (const Error& e) {
          stopped = "step " + std::to_string(k) + ": " + e.what();
          break;
        }
        double m = 0.0;
        for (size_t i = 0; i < np; ++i) {
          x[i] += dt * V2(u[0][i], u[1][i]);
          m = std::max(m, std::hypot(u[0][i], u[1][i]));
        }
        umax_steps.push_back(m);
        if (!std::isfinite(m) || m > 1e3) {
          stopped = "step " + std::to_string(k) + ": max |u| = " + std::to_string(m) + " m/s";
          break;
        }
      }
      Json at = Json::object();
      for (int k : {1, 10, 30, 100, 300, 1000, 3000, 10000})
        if (k <= int(umax_steps.size())) at[std::to_string(k)] = umax_steps[size_t(k - 1)];
      growth.push_back({{"ghost_velocity", rule_name(rule)},
                        {"smoothing", smooth},
                        {"steps_run", umax_steps.size()},
                        {"stopped", stopped.empty() ? Json(nullptr) : Json(stopped)},
                        {"max_speed_at_step", at},
                        {"max_speed_final", umax_steps.empty() ? 0.0 : umax_steps.back()},
                        {"median_step_seconds", median(step_seconds)}});
      std::vector<double> ks, vs;
      for (size_t k = 0; k < umax_steps.size(); ++k) {
        ks.push_back(double(k + 1));
        vs.push_back(std::max(umax_steps[k], 1e-18));
      }
      series.push_back(render::plot_series(ks, vs, kColors[color++], PlotSeries::Style::Line,
                                           std::string(rule_name(rule)) + (smooth ? ", smoothed" : ", unsmoothed")));
    }
  if (!plots.empty()) {
    PlotAxes a;
    a.title = "max |u| over steps, water at rest in a tank";
    a.x_label = "step";
    a.y_label = "max |u| (m/s)";
    a.log_y = true;
    render::write_plot_png(plots + "/walls_growth.png", a, series);
  }

  const Json j = {{"benchmark", "chapter7-walls"},
                  {"setup",
                   {{"particles", np},
                    {"dirichlet_points", s.tank.air.size()},
                    {"tank", "unit square, walls at x = 0, 1 and y = 0, free surface y = 1"},
                    {"spacing", 1.0 / n},
                    {"kernel_radius_over_h", args.number("radius")},
                    {"jitter_over_h", 0.3},
                    {"dt", dt},
                    {"density_water", kWater},
                    {"density_air", kAir},
                    {"two_phase_interface_y", yi},
                    {"dirichlet_values", "hydrostatic pressure continued above the surface"},
                    {"threads", threads}}},
                  {"one_step", one},
                  {"growth", growth}};
  if (args.flag("json")) {
    std::cout << j.dump(2) << "\n";
  } else {
    for (const auto& o : one)
      std::printf("%d phase(s), %s, smoothing %d: pressure error %.3g of rho g H, |u| %.3g of g dt\n",
                  int(o["phases"]), std::string(o["ghost_velocity"]).c_str(), int(bool(o["smoothing"])),
                  double(o["pressure_error_max_relative"]), double(o["velocity_max_over_g_dt"]));
  }
  return 0;
}

// ------------------------------------------------------------- eigen ----

namespace {

struct EigenCase {
  std::string name;
  std::vector<V2> x;
  BoundaryDomain<2> domain;
  // Distance to what the case is about (the wall, the interface) per
  // particle, to say where the worst mode lives.
  std::function<double(const V2&)> feature_distance;
};

}  // namespace

int bench_chapter7_eigen(int argc, char** argv) {
  Args args("pbls bench chapter7-eigen",
            "Figs. 7.3 and 7.4 (thesis sec. 7.7.5): the dense 2N x 2N map u* -> projected u, its eigenvalues "
            "(Eigen's EigenSolver) sorted by |lambda|, for a periodic box, a tank with walls (both ghost velocity "
            "rules) and two phases (periodic slab and tank), with and without the smoothing of u*; the spectral "
            "radius, the growing modes and where the worst one lives.");
  args.add_option("--n", "N", "particles per side (N = n^2)").integer(8, 40).default_value(20);
  args.add_option("--radius", "F", "kernel radius in spacings h").number(2.5, 5.0).default_value(3.0);
  args.add_option("--plots", "DIR", "write the PNG figures into DIR").default_text("none");
  args.add_option("--threads", "N", "threads").integer(1, 1024).default_text("all cores");
  args.add_flag("--json", "print the whole result as JSON");
  args.parse(argc, argv);
  const int n = int(args.integer("n"));
  const double R = args.number("radius") / n;
  const int threads = int(args.get_int("threads").value_or(tbb::this_task_arena::max_concurrency()));
  tbb::global_control gc(tbb::global_control::max_allowed_parallelism, size_t(threads));
  const std::string plots = plot_dir(args);

  const Tank tank = make_tank(n, n, 1.0 / n, 0.3, 11, R);
  const std::vector<V2> periodic_x = jittered_lattice<2>(V2::Zero(), 1.0 / n, I2(n, n), 0.3, 5, true, true);
  const BoxShape<2> slab(V2(0.5, 0.5), V2(10.0, 0.25));   // water where |y - 1/2| < 1/4
  const BoxShape<2> lower(V2(0.5, 0.0), V2(10.0, 0.5));  // water below y = 1/2
  auto wall_distance = [&](const V2& x) { return -tank.wall->sdf(x); };

  std::vector<EigenCase> cases;
  {
    EigenCase c{"periodic", periodic_x, {}, nullptr};
    c.domain.mls.radius = R;
    c.domain.mls.periodic = true;
    cases.push_back(c);
  }
  for (const GhostVelocity rule : {GhostVelocity::Reflected, GhostVelocity::Copied}) {
    EigenCase c{std::string("walls_") + rule_name(rule), tank.particles, {}, wall_distance};
    c.domain.mls.radius = R;
    c.domain.wall = tank.wall.get();
    c.domain.dirichlet_points = tank.air;
    c.domain.ghost_velocity = rule;
    cases.push_back(c);
  }
  {
    EigenCase c{"two_phase_periodic", periodic_x, {}, [&](const V2& x) { return std::abs(slab.sdf(x)); }};
    c.domain.mls.radius = R;
    c.domain.mls.periodic = true;
    c.domain.phase = &slab;
    c.domain.density_inside = kWater;
    c.domain.density_outside = kAir;
    cases.push_back(c);
  }
  {
    EigenCase c{"two_phase_walls_copied", tank.particles, {}, [&](const V2& x) { return std::abs(lower.sdf(x)); }};
    c.domain.mls.radius = R;
    c.domain.wall = tank.wall.get();
    c.domain.dirichlet_points = tank.air;
    c.domain.ghost_velocity = GhostVelocity::Copied;
    c.domain.phase = &lower;
    c.domain.density_inside = kWater;
    c.domain.density_outside = kAir;
    cases.push_back(c);
  }

  Json out = Json::array();
  std::vector<PlotSeries> sorted_plot;
  for (size_t ci = 0; ci < cases.size(); ++ci) {
    const EigenCase& c = cases[ci];
    for (const bool smooth : {true, false}) {
      const auto t0 = Clock::now();
      const Projection<2> proj(c.x, c.domain, 1.0, smooth);
      const Eigen::MatrixXd m = proj.matrix();
      const double assemble = seconds_since(t0);
      const auto t1 = Clock::now();
      const Spectrum sp = spectrum(m);
      const double eig = seconds_since(t1);
      const size_t np = c.x.size();
      // Where the worst mode lives: its kinetic energy within one kernel
      // radius of the wall / interface, against that layer's share of the
      // particles.
      double e_layer = 0.0, e_total = 0.0;
      size_t in_layer = 0;
      std::array<std::vector<double>, 2> mode;
      for (size_t i = 0; i < np; ++i) {
        const double vx = sp.worst_mode[Eigen::Index(i)], vy = sp.worst_mode[Eigen::Index(np + i)];
        mode[0].push_back(vx);
        mode[1].push_back(vy);
        const double e = vx * vx + vy * vy;
        e_total += e;
        if (c.feature_distance && c.feature_distance(c.x[i]) < R) {
          e_layer += e;
          ++in_layer;
        }
      }
      Json top = Json::array();
      for (size_t k = 0; k < std::min<size_t>(8, sp.eigenvalues.size()); ++k)
        top.push_back({sp.eigenvalues[k].real(), sp.eigenvalues[k].imag()});
      size_t unit = 0, zero = 0;
      for (const auto& l : sp.eigenvalues) {
        if (std::abs(std::abs(l) - 1.0) < 1e-3) ++unit;
        if (std::abs(l) < 1e-3) ++zero;
      }
      Json r = {{"case", c.name},
                {"smoothing", smooth},
                {"particles", np},
                {"matrix_size", m.rows()},
                {"spectral_radius", sp.spectral_radius()},
                {"growing_modes", sp.growing(1e-9)},
                {"growing_modes_above_1e-3", sp.growing(1e-3)},
                {"modes_near_1", unit},
                {"modes_near_0", zero},
                {"largest_eigenvalues", top},
                {"assembly_seconds", assemble},
                {"eigen_seconds", eig}};
      if (c.feature_distance) {
        r["worst_mode_energy_in_layer"] = e_layer / e_total;
        r["layer_particle_share"] = double(in_layer) / double(np);
        r["layer"] = c.name.rfind("two_phase", 0) == 0 ? "within R of the interface" : "within R of a wall";
      }
      out.push_back(r);
      if (!plots.empty()) {
        std::vector<double> k, v;
        for (size_t i = 0; i < sp.eigenvalues.size(); ++i) {
          k.push_back(double(i + 1));
          v.push_back(std::max(std::abs(sp.eigenvalues[i]), 1e-16));
        }
        sorted_plot.push_back(render::plot_series(k, v, kColors[ci % 6],
                                                  smooth ? PlotSeries::Style::Line : PlotSeries::Style::Points,
                                                  c.name + (smooth ? ", smoothed" : ", unsmoothed")));
        PlotAxes a;
        a.width = a.height = 520;
        // A blank title: the caption at the top right (the largest arrow)
        // takes that line; docs/chapter7.md names each figure.
        a.title = " ";
        a.x_label = "x";
        a.y_label = "y";
        render::write_vector_field_png(plots + "/mode_" + c.name + (smooth ? "_smoothed" : "_unsmoothed") + ".png", a,
                                       as_points(c.x), as_vectors(mode));
      }
    }
  }
  if (!plots.empty()) {
    // Fig. 7.4 (periodic) and fig. 7.3 (walls, two phases): |lambda| sorted.
    auto write = [&](const std::string& file, const std::string& title, const std::vector<std::string>& names) {
      std::vector<PlotSeries> s;
      for (const auto& ps : sorted_plot)
        for (const auto& nm : names)
          if (ps.label.rfind(nm + ",", 0) == 0) s.push_back(ps);
      PlotAxes a;
      a.title = title;
      a.x_label = "mode (sorted by |lambda|)";
      a.y_label = "|lambda|";
      a.log_y = true;
      a.y_min = 1e-4;
      a.y_max = 10.0;
      for (auto& ps : s)
        for (auto& y : ps.y) y = std::clamp(y, 1e-4, 10.0);
      render::write_plot_png(plots + "/" + file, a, s);
    };
    write("eigen_periodic.png", "fig. 7.4: |lambda| of the periodic projection", {"periodic"});
    write("eigen_walls.png", "fig. 7.3: |lambda| with walls (ghost points)", {"walls_reflected", "walls_copied"});
    write("eigen_two_phase.png", "|lambda| with two phases (1000:1)", {"two_phase_periodic", "two_phase_walls_copied"});
  }
  const Json j = {{"benchmark", "chapter7-eigen"},
                  {"setup",
                   {{"n", n},
                    {"kernel_radius_over_h", args.number("radius")},
                    {"jitter_over_h", 0.3},
                    {"densities", {kWater, kAir}},
                    {"dt", 1.0},
                    {"note", "the map u* -> u does not depend on dt (p scales with 1/dt)"},
                    {"threads", threads}}},
                  {"cases", out}};
  if (args.flag("json")) {
    std::cout << j.dump(2) << "\n";
  } else {
    for (const auto& r : out)
      std::printf("%-24s smoothing %d: spectral radius %.6f, %d growing\n", std::string(r["case"]).c_str(),
                  int(bool(r["smoothing"])), double(r["spectral_radius"]), int(r["growing_modes"]));
  }
  return 0;
}

// ----------------------------------------------------------- poisson ----

namespace {

// lap u = f on [0, 1]^D, u = prod sin(pi x_k) + x_0 (not zero on the
// boundary), particles on the jittered cell centres, Dirichlet points on
// the continued lattice outside the domain (ceil(R / h) + 1 layers) holding
// the exact u there (sec. 7.7.4: "placing particles outside the domain").
template <int D>
Json dirichlet_outside(int n, double radius_h, const SolverParams& solver, double* err_out) {
  const double h = 1.0 / n;
  const int L = int(std::ceil(radius_h)) + 1;
  auto u = [](const VecD<D>& x) {
    double v = 1.0;
    for (int k = 0; k < D; ++k) v *= std::sin(kPi * x[k]);
    return v + x[0];
  };
  auto lap = [&](const VecD<D>& x) { return -double(D) * kPi * kPi * (u(x) - x[0]); };
  PoissonProblem<D> p;
  p.points = jittered_lattice<D>(VecD<D>::Constant(0.5 * h), h, Eigen::Matrix<int, D, 1>::Constant(n), 0.3, 17, true,
                                 false);
  const size_t np = p.points.size();
  for (const auto& x : p.points) {
    p.rhs.push_back(lap(x));
    p.boundary.push_back(false);
    p.boundary_value.push_back(0.0);
  }
  const int m = n + 2 * L;
  size_t total = 1;
  for (int k = 0; k < D; ++k) total *= size_t(m);
  for (size_t l = 0; l < total; ++l) {
    size_t r = l;
    VecD<D> x;
    bool inside = true;
    for (int k = 0; k < D; ++k) {
      const int i = int(r % size_t(m)) - L;
      r /= size_t(m);
      inside &= i >= 0 && i < n;
      x[k] = (i + 0.5) * h;
    }
    if (inside) continue;
    p.points.push_back(x);
    p.rhs.push_back(0.0);
    p.boundary.push_back(true);
    p.boundary_value.push_back(u(x));
  }
  p.mls.radius = radius_h * h;
  PoissonStats st;
  const std::vector<double> s = solve_poisson(p, solver, &st);
  double e = 0.0;
  for (size_t i = 0; i < np; ++i) e = std::max(e, std::abs(s[i] - u(p.points[i])));
  *err_out = e;
  return {{"n", n},
          {"particles", np},
          {"dirichlet_points", p.points.size() - np},
          {"error_max", e},
          {"assembly_seconds", st.assembly_seconds},
          {"solve_seconds", st.solve_seconds},
          {"assembly_seconds_per_particle", st.assembly_seconds / double(np)},
          {"solve_seconds_per_particle", st.solve_seconds / double(np)},
          {"iterations", st.iterations},
          {"relative_residual", st.residual},
          {"max_neighbors", st.max_neighbors},
          {"nonzeros", st.nonzeros}};
}

const char* solver_name(SolverParams::Method m) {
  switch (m) {
    case SolverParams::Method::SparseLU: return "SparseLU (COLAMD)";
    case SolverParams::Method::BiCGSTAB: return "BiCGSTAB + ILUT";
    case SolverParams::Method::BiCGSTABJacobi: return "BiCGSTAB + Jacobi";
  }
  return "?";
}

template <int D>
Json orders(const std::vector<int>& ns, double radius_h, const SolverParams& solver) {
  Json levels = Json::array(), ord = Json::array();
  std::vector<double> e(ns.size());
  for (size_t i = 0; i < ns.size(); ++i) levels.push_back(dirichlet_outside<D>(ns[i], radius_h, solver, &e[i]));
  for (size_t i = 0; i + 1 < ns.size(); ++i) ord.push_back(std::log(e[i] / e[i + 1]) / std::log(double(ns[i + 1]) / ns[i]));
  return {{"dimension", D},
          {"solver", solver_name(solver.method)},
          {"kernel_radius_over_h", radius_h},
          {"levels", levels},
          {"order_max", ord}};
}

template <int D>
Json timings(const std::vector<int>& ns, double radius_h, size_t lu_limit, size_t ilut_limit) {
  Json out = Json::array();
  for (const int n : ns) {
    size_t np = 1;
    for (int k = 0; k < D; ++k) np *= size_t(n);
    for (const auto method :
         {SolverParams::Method::SparseLU, SolverParams::Method::BiCGSTAB, SolverParams::Method::BiCGSTABJacobi}) {
      Json r = {{"dimension", D}, {"solver", solver_name(method)}, {"particles", np}};
      if ((method == SolverParams::Method::SparseLU && np > lu_limit) ||
          (method == SolverParams::Method::BiCGSTAB && np > ilut_limit)) {
        r["skipped"] = "above --lu-limit / --ilut-limit (time and memory of the factorisation)";
        out.push_back(r);
        continue;
      }
      SolverParams s;
      s.method = method;
      s.tolerance = 1e-10;
      s.max_iterations = 20000;
      double e = 0.0;
      try {
        r.update(dirichlet_outside<D>(n, radius_h, s, &e));
      } catch (const Error& ex) {
        r["failed"] = ex.what();
      }
      out.push_back(r);
    }
  }
  return out;
}

}  // namespace

int bench_chapter7_poisson(int argc, char** argv) {
  Args args("pbls bench chapter7-poisson",
            "The MLS Poisson solve of sec. 7.7.2 with Dirichlet points outside the domain (sec. 7.7.4): max-error "
            "orders in 1D, 2D and 3D, and assembly and solve seconds per particle at about 10^3, 10^4 and 10^5 "
            "particles in 2D and 3D for SparseLU, BiCGSTAB + ILUT and BiCGSTAB + Jacobi (the MLS Laplacian is not "
            "symmetric, so conjugate gradients do not apply).");
  args.add_option("--radius", "F", "kernel radius in spacings h").number(2.0, 5.0).default_value(3.0);
  args.add_option("--max-points", "N", "largest timing problem").integer(1000, 1000000).default_value(100000);
  args.add_option("--lu-limit", "N", "largest 3D problem given to SparseLU").integer(0, 1000000).default_value(20000);
  args.add_option("--ilut-limit", "N", "largest 3D problem given to BiCGSTAB + ILUT")
      .integer(0, 1000000)
      .default_value(20000);
  args.add_option("--plots", "DIR", "write the PNG figures into DIR").default_text("none");
  args.add_option("--threads", "N", "threads").integer(1, 1024).default_text("all cores");
  args.add_flag("--json", "print the whole result as JSON");
  args.parse(argc, argv);
  const double rh = args.number("radius");
  const size_t maxp = size_t(args.integer("max-points"));
  const int threads = int(args.get_int("threads").value_or(tbb::this_task_arena::max_concurrency()));
  tbb::global_control gc(tbb::global_control::max_allowed_parallelism, size_t(threads));
  const std::string plots = plot_dir(args);

  SolverParams lu;
  SolverParams jac;
  jac.method = SolverParams::Method::BiCGSTABJacobi;
  jac.tolerance = 1e-12;
  jac.max_iterations = 20000;
  // 1D: 3 h holds 6 or 7 jittered points, at the quadratic's minimum of 6
  // (2 Q); 4 h gives a margin.
  const Json o1 = orders<1>({32, 64, 128, 256}, std::max(rh, 4.0), lu);
  const Json o2 = orders<2>({16, 32, 64}, rh, lu);
  const Json o3 = orders<3>({8, 12, 16, 24}, rh, jac);

  std::vector<int> n2, n3;
  for (int n : {32, 100, 316})
    if (size_t(n) * size_t(n) <= maxp) n2.push_back(n);
  for (int n : {10, 22, 46})
    if (size_t(n) * size_t(n) * size_t(n) <= maxp) n3.push_back(n);
  const Json t2 = timings<2>(n2, rh, 1000000, 1000000);
  const Json t3 = timings<3>(n3, rh, size_t(args.integer("lu-limit")), size_t(args.integer("ilut-limit")));

  if (!plots.empty()) {
    std::vector<PlotSeries> s;
    int c = 0;
    for (const Json* o : {&o1, &o2, &o3}) {
      std::vector<double> h, e;
      for (const auto& l : (*o)["levels"]) {
        h.push_back(1.0 / double(l["n"]));
        e.push_back(double(l["error_max"]));
      }
      s.push_back(render::plot_series(h, e, kColors[c], PlotSeries::Style::Line,
                                      std::to_string(int((*o)["dimension"])) + "D"));
      // Reference slope 2 through the coarsest point.
      std::vector<double> r;
      for (double hh : h) r.push_back(e[0] * (hh / h[0]) * (hh / h[0]));
      s.push_back(render::plot_series(h, r, kColors[c++], PlotSeries::Style::Points, ""));
    }
    PlotAxes a;
    a.title = "MLS Poisson, Dirichlet points outside: max error (dots: slope 2)";
    a.x_label = "h";
    a.y_label = "max error";
    a.log_y = true;
    render::write_plot_png(plots + "/poisson_orders.png", a, s);
  }
  const Json j = {{"benchmark", "chapter7-poisson"},
                  {"problem", "lap u = f on [0,1]^D, u = prod sin(pi x_k) + x_0, Dirichlet points outside"},
                  {"setup", {{"kernel_radius_over_h", rh}, {"jitter_over_h", 0.3}, {"threads", threads}}},
                  {"orders", {o1, o2, o3}},
                  {"timings_2d", t2},
                  {"timings_3d", t3}};
  if (args.flag("json")) {
    std::cout << j.dump(2) << "\n";
  } else {
    for (const Json* o : {&o1, &o2, &o3}) std::printf("%dD orders: %s\n", int((*o)["dimension"]), (*o)["order_max"].dump().c_str());
  }
  return 0;
}

}  // namespace pbls::app
