// pbls bench chapter7-wcsph: the weakly compressible particle fluid of
// thesis sec. 7.6 (eq. 7.7 to 7.10, pbls/fluids/weakly_compressible.h) on
// the thesis' standing water column: a 2D column at rest in a box open at
// the top, under gravity, sweeping the sound speed c with dt = cfl h / c,
// for both wall treatments (reflection ghosts, collision), both equations
// of state (linear eq. 7.10, Tait) and both starts (rho = rho0, the
// thesis; hydrostatic density). Reports RMS velocity and column height at
// fixed times, when and where each run fails, and wall times; one JSON
// object on stdout, plots with --plots DIR.
#include "render/bench/benchmarks.h"
#include "render/cli/args.h"
#include "render/imaging/plot.h"

#include "pbls/fluids/weakly_compressible.h"

#include <nlohmann/json.hpp>
#include <tbb/global_control.h>
#include <tbb/task_arena.h>

#include <cmath>
#include <cstdio>
#include <iostream>
#include <utility>

namespace pbls::app {

namespace {

using Json = nlohmann::json;
using render::PlotSeries;

constexpr double kTimes[] = {0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1.0};
constexpr double kSoundSpeeds[] = {10.0, 20.0, 40.0, 80.0};

// The sample nearest t (within half a sample interval), or null once the
// run has stopped.
Json at_time(const StandingColumnResult& r, double t, double interval, const char* field) {
  for (const ColumnSample& s : r.samples)
    if (std::abs(s.time - t) <= 0.5 * interval + 1e-12) {
      if (std::string(field) == "rms") return s.rms_velocity;
      if (std::string(field) == "top") return s.top;
      return s.mean_height;
    }
  return nullptr;
}

struct Case {
  BoxWalls<2>::Mode walls;
  EquationOfState::Kind eos;
  bool hydrostatic;
};

const char* name(BoxWalls<2>::Mode m) { return m == BoxWalls<2>::Mode::Reflection ? "reflection" : "collision"; }
const char* name(EquationOfState::Kind k) { return k == EquationOfState::Kind::Linear ? "linear" : "tait"; }

render::Rgb color(int i) {
  static constexpr render::Rgb k[] = {{0.1f, 0.2f, 0.9f}, {0.0f, 0.6f, 0.0f}, {0.9f, 0.1f, 0.1f}, {0.6f, 0.2f, 0.7f}};
  return k[i % 4];
}

}  // namespace

int bench_chapter7_wcsph(int argc, char** argv) {
  StandingColumnParams base;
  Args args("pbls bench chapter7-wcsph",
            "Thesis sec. 7.6: the weakly compressible standing water column over the sound speed c = 10, 20, 40, "
            "80 m/s, reflection and collision walls, linear and Tait EOS, rest and hydrostatic starts.");
  args.add_option("--spacing", "H", "particle spacing h (m); the column is 0.5 m x 1 m")
      .number(0.01, 0.2)
      .default_value(base.spacing);
  args.add_option("--end-time", "T", "simulated time of each run (s)").number(0.01, 10.0).default_value(1.0);
  args.add_option("--cfl", "C", "dt = C min(h / c, sqrt(h / g))").number(0.01, 1.0).default_value(base.cfl);
  args.add_option("--viscosity", "NU", "kinematic viscosity (m^2/s)").number(0.0, 1.0).default_value(0.0);
  args.add_option("--threads", "N", "threads").integer(1, 1024).default_text("all cores");
  args.add_option("--plots", "DIR", "write column_rms.png, column_height.png, column_state.png, column_velocity.png")
      .default_text("no plots");
  args.add_flag("--json", "print the whole result as JSON (else a summary)");
  args.parse(argc, argv);
  base.spacing = args.number("spacing");
  base.end_time = args.number("end-time");
  base.cfl = args.number("cfl");
  base.viscosity = args.number("viscosity");
  base.sample_interval = 0.0025;
  const int threads = int(args.get_int("threads").value_or(tbb::this_task_arena::max_concurrency()));
  tbb::global_control gc(tbb::global_control::max_allowed_parallelism, size_t(threads));

  const Case cases[] = {
      {BoxWalls<2>::Mode::Reflection, EquationOfState::Kind::Linear, false},
      {BoxWalls<2>::Mode::Collision, EquationOfState::Kind::Linear, false},
      {BoxWalls<2>::Mode::Reflection, EquationOfState::Kind::Tait, false},
      {BoxWalls<2>::Mode::Collision, EquationOfState::Kind::Tait, false},
      {BoxWalls<2>::Mode::Reflection, EquationOfState::Kind::Linear, true},
      {BoxWalls<2>::Mode::Collision, EquationOfState::Kind::Linear, true},
  };
  Json runs = Json::array();
  std::vector<StandingColumnResult> headline;  // reflection, linear, rest: the plotted runs
  double total_seconds = 0.0, sps_sum = 0.0;
  int sps_n = 0, settled = 0;
  for (const Case& cs : cases) {
    for (double c : kSoundSpeeds) {
      StandingColumnParams p = base;
      p.walls = cs.walls;
      p.eos.kind = cs.eos;
      p.eos.sound_speed = c;
      p.hydrostatic_start = cs.hydrostatic;
      StandingColumnResult r = run_standing_column(p);
      total_seconds += r.seconds;
      if (r.steps > 0) {
        sps_sum += r.seconds_per_step;
        ++sps_n;
      }
      Json rms = Json::object(), top = Json::object(), mean_h = Json::object();
      for (double t : kTimes) {
        if (t > p.end_time + 1e-12) continue;
        char key[16];
        std::snprintf(key, sizeof key, "%g", t);
        rms[key] = at_time(r, t, p.sample_interval, "rms");
        top[key] = at_time(r, t, p.sample_interval, "top");
        mean_h[key] = at_time(r, t, p.sample_interval, "mean");
      }
      const ColumnSample& last = r.samples.back();
      settled += !r.failed && last.rms_velocity < 0.01 * std::sqrt(p.gravity * p.height);
      runs.push_back({{"walls", name(cs.walls)},
                      {"eos", name(cs.eos)},
                      {"start", cs.hydrostatic ? "hydrostatic" : "rest"},
                      {"sound_speed", c},
                      {"dt", r.dt},
                      {"particles", r.particles},
                      {"steps", r.steps},
                      {"failed", r.failed},
                      {"failure_time", r.failed ? Json(r.failure_time) : Json(nullptr)},
                      {"c_times_failure_time", r.failed ? Json(c * r.failure_time) : Json(nullptr)},
                      {"failure", r.failure},
                      {"last_sample", {{"time", last.time}, {"rms_velocity", last.rms_velocity},
                                       {"top", last.top}, {"mean_height", last.mean_height},
                                       {"density_error_max", last.density_error_max}}},
                      {"rms_velocity_at", rms},
                      {"top_at", top},
                      {"mean_height_at", mean_h},
                      {"max_widened_particles", r.max_widened},
                      {"seconds", r.seconds},
                      {"seconds_per_step", r.seconds_per_step}});
      if (cs.walls == BoxWalls<2>::Mode::Reflection && cs.eos == EquationOfState::Kind::Linear && !cs.hydrostatic)
        headline.push_back(std::move(r));
    }
  }
  // The failure time against dt: c = 20, reflection, linear, rest, dt halved.
  Json dt_check = Json::array();
  for (double cfl : {base.cfl, 0.5 * base.cfl, 0.25 * base.cfl}) {
    StandingColumnParams p = base;
    p.eos.sound_speed = 20.0;
    p.cfl = cfl;
    const StandingColumnResult r = run_standing_column(p);
    dt_check.push_back({{"cfl", cfl}, {"dt", r.dt}, {"failed", r.failed}, {"failure_time", r.failure_time}});
  }

  // The control: a periodic acoustic wave (no walls, no free surface).
  // With dt = h / 4c the discrete problem is the same for every c in the
  // time c t (measured: identical figures for c = 10 to 80), so c = 10:
  // n = 16 to c t = 10, n = 32 to c t = 1 (one period; n = 32 to c t = 10
  // takes 25 s and gave amplitude 1.023).
  Json control = Json::array();
  for (const auto& [n, ct] : {std::pair{16, 10.0}, std::pair{32, 1.0}}) {
    AcousticWaveParams ap;
    ap.n = n;
    ap.sound_speed = 10.0;
    ap.end_time = ct / ap.sound_speed;
    const AcousticWaveResult r = run_acoustic_wave(ap);
    AcousticWaveParams one = ap;
    one.end_time = 1.0 / ap.sound_speed;  // one period: the phase error before it accumulates
    const AcousticWaveResult o = ct > 1.0 ? run_acoustic_wave(one) : r;
    control.push_back({{"sound_speed", ap.sound_speed},
                       {"n", n},
                       {"c_times_end_time", ct},
                       {"failed", r.failed},
                       {"max_amplitude_over_initial", r.max_amplitude},
                       {"phase_error_one_period", o.phase_error},
                       {"phase_error_to_end", r.phase_error},
                       {"seconds", r.seconds}});
  }

  if (const auto dir = args.get("plots")) {
    render::create_plot_directory(*dir);
    std::vector<PlotSeries> rms, top;
    for (size_t i = 0; i < headline.size(); ++i) {
      std::vector<double> t, v, h;
      for (const ColumnSample& s : headline[i].samples) {
        if (s.time == 0.0) continue;  // log axis: u = 0 at t = 0
        t.push_back(s.time);
        v.push_back(std::max(1e-6, s.rms_velocity));
        h.push_back(s.top);
      }
      const std::string label = "c = " + std::to_string(int(kSoundSpeeds[i])) + " m/s";
      rms.push_back(render::plot_series(t, v, color(int(i)), PlotSeries::Style::Line, label));
      top.push_back(render::plot_series(t, h, color(int(i)), PlotSeries::Style::Line, label));
    }
    // Free fall's g t for scale.
    std::vector<double> ft, fv;
    for (int k = 1; k <= 60; ++k) {
      ft.push_back(0.0025 * k);
      fv.push_back(9.81 * 0.0025 * k);
    }
    rms.push_back(render::plot_series(ft, fv, {0.5f, 0.5f, 0.5f}, PlotSeries::Style::Points, "free fall g t"));
    render::PlotAxes a;
    a.title = "Standing column (reflection walls, linear EOS): RMS velocity until failure";
    a.x_label = "t (s)";
    a.y_label = "RMS |u| (m/s)";
    a.log_y = true;
    a.x_min = 0.0;
    render::write_plot_png(*dir + "/column_rms.png", a, rms);
    a.title = "Standing column: highest particle until failure (H = 1 m)";
    a.y_label = "top y (m)";
    a.log_y = false;
    render::write_plot_png(*dir + "/column_height.png", a, top);
    // The last valid state of the c = 20 run.
    const FluidParticles<2>& f = headline[1].final_state;
    std::vector<std::array<double, 2>> pts, vel;
    std::vector<double> pr;
    for (size_t i = 0; i < f.size(); ++i) {
      pts.push_back({f.position[i][0], f.position[i][1]});
      vel.push_back({f.velocity[0][i], f.velocity[1][i]});
      pr.push_back(f.pressure[i]);
    }
    render::PlotAxes s;
    s.width = 500;
    s.height = 800;
    s.title = "c = 20: pressure (Pa), last state, t = " + std::to_string(headline[1].failure_time).substr(0, 6) + " s";
    s.x_min = -0.05;
    s.x_max = 0.55;
    s.y_min = -0.05;
    s.y_max = 1.3;
    render::write_scalar_field_png(*dir + "/column_state.png", s, pts, pr, 7);
    s.title = "c = 20: velocity, last state";
    render::write_vector_field_png(*dir + "/column_velocity.png", s, pts, vel, 25);
  }

  const Json out = {
      {"benchmark", "chapter7-wcsph"},
      {"problem", "2D water column 0.5 m wide, 1 m high, at rest in a box open at the top, g = 9.81 m/s^2, rho0 = "
                  "1000 kg/m^3"},
      {"method",
       {{"spacing", base.spacing},
        {"jitter_over_h", base.jitter},
        {"kernel_radius_over_h", base.radius_over_h},
        {"max_widening", base.max_widening},
        {"cfl", base.cfl},
        {"dt_rule", "dt = cfl min(h / c, sqrt(h / g))"},
        {"viscosity", base.viscosity},
        {"end_time", base.end_time},
        {"threads", threads}}},
      {"runs", runs},
      {"runs_settled", settled},
      {"failure_time_vs_dt", dt_check},
      {"periodic_acoustic_control",
       {{"problem", "standing acoustic wave rho0 (1 + 1e-3 sin(2 pi x) cos(2 pi c t)), periodic unit box, jitter "
                    "0.25 h, R = 2.5 h, dt = h / 4c"},
        {"runs", control}}},
      {"wall_seconds_total", total_seconds},
      {"mean_seconds_per_step", sps_n ? sps_sum / sps_n : 0.0}};
  if (args.flag("json")) {
    std::cout << out.dump(2) << "\n";
  } else {
    for (const Json& r : runs)
      std::printf("%-10s %-6s %-11s c = %3.0f: %s at t = %.4f (c t = %.2f)\n", std::string(r["walls"]).c_str(),
                  std::string(r["eos"]).c_str(), std::string(r["start"]).c_str(), double(r["sound_speed"]),
                  bool(r["failed"]) ? "failed" : "ran", bool(r["failed"]) ? double(r["failure_time"]) : base.end_time,
                  bool(r["failed"]) ? double(r["c_times_failure_time"]) : 0.0);
  }
  return 0;
}

}  // namespace pbls::app
