// pbls bench fluid-*: the particle fluid (fluid_solver.h,
// docs/fluids.md sec. 5 and 6). Each prints one JSON object.
//   fluid-taylor-green  energy decay vs exp(-4 nu k^2 t), orders in h and dt
//   fluid-tank          hydrostatic tank at rest for 10 s (2D)
//   fluid-dam-break     Martin and Moyce (1952) surge front, 2D and 3D;
//                       --blender adds Blender's Mantaflow on the same 3D
//                       problem (tests/fluids/blender_dam_break.py)
//   fluid-speed         particle-steps/s per thread and the stage shares,
//                       3D dam break, 1e4 to 1e5 particles
// The walls and free surface run the weakly compressible solver, the
// periodic box the projection (docs/fluids.md sec. 3).
// A run the solver aborts (a non-finite particle) is reported with the
// solver's message and "failed": true, never hidden.
#include "render/bench/benchmarks.h"
#include "render/cli/args.h"
#include "bench_process.h"

#include "pbls/base/error.h"
#include "pbls/base/timing.h"
#include "pbls/fluids/fluid_validation.h"

#include <nlohmann/json.hpp>
#include <tbb/global_control.h>
#include <tbb/task_arena.h>

#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <sstream>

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
            "2D Taylor-Green vortex, periodic unit square, Re = 100, t = 0.2: E/E0 against exp(-4 nu k^2 t). "
            "Order in h: 16, 32, 64 per side (--finest 128 adds 128^2, some minutes more), each at dt and dt/2 "
            "(dt = 5e-4), the time error removed by Richardson (2 E(dt/2) - E(dt)). Order in dt: 64 per side at "
            "dt = 2e-3 ... 2.5e-4, by self-convergence (successive differences, free of the spatial error).");
  args.add_option("--threads", "N", "threads").integer(1, 1024).default_text("all cores");
  args.add_option("--finest", "N", "finest resolution of the h study (16, 32, ... up to N)").integer(32, 256).default_value(64);
  args.add_option("--dt-cells", "N", "resolution of the dt study").integer(16, 256).default_value(64);
  args.add_flag("--json", "print JSON (always JSON)");
  args.parse(argc, argv);
  tbb::global_control gc(tbb::global_control::max_allowed_parallelism,
                         size_t(args.get_int("threads").value_or(tbb::this_task_arena::max_concurrency())));
  // dt_h = 5e-4 stays below the explicit viscosity's bound (0.125 h^2 /
  // nu / visc_scale) up to 128^2 (5.9e-4); run_taylor_green throws if not.
  const double end_time = 0.2, dt_h = 5e-4;
  Json out = {{"benchmark", "fluid-taylor-green"}, {"reynolds", 100}, {"end_time", end_time}};
  auto run_json = [](const TaylorGreenResult& r) {
    return Json{{"dt", r.dt}, {"steps", r.stats.steps}, {"energy_ratio_end", r.energy_ratio.back()},
                {"exact_ratio_end", r.exact_ratio.back()}, {"rel_error_end", r.rel_error_end},
                {"max_rel_error", r.max_rel_error}, {"seconds", r.seconds},
                {"mean_cg_iterations", double(r.stats.iterations) / double(std::max<size_t>(r.stats.steps, 1))}};
  };
  // A run the solver aborts is reported with its message ("failed") and
  // left out of the orders (null).
  Json h_runs = Json::array();
  std::vector<double> eh;
  for (int cells = 16; cells <= int(args.integer("finest")); cells *= 2) {
    try {
      TaylorGreenResult a, b;
      const double e = taylor_green_spatial_error(cells, 100.0, end_time, dt_h, &a, &b);
      eh.push_back(e);
      h_runs.push_back({{"cells", cells}, {"failed", false}, {"particles", a.particles},
                        {"spatial_rel_error", e}, {"runs", Json::array({run_json(a), run_json(b)})}});
    } catch (const Error& err) {
      eh.push_back(std::numeric_limits<double>::quiet_NaN());
      h_runs.push_back({{"cells", cells}, {"failed", true}, {"error", err.what()}});
    }
  }
  Json h_orders = Json::array();
  for (size_t k = 0; k + 1 < eh.size(); ++k)
    h_orders.push_back(std::isfinite(eh[k] + eh[k + 1]) ? Json(order(std::abs(eh[k]), std::abs(eh[k + 1])))
                                                         : Json(nullptr));
  out["h_runs"] = h_runs;
  out["h_orders"] = h_orders;
  const int dt_cells = int(args.integer("dt-cells"));
  Json dt_runs = Json::array();
  std::vector<double> E;
  for (double dt : {2e-3, 1e-3, 5e-4, 2.5e-4}) {
    try {
      const TaylorGreenResult r = run_taylor_green(dt_cells, 100.0, end_time, dt);
      E.push_back(r.energy_ratio.back());
      Json j = run_json(r);
      j["cells"] = dt_cells;
      j["failed"] = false;
      dt_runs.push_back(j);
    } catch (const Error& err) {
      E.push_back(std::numeric_limits<double>::quiet_NaN());
      dt_runs.push_back({{"cells", dt_cells}, {"dt", dt}, {"failed", true}, {"error", err.what()}});
    }
  }
  // log2 |E(4d) - E(2d)| / |E(2d) - E(d)| for successive triples.
  Json dt_orders = Json::array();
  for (size_t k = 0; k + 2 < E.size(); ++k)
    dt_orders.push_back(std::isfinite(E[k] + E[k + 1] + E[k + 2])
                            ? Json(order(std::abs(E[k] - E[k + 1]), std::abs(E[k + 1] - E[k + 2])))
                            : Json(nullptr));
  out["dt_runs"] = dt_runs;
  out["dt_orders_self_convergence"] = dt_orders;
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

namespace fs = std::filesystem;

// Blender's Mantaflow on the 3D problem (tests/fluids/blender_dam_break.py:
// the same column, tank and depth 0.5 a, the same T values and front
// readings), its JSON as the script wrote it; {"skipped": reason} when
// Blender or the script is missing, {"failed": ...} when the run fails.
Json mantaflow_dam_break(const std::string& blender_name, const std::string& script, const std::string& cells) {
  const std::string blender = find_on_path(blender_name);
  if (blender.empty()) return Json{{"skipped", "Blender not found (" + blender_name + ")"}};
  if (!fs::exists(script)) return Json{{"skipped", "the Mantaflow script is missing: " + script}};
  std::vector<std::string> cmd = {blender, "-b", "--factory-startup", "-noaudio", "--python", script, "--"};
  std::stringstream list(cells);
  for (std::string c; std::getline(list, c, ',');) {
    if (c.empty() || c.find_first_not_of("0123456789") != std::string::npos || std::stoi(c) < 4 || std::stoi(c) % 2)
      throw Error("bench fluid-dam-break: --blender-cells: '" + c +
                  "' is not an even whole number >= 4 (cells per a, comma-separated)");
    cmd.push_back("--cells");
    cmd.push_back(c);
  }
  char tmpl[] = "/tmp/pbls_manta_XXXXXX";
  if (!mkdtemp(tmpl)) throw Error("bench fluid-dam-break: cannot make a temporary folder");
  const fs::path dir = tmpl, out = dir / "mantaflow.json", log = dir / "blender.log";
  cmd.push_back("--out");
  cmd.push_back(out.string());
  const Clock::time_point t0 = Clock::now();
  const int rc = run_logged(cmd, log, "bench fluid-dam-break");
  Json j;
  std::ifstream in(out);
  if (rc != 0 || !in) {
    std::ifstream l(log);
    std::stringstream ss;
    ss << l.rdbuf();
    const std::string text = ss.str();
    j = Json{{"failed", true},
             {"exit_code", rc},
             {"log_tail", text.size() > 2000 ? text.substr(text.size() - 2000) : text}};
  } else {
    j = Json::parse(in, nullptr, false);
    if (j.is_discarded()) j = Json{{"failed", true}, {"error", "unreadable JSON from the Mantaflow script"}};
  }
  j["wall_seconds"] = seconds_since(t0);
  std::error_code ec;
  fs::remove_all(dir, ec);
  return j;
}

int bench_fluid_dam_break(int argc, char** argv) {
  Args args("pbls bench fluid-dam-break",
            "Martin and Moyce (1952): a = 0.05715 m column of height 2a, front Z = z / a at the experiment's T; "
            "2D at a/20 and a/40 (--finest) and 3D (0.5 a deep) at a/10 (--cells-3d).");
  args.add_option("--threads", "N", "threads").integer(1, 1024).default_text("all cores");
  args.add_option("--finest", "N", "finest 2D resolution (cells per a: 20, 40, ... up to N)").integer(20, 160).default_value(40);
  args.add_option("--cells-3d", "N", "3D resolutions: N and N/2 (cells per a; 0: no 3D run)").integer(0, 64).default_value(10);
  args.add_flag("--unsettled", "also run each from the uncompressed lattice at rho0 (docs/fluids.md sec. 5)");
  args.add_flag("--blender",
                "also run Blender's Mantaflow (APIC liquid) on the 3D problem when Blender is installed "
                "(skipped with the reason otherwise; docs/fluids.md sec. 5)");
  args.add_option("--blender-exe", "PATH", "the Blender executable").default_value("blender");
  args.add_option("--blender-cells", "N,N", "Mantaflow resolutions, cells per a").default_value("10,20");
  args.add_option("--blender-script", "FILE", "the Mantaflow script")
      .default_text("tests/fluids/blender_dam_break.py of the source tree");
  args.add_flag("--blender-only", "run Mantaflow only (with --blender), not the pbls solver");
  args.add_flag("--json", "print JSON (always JSON)");
  args.parse(argc, argv);
  tbb::global_control gc(tbb::global_control::max_allowed_parallelism,
                         size_t(args.get_int("threads").value_or(tbb::this_task_arena::max_concurrency())));
  const double a = 0.05715;
  Json runs = Json::array();
  auto one = [&](int dim, int cells, bool settle) {
    Json j = {{"dimension", dim}, {"cells_per_a", cells}, {"settled", settle}};
    try {
      const DamBreakResult r =
          dim == 2 ? run_dam_break<2>(a, cells, 0.25, 3.33, settle) : run_dam_break<3>(a, cells, 0.25, 3.33, settle);
      j["failed"] = false;
      j["particles"] = r.particles;
      j["sound_speed"] = r.sound_speed;
      j["T"] = r.T;
      j["Z_experiment"] = r.Z_experiment;
      // Three readings of the front (fluid_validation.h); none is shifted
      // in time. Z: the farthest particle; Z_connected: the last before a
      // gap wider than 2h; Z_floor: the same within 2h of the floor.
      j["Z"] = r.Z;
      j["Z_connected"] = r.Z_connected;
      j["Z_floor"] = r.Z_floor;
      j["max_rel_diff"] = r.max_rel_diff;
      j["max_rel_diff_connected"] = r.max_rel_diff_connected;
      j["max_rel_diff_floor"] = r.max_rel_diff_floor;
      j["particle_steps_per_second"] = double(r.particles) * double(r.stats.steps) / r.stats.seconds_total;
      j["stats"] = stats_json(r.stats);
    } catch (const Error& e) {
      j["failed"] = true;
      j["error"] = e.what();
    }
    runs.push_back(j);
  };
  const bool unsettled = args.flag("unsettled");
  if (!(args.flag("blender") && args.flag("blender-only"))) {
    for (int c = 20; c <= int(args.integer("finest")); c *= 2) {
      one(2, c, true);
      if (unsettled) one(2, c, false);
    }
    if (const int c3 = int(args.integer("cells-3d")); c3 > 0) {
      for (int c : {c3 / 2, c3})
        if (c >= 4) {
          one(3, c, true);
          if (unsettled) one(3, c, false);
        }
    }
  }
  Json out = {{"benchmark", "fluid-dam-break"}, {"a", a}, {"runs", runs}};
  if (args.flag("blender")) {
    const std::string script = args.get("blender-script").value_or(PBLS_MANTA_DAM_BREAK_SCRIPT);
    out["mantaflow"] = mantaflow_dam_break(args.value("blender-exe"), script, args.value("blender-cells"));
  }
  std::cout << out.dump(2) << "\n";
  return 0;
}

int bench_fluid_speed(int argc, char** argv) {
  Args args("pbls bench fluid-speed",
            "Cost per step on one thread: 2D and 3D dam breaks (a square or cube of water released in a closed tank), "
            "1e4 to 1e5 particles, the stage shares from FluidStats.");
  args.add_option("--steps", "N", "steps per size").integer(1, 1000).default_value(10);
  args.add_flag("--json", "print JSON (always JSON)");
  args.parse(argc, argv);
  tbb::global_control gc(tbb::global_control::max_allowed_parallelism, 1);
  Json runs = Json::array();
  auto record = [&](int dim, size_t n, const FluidStats& st) {
    runs.push_back({{"dimension", dim},
                    {"particles", n},
                    {"steps", st.steps},
                    {"seconds_per_step", st.seconds_total / double(st.steps)},
                    {"particle_steps_per_second_per_thread", double(n) * double(st.steps) / st.seconds_total},
                    {"share_neighbors", st.seconds_neighbors / st.seconds_total},
                    {"share_assembly", st.seconds_assembly / st.seconds_total},
                    {"share_solve", st.seconds_solve / st.seconds_total},
                    {"mean_pressure_iterations", double(st.iterations) / double(st.steps)}});
  };
  const int steps = int(args.integer("steps"));
  for (int cells : {100, 316}) {  // 2D: 10,000 and 99,856 particles
    // The 2D dam break: a square of water (side 1) in the corner of a
    // closed tank 2 x 1.5, released under g.
    FluidParams<2> p;
    p.spacing = 1.0 / cells;
    p.domain_hi = VecD<2>(2.0, 1.5);
    p.gravity = VecD<2>(0.0, -9.81);
    p.viscosity = 1e-6;
    const auto pos = sample_fluid_region<2>(p, [](const VecD<2>& x) { return x[0] < 1.0 && x[1] < 1.0; });
    FluidSolver<2> s(p, pos);
    s.advance_to(steps * p.cfl * p.spacing / s.sound_speed());  // the acoustic step at rest
    record(2, pos.size(), s.stats());
  }
  for (int cells : {22, 32, 46}) {  // 10648, 32768, 97336 particles
    // A 3D dam break: a cube of water (side 1, `cells` per side) in the
    // corner of a closed tank 2 x 1 x 1.5, released under g; the
    // weakly compressible solver with its walls, as the scenes run it.
    FluidParams<3> p;
    p.spacing = 1.0 / cells;
    p.domain_hi = VecD<3>(2.0, 1.0, 1.5);
    p.gravity = VecD<3>(0.0, 0.0, -9.81);
    p.viscosity = 1e-6;
    const auto pos = sample_fluid_region<3>(p, [](const VecD<3>& x) { return x[0] < 1.0 && x[2] < 1.0; });
    FluidSolver<3> s(p, pos);
    s.advance_to(steps * p.cfl * p.spacing / s.sound_speed());  // the acoustic step at rest
    record(3, pos.size(), s.stats());
  }
  std::cout << Json{{"benchmark", "fluid-speed"}, {"threads", 1}, {"runs", runs}}.dump(2) << "\n";
  return 0;
}

}  // namespace pbls::app
