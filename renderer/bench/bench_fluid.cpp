// pbls bench fluid-*: the incompressible particle fluid (fluid_solver.h,
// docs/fluids.md sec. 5 and 6). Each prints one JSON object.
//   fluid-taylor-green  energy decay vs exp(-4 nu k^2 t), orders in h and dt
//   fluid-tank          hydrostatic tank at rest for 10 s (2D)
//   fluid-dam-break     Martin and Moyce (1952) surge front, 2D and 3D
//   fluid-speed         particle-steps/s per thread and the stage shares,
//                       3D periodic box, 1e4 to 1e5 particles
// A run the solver aborts (a non-finite particle) is reported with the
// solver's message and "failed": true, never hidden.
#include "render/bench/benchmarks.h"
#include "render/cli/args.h"

#include "pbls/base/error.h"
#include "pbls/base/timing.h"
#include "pbls/fluids/fluid_validation.h"

#include <nlohmann/json.hpp>
#include <tbb/global_control.h>
#include <tbb/task_arena.h>

#include <cmath>
#include <iostream>
#include <random>

namespace pbls::app {

namespace {

using Json = nlohmann::json;

Json stats_json(const FluidStats& s) {
  return {{"steps", s.steps},
          {"pressure_iterations", s.iterations},
          {"seconds_total", s.seconds_total},
          {"seconds_neighbors", s.seconds_neighbors},
          {"seconds_assembly", s.seconds_assembly},
          {"seconds_solve", s.seconds_solve}};
}

double order(double e_coarse, double e_fine) { return std::log2(e_coarse / e_fine); }

}  // namespace

int bench_fluid_taylor_green(int argc, char** argv) {
  Args args("pbls bench fluid-taylor-green",
            "2D Taylor-Green vortex, periodic unit square, Re = 100, t = 0.2: E/E0 against exp(-4 nu k^2 t), "
            "observed order in h (16, 32, 64 per side) and in dt (fixed dt, halved twice at 64 per side).");
  args.add_option("--threads", "N", "threads").integer(1, 1024).default_text("all cores");
  args.add_flag("--json", "print JSON (always JSON)");
  args.parse(argc, argv);
  tbb::global_control gc(tbb::global_control::max_allowed_parallelism,
                         size_t(args.get_int("threads").value_or(tbb::this_task_arena::max_concurrency())));
  Json out = {{"benchmark", "fluid-taylor-green"}, {"reynolds", 100}, {"end_time", 0.2}};
  Json h_runs = Json::array();
  std::vector<double> eh;
  for (int cells : {16, 32, 64}) {
    const TaylorGreenResult r = run_taylor_green(cells, 100.0, 0.2);
    eh.push_back(r.max_rel_error);
    h_runs.push_back({{"cells", cells}, {"particles", r.particles}, {"dt", r.dt},
                      {"max_rel_error", r.max_rel_error}, {"energy_ratio_end", r.energy_ratio.back()},
                      {"exact_ratio_end", r.exact_ratio.back()}, {"stats", stats_json(r.stats)}});
  }
  out["h_runs"] = h_runs;
  out["h_orders"] = {order(eh[0], eh[1]), order(eh[1], eh[2])};
  Json dt_runs = Json::array();
  std::vector<double> et;
  for (double dt : {4e-3, 2e-3, 1e-3}) {
    const TaylorGreenResult r = run_taylor_green(64, 100.0, 0.2, dt);
    et.push_back(r.max_rel_error);
    dt_runs.push_back({{"cells", 64}, {"dt", dt}, {"max_rel_error", r.max_rel_error}});
  }
  out["dt_runs"] = dt_runs;
  out["dt_orders"] = {order(et[0], et[1]), order(et[1], et[2])};
  std::cout << out.dump(2) << "\n";
  return 0;
}

int bench_fluid_tank(int argc, char** argv) {
  Args args("pbls bench fluid-tank",
            "2D hydrostatic tank at rest, H = 1 m, 10 s: pressure vs rho g depth, RMS speed / sqrt(g H).");
  args.add_option("--cells", "N", "layers of fluid (spacing H / N)").integer(4, 200).default_value(20);
  args.add_option("--end-time", "T", "simulated seconds").number(0.1, 100.0).default_value(10.0);
  args.add_option("--threads", "N", "threads").integer(1, 1024).default_text("all cores");
  args.add_flag("--json", "print JSON (always JSON)");
  args.parse(argc, argv);
  tbb::global_control gc(tbb::global_control::max_allowed_parallelism,
                         size_t(args.get_int("threads").value_or(tbb::this_task_arena::max_concurrency())));
  const int cells = int(args.integer("cells"));
  Json out = {{"benchmark", "fluid-tank"}, {"cells", cells}, {"end_time", args.number("end-time")}};
  try {
    const HydrostaticResult r = run_hydrostatic_tank<2>(1.0, cells, args.number("end-time"));
    out["failed"] = false;
    out["particles"] = r.particles;
    out["pressure_rel_rms"] = r.pressure_rel_rms;
    out["pressure_rel_rms_interior"] = r.pressure_rel_rms_interior;
    out["rms_velocity_ratio_max"] = r.rms_velocity_ratio_max;
    out["rms_velocity_ratio_end"] = r.rms_velocity_ratio_end;
    out["stats"] = stats_json(r.stats);
  } catch (const Error& e) {
    out["failed"] = true;
    out["error"] = e.what();
  }
  std::cout << out.dump(2) << "\n";
  return 0;
}

int bench_fluid_dam_break(int argc, char** argv) {
  Args args("pbls bench fluid-dam-break",
            "Martin and Moyce (1952): a = 0.05715 m column of height 2a, front Z = z / a at the experiment's T; "
            "2D at a/20, a/40, a/80 and 3D (0.5 a deep) at a/16.");
  args.add_option("--threads", "N", "threads").integer(1, 1024).default_text("all cores");
  args.add_flag("--json", "print JSON (always JSON)");
  args.parse(argc, argv);
  tbb::global_control gc(tbb::global_control::max_allowed_parallelism,
                         size_t(args.get_int("threads").value_or(tbb::this_task_arena::max_concurrency())));
  const double a = 0.05715;
  Json runs = Json::array();
  auto one = [&](int dim, int cells) {
    Json j = {{"dimension", dim}, {"cells_per_a", cells}};
    try {
      const DamBreakResult r = dim == 2 ? run_dam_break<2>(a, cells) : run_dam_break<3>(a, cells);
      j["failed"] = false;
      j["particles"] = r.particles;
      j["T"] = r.T;
      j["Z"] = r.Z;
      j["Z_experiment"] = r.Z_experiment;
      j["max_rel_diff"] = r.max_rel_diff;
      j["particle_steps_per_second"] = double(r.particles) * double(r.stats.steps) / r.stats.seconds_total;
      j["stats"] = stats_json(r.stats);
    } catch (const Error& e) {
      j["failed"] = true;
      j["error"] = e.what();
    }
    runs.push_back(j);
  };
  for (int c : {20, 40, 80}) one(2, c);
  one(3, 16);
  std::cout << Json{{"benchmark", "fluid-dam-break"}, {"a", a}, {"runs", runs}}.dump(2) << "\n";
  return 0;
}

int bench_fluid_speed(int argc, char** argv) {
  Args args("pbls bench fluid-speed",
            "Cost per step on one thread: a 3D periodic box with a smooth random velocity, 1e4 to 1e5 particles, "
            "the stage shares from FluidStats.");
  args.add_option("--steps", "N", "steps per size").integer(1, 1000).default_value(10);
  args.add_flag("--json", "print JSON (always JSON)");
  args.parse(argc, argv);
  tbb::global_control gc(tbb::global_control::max_allowed_parallelism, 1);
  Json runs = Json::array();
  for (int cells : {22, 32, 46}) {  // 10648, 32768, 97336 particles
    FluidParams<3> p;
    p.periodic = true;
    p.spacing = 1.0 / cells;
    p.viscosity = 1e-3;
    const auto pos = sample_fluid_region<3>(p, [](const VecD<3>&) { return true; });
    std::vector<VecD<3>> vel(pos.size());
    for (size_t i = 0; i < pos.size(); ++i) {
      const VecD<3>& x = pos[i];
      const double k = 2.0 * 3.141592653589793;
      vel[i] = VecD<3>(std::sin(k * x[0]) * std::cos(k * x[1]), -std::cos(k * x[0]) * std::sin(k * x[1]),
                       0.1 * std::sin(k * x[2]));
    }
    FluidSolver<3> s(p, pos);
    s.restore(0.0, pos, vel);
    const int steps = int(args.integer("steps"));
    const double dt = 0.25 * p.spacing / 1.0;
    s.advance_to(steps * dt);
    const FluidStats& st = s.stats();
    runs.push_back({{"particles", pos.size()},
                    {"steps", st.steps},
                    {"seconds_per_step", st.seconds_total / double(st.steps)},
                    {"particle_steps_per_second_per_thread", double(pos.size()) * double(st.steps) / st.seconds_total},
                    {"share_neighbors", st.seconds_neighbors / st.seconds_total},
                    {"share_assembly", st.seconds_assembly / st.seconds_total},
                    {"share_solve", st.seconds_solve / st.seconds_total},
                    {"mean_pressure_iterations", double(st.iterations) / double(st.steps)}});
  }
  std::cout << Json{{"benchmark", "fluid-speed"}, {"threads", 1}, {"runs", runs}}.dump(2) << "\n";
  return 0;
}

}  // namespace pbls::app
