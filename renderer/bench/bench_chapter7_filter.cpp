// pbls bench chapter7-filter: the post-solve filter of thesis sec. 7.7.3 on
// the 1D experiment of fig. 7.1 (pbls/fluids/filter.h): eq. 7.17's
// discontinuous Laplacian on random points, Dirichlet points outside the
// domain, a kernel radius giving every point >= 5 neighbours. Errors of the
// raw and the filtered solution near x = 1 and away from it, over seeds and
// point counts, for the global and the per-point reading of the radius
// rule; one JSON object on stdout, the fig. 7.1 plots with --plots DIR.
#include "render/bench/benchmarks.h"
#include "render/cli/args.h"
#include "render/imaging/plot.h"

#include "pbls/base/timing.h"
#include "pbls/fluids/filter.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <iostream>

namespace pbls::app {

namespace {

using Json = nlohmann::json;
using render::PlotSeries;

Json result_json(const DiscontinuousPoissonResult& r, uint64_t seed) {
  if (r.disconnected) return {{"seed", seed}, {"disconnected", true}};
  return {{"seed", seed},
          {"disconnected", false},
          {"mean_kernel_radius", r.mean_radius},
          {"near_band_half_width", r.near_band},
          {"near_points", r.near_count},
          {"away_points", r.far_count},
          {"raw", {{"near_max", r.raw_near_max}, {"near_rms", r.raw_near_rms}, {"away_max", r.raw_far_max},
                   {"away_rms", r.raw_far_rms}, {"near_roughness", r.raw_near_roughness}}},
          {"filtered", {{"near_max", r.filtered_near_max}, {"near_rms", r.filtered_near_rms},
                        {"away_max", r.filtered_far_max}, {"away_rms", r.filtered_far_rms},
                        {"near_roughness", r.filtered_near_roughness}}}};
}

// The median, or null when every seed was singular.
Json med(std::vector<double> v) { return v.empty() ? Json(nullptr) : Json(median(std::move(v))); }

void plots(const std::string& dir, const DiscontinuousPoissonResult& r) {
  render::create_plot_directory(dir);
  // The thesis' colours: exact blue, raw ("original solution") green,
  // filtered red. The exact curve on a fine grid.
  std::vector<double> ex, ey;
  for (int i = 0; i <= 400; ++i) {
    const double x = -0.1 + 2.2 * i / 400.0;
    ex.push_back(x);
    ey.push_back(discontinuous_poisson_exact(x));
  }
  auto series = [&](double lo, double hi) {
    std::vector<PlotSeries> s;
    std::vector<double> x, raw, filt, ex2, ey2;
    for (size_t i = 0; i < r.x.size(); ++i)
      if (r.x[i] >= lo && r.x[i] <= hi) {
        x.push_back(r.x[i]);
        raw.push_back(r.raw[i]);
        filt.push_back(r.filtered[i]);
      }
    for (size_t i = 0; i < ex.size(); ++i)
      if (ex[i] >= lo && ex[i] <= hi) {
        ex2.push_back(ex[i]);
        ey2.push_back(ey[i]);
      }
    s.push_back(render::plot_series(ex2, ey2, {0.1f, 0.2f, 0.9f}, PlotSeries::Style::Line, "exact (eq. 7.17)"));
    s.push_back(render::plot_series(x, raw, {0.0f, 0.6f, 0.0f}, PlotSeries::Style::Line, "raw MLS solve"));
    s.push_back(render::plot_series(x, filt, {0.9f, 0.1f, 0.1f}, PlotSeries::Style::Line, "filtered"));
    return s;
  };
  render::PlotAxes a;
  a.title = "Fig. 7.1: lap y = +-2, " + std::to_string(r.x.size()) + " points (outside ones included)";
  a.x_label = "x";
  a.y_label = "y";
  render::write_plot_png(dir + "/fig7_1.png", a, series(-1.0, 3.0));
  a.title = "Fig. 7.1, close-up at the discontinuity x = 1";
  a.x_min = 0.8;
  a.x_max = 1.2;
  std::vector<PlotSeries> close = series(0.8, 1.2);
  render::write_plot_png(dir + "/fig7_1_closeup.png", a, close);
  // |error| per point, log scale.
  std::vector<double> x, er, ef;
  for (size_t i = 0; i < r.x.size(); ++i)
    if (!r.outside[i]) {
      x.push_back(r.x[i]);
      er.push_back(std::max(1e-8, std::abs(r.raw[i] - r.exact[i])));
      ef.push_back(std::max(1e-8, std::abs(r.filtered[i] - r.exact[i])));
    }
  render::PlotAxes e;
  e.title = "Fig. 7.1 errors per point (floor 1e-8)";
  e.x_label = "x";
  e.y_label = "|error|";
  e.log_y = true;
  render::write_plot_png(dir + "/fig7_1_error.png", e,
                         {render::plot_series(x, er, {0.0f, 0.6f, 0.0f}, PlotSeries::Style::Points, "raw"),
                          render::plot_series(x, ef, {0.9f, 0.1f, 0.1f}, PlotSeries::Style::Points, "filtered")});
}

}  // namespace

int bench_chapter7_filter(int argc, char** argv) {
  Args args("pbls bench chapter7-filter",
            "Thesis sec. 7.7.3 / fig. 7.1: the Wendland post-solve filter on the 1D Poisson problem with the "
            "discontinuous Laplacian of eq. 7.17, random points, Dirichlet points outside the domain.");
  args.add_option("--points", "N", "random points in (0, 2) of the headline runs").integer(10, 100000).default_value(200);
  args.add_option("--seeds", "S", "seeds per point count").integer(1, 1000).default_value(8);
  args.add_option("--plot-seed", "S", "the seed drawn in the plots").integer(1, 1000).default_value(1);
  args.add_option("--plots", "DIR", "write fig7_1.png, fig7_1_closeup.png and fig7_1_error.png there")
      .default_text("no plots");
  args.add_flag("--json", "print the whole result as JSON (else a summary)");
  args.parse(argc, argv);
  const int points = int(args.integer("points")), seeds = int(args.integer("seeds"));

  Json sweep = Json::array();
  Json headline;
  const auto t0 = Clock::now();
  for (int n : {50, 100, 200, 400, 800}) {
    for (const auto rule : {DiscontinuousPoissonParams::RadiusRule::Global, DiscontinuousPoissonParams::RadiusRule::PerPoint}) {
      Json runs = Json::array();
      std::vector<double> rn, fn, ra, fa, rough_r, rough_f;
      int disconnected = 0, ill = 0, improved = 0;
      for (int s = 1; s <= seeds; ++s) {
        DiscontinuousPoissonParams p;
        p.points = n;
        p.seed = uint64_t(s);
        p.rule = rule;
        const DiscontinuousPoissonResult r = solve_discontinuous_poisson_1d(p);
        runs.push_back(result_json(r, p.seed));
        if (r.disconnected) {
          ++disconnected;
          continue;
        }
        // Ill-conditioned: the raw error away from x = 1 above 1 (the
        // solution is of order 1-4): a near-singular system.
        if (r.raw_far_max > 1.0) ++ill;
        rn.push_back(r.raw_near_max);
        fn.push_back(r.filtered_near_max);
        ra.push_back(r.raw_far_max);
        fa.push_back(r.filtered_far_max);
        rough_r.push_back(r.raw_near_roughness);
        rough_f.push_back(r.filtered_near_roughness);
        improved += r.filtered_near_max < r.raw_near_max;
      }
      const bool global = rule == DiscontinuousPoissonParams::RadiusRule::Global;
      Json j = {{"points", n},
                {"radius_rule", global ? "global" : "per-point"},
                {"seeds", seeds},
                {"disconnected_seeds", disconnected},
                {"ill_conditioned_seeds", ill},
                {"seeds_filter_reduced_near_max", improved},
                {"median_raw_near_max", med(rn)},
                {"median_filtered_near_max", med(fn)},
                {"median_raw_away_max", med(ra)},
                {"median_filtered_away_max", med(fa)},
                {"median_raw_near_roughness", med(rough_r)},
                {"median_filtered_near_roughness", med(rough_f)},
                {"runs", runs}};
      if (n == points && global) headline = j;
      sweep.push_back(j);
    }
  }
  if (headline.is_null()) {  // --points outside the sweep: run it too
    std::vector<double> rn, fn;
    Json runs = Json::array();
    for (int s = 1; s <= seeds; ++s) {
      DiscontinuousPoissonParams p;
      p.points = points;
      p.seed = uint64_t(s);
      runs.push_back(result_json(solve_discontinuous_poisson_1d(p), p.seed));
    }
    headline = {{"points", points}, {"radius_rule", "global"}, {"runs", runs}};
  }
  const double seconds = seconds_since(t0);
  if (const auto dir = args.get("plots")) {
    DiscontinuousPoissonParams p;
    p.points = points;
    p.seed = uint64_t(args.integer("plot-seed"));
    const DiscontinuousPoissonResult r = solve_discontinuous_poisson_1d(p);
    if (r.disconnected) throw Error("chapter7-filter: the plot seed's system is singular; pick another --plot-seed");
    plots(*dir, r);
  }
  const Json out = {{"benchmark", "chapter7-filter"},
                    {"problem", "lap y = 2 (x < 1), -2 (x >= 1) on (0, 2), y from eq. 7.17; uniform random points; "
                                "3 Dirichlet points beyond each end at the mean spacing"},
                    {"method", {{"neighbors", 5},
                                {"radius_factor", 1.1},
                                {"near_band", "|x - 1| < 2 mean kernel radii"},
                                {"solver", "SparseLU"},
                                {"global_rule", "one radius: 1.1 x the largest 5th-neighbour distance"},
                                {"per_point_rule", "R_j = 1.1 x point j's 5th-neighbour distance"}}},
                    {"headline", headline},
                    {"sweep", sweep},
                    {"wall_seconds", seconds}};
  if (args.flag("json")) {
    std::cout << out.dump(2) << "\n";
  } else {
    auto num = [&](const char* k) { return headline.contains(k) && headline[k].is_number() ? double(headline[k]) : 0.0; };
    std::printf("n = %d, global radius: median near max error raw %.3g, filtered %.3g; away raw %.3g, filtered %.3g\n",
                points, num("median_raw_near_max"), num("median_filtered_near_max"), num("median_raw_away_max"),
                num("median_filtered_away_max"));
  }
  return 0;
}

}  // namespace pbls::app
