// pbls render SCENE.json: builds the scene, renders it and writes
// <out>/<scene name>.exr (linear, with the layers the film asks for) and
// <out>/<scene name>.png (the display view). A scene with a "sequence" key
// renders its frames instead (render/sequence.h): <out>/<name>.<frame>.exr,
// .png and, when simulated, .ply, for every frame or those --frames names.
// Command-line options override the scene file. Nothing is written when the
// scene has an error.
#include "render/cli/args.h"
#include "pbls/base/timing.h"
#include "commands.h"

#include "pbls/base/atomic_file.h"
#include "render/tracing/renderer.h"
#include "render/tracing/scene_file.h"
#include "render/tracing/sequence.h"

#include <nlohmann/json.hpp>
#include <tbb/global_control.h>
#include <tbb/task_arena.h>

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <mutex>
#include <sstream>

namespace pbls::app {

namespace {


std::string clock_text(double seconds) {
  const long s = long(seconds + 0.5);
  char b[32];
  if (s >= 3600) std::snprintf(b, sizeof b, "%ld:%02ld:%02ld", s / 3600, (s / 60) % 60, s % 60);
  else std::snprintf(b, sizeof b, "%ld:%02ld", s / 60, s % 60);
  return b;
}

// A one-line progress bar on stderr with the time left, redrawn at most ten
// times a second. Called from render workers.
class ProgressBar {
 public:
  explicit ProgressBar(bool enabled) : enabled_(enabled), start_(Clock::now()) {}
  /// A new bar (a sequence's next frame), labelled.
  void restart(std::string label) {
    std::lock_guard<std::mutex> lock(mutex_);
    label_ = std::move(label);
    start_ = Clock::now();
    last_ = {};
  }
  void update(double fraction) {
    if (!enabled_) return;
    std::lock_guard<std::mutex> lock(mutex_);
    const auto now = Clock::now();
    if (fraction < 1.0 && now - last_ < std::chrono::milliseconds(100)) return;
    last_ = now;
    const double elapsed = std::chrono::duration<double>(now - start_).count();
    const int width = 40, filled = int(fraction * width + 0.5);
    std::string bar(size_t(filled), '#');
    bar.resize(size_t(width), '.');
    const std::string left = fraction > 0.0 ? clock_text(elapsed * (1.0 - fraction) / fraction) + " left" : "";
    std::fprintf(stderr, "\r%s[%s] %3d%%  %s elapsed  %s   ", label_.c_str(), bar.c_str(), int(fraction * 100.0 + 0.5),
                 clock_text(elapsed).c_str(), left.c_str());
    if (fraction >= 1.0) std::fprintf(stderr, "\n");
    std::fflush(stderr);
  }

 private:
  bool enabled_;
  std::string label_;
  Clock::time_point start_, last_{};
  std::mutex mutex_;
};

void write_stats(const std::string& path, const nlohmann::json& j) {
  write_atomically(path, [&](const std::string& tmp) {
    std::ofstream f(tmp);
    f << j.dump(2) << "\n";
    if (!f) throw Error("pbls render: cannot write " + tmp);
  });
}

// The frames of a sequence scene.
int render_frames(const Args& args, const std::string& scene_path, const render::SceneOverrides& over,
                  const std::filesystem::path& out_dir, bool quiet, int threads) {
  render::SequenceOptions opt;
  opt.out = out_dir;
  opt.frames = args.get("frames");
  opt.force = args.flag("force");
  opt.overrides = over;
  ProgressBar bar(!quiet && isatty(fileno(stderr)));
  std::mutex mutex;
  int bar_frame = -1;
  opt.progress = [&](int frame, double f) {
    {
      std::lock_guard<std::mutex> lock(mutex);
      if (frame != bar_frame) {
        bar_frame = frame;
        bar.restart("frame " + std::to_string(frame) + " ");
      }
    }
    bar.update(f);
  };
  if (!quiet) opt.log = [](const std::string& s) { std::fprintf(stderr, "pbls render: %s\n", s.c_str()); };
  const render::SequenceReport report = render::render_sequence(scene_path, opt);
  if (!quiet && report.simulated_steps > 0)
    std::fprintf(stderr, "pbls render: simulated %d frame%s in %.2f s\n", report.simulated_steps,
                 report.simulated_steps == 1 ? "" : "s", report.simulation_seconds);
  uint64_t nan = 0;
  nlohmann::json frames = nlohmann::json::array();
  for (const auto& f : report.frames) {
    nan += f.nan_samples;
    frames.push_back({{"frame", f.frame},
                      {"time", f.time},
                      {"rendered", f.rendered},
                      {"build_seconds", f.build_seconds},
                      {"seconds", f.render_seconds},
                      {"rays", f.rays},
                      {"outputs", f.ply.empty() ? nlohmann::json{f.exr, f.png} : nlohmann::json{f.exr, f.png, f.ply}}});
  }
  if (auto stats_path = args.get("stats")) {
    write_stats(*stats_path, {{"scene", scene_path},
                              {"threads", threads},
                              {"first_frame", report.range.first},
                              {"last_frame", report.range.last},
                              {"resumed_from", report.resumed_from},
                              {"simulated_steps", report.simulated_steps},
                              {"simulation_seconds", report.simulation_seconds},
                              {"level_sets_reused", report.level_sets_reused},
                              {"frames", frames}});
  }
  if (nan > 0)
    std::fprintf(stderr, "pbls render: warning: %llu samples had non-finite radiance and were counted as black\n",
                 static_cast<unsigned long long>(nan));
  return 0;
}

}  // namespace

int render_scene(int argc, char** argv) {
  Args args("pbls render", argc, argv,
            {"out", "spp", "resolution", "threads", "integrator", "seed", "stats", "frames", "cache-dir"},
            {"quiet", "force", "no-cache", "list-types"});
  if (args.flag("list-types")) {
    std::fputs(render::scene_types_text().c_str(), stdout);
    return 0;
  }
  if (args.positional().size() != 1)
    throw Error("usage: pbls render SCENE.json [--out DIR] [--spp N] [--resolution WxH] [--threads N] "
                "[--integrator NAME] [--seed N] [--stats FILE.json] [--frames N | A-B] [--force] "
                "[--cache-dir DIR | --no-cache] [--quiet], or pbls render --list-types");
  const std::string scene_path = args.positional()[0];
  render::SceneOverrides over;
  if (auto v = args.get_int("spp", 1, 1 << 24)) over.spp = int(*v);
  if (auto v = args.get_int("seed", 0, LLONG_MAX)) over.seed = uint64_t(*v);
  if (auto r = args.get("resolution")) {
    int w = 0, h = 0;
    char tail = 0;
    if (std::sscanf(r->c_str(), "%dx%d%c", &w, &h, &tail) != 2 || w < 1 || h < 1 || w > 65536 || h > 65536)
      throw Error("pbls render: --resolution must be WxH with both in [1, 65536], e.g. 640x480; got '" + *r + "'");
    over.width = w;
    over.height = h;
  }
  if (auto v = args.get("integrator")) {
    // Checked before the (possibly long) scene build.
    const std::string valid = render::integrator_names();
    std::stringstream names(valid);
    bool ok = false;
    for (std::string n; std::getline(names, n, ',');)
      ok = ok || n.substr(n.find_first_not_of(' ')) == *v;
    if (!ok) throw Error("pbls render: unknown integrator '" + *v + "'; valid: " + valid);
    over.integrator = *v;
  }
  std::unique_ptr<tbb::global_control> limit;
  int threads = tbb::this_task_arena::max_concurrency();
  if (auto v = args.get_int("threads", 1, 4096)) {
    threads = int(*v);
    over.threads = threads;
    limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, size_t(threads));
  }
  if (args.get("cache-dir") && args.flag("no-cache")) throw Error("pbls render: give --cache-dir or --no-cache, not both");
  if (auto d = args.get("cache-dir")) over.cache_dir = *d;
  if (args.flag("no-cache")) over.cache_dir = "";
  const std::filesystem::path out_dir = args.get_or("out", "out");
  const bool quiet = args.flag("quiet");

  // Validated (not built) first: a sequence takes the other path.
  render::LoadOptions probe;
  probe.build = false;
  if (render::load_scene(scene_path, over, probe).sequence)
    return render_frames(args, scene_path, over, out_dir, quiet, threads);
  if (args.get("frames"))
    throw Error("pbls render: --frames is for scenes with a 'sequence' key; " + scene_path + " is a still");

  render::RenderJob job = render::load_scene(scene_path, over);
  const render::Camera camera(job.camera, job.settings.width, job.settings.height);
  const render::Filter filter(job.filter);
  const auto integrator = render::make_integrator(job.integrator, *job.scene);
  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  if (ec) throw Error("pbls render: cannot create the output directory " + out_dir.string() + ": " + ec.message());

  ProgressBar bar(!quiet && isatty(fileno(stderr)));
  render::RenderStats stats;
  render::RenderLayers layers = render::render(*job.scene, camera, filter, *integrator, job.settings, &stats,
                                               [&](double f) { bar.update(f); });
  layers.metadata["pbls:scene"] = job.path;
  layers.metadata["pbls:resolution"] =
      std::to_string(job.settings.width) + "x" + std::to_string(job.settings.height);
  const std::string exr = (out_dir / (job.name + ".exr")).string();
  const std::string png = (out_dir / (job.name + ".png")).string();
  render::write_exr(exr, layers);
  render::write_display_png(png, layers.color, job.display);

  const render::SceneStats& ss = job.scene->stats();
  const double rays_per_second = stats.seconds > 0.0 ? double(stats.trace.rays) / stats.seconds : 0.0;
  if (auto stats_path = args.get("stats")) {
    const nlohmann::json j = {
        {"scene", job.path},
        {"resolution", {job.settings.width, job.settings.height}},
        {"spp", job.settings.spp},
        {"integrator", integrator->name()},
        {"threads", threads},
        {"seconds", stats.seconds},
        {"build_seconds", job.build.seconds},
        {"rays", stats.trace.rays},
        {"rays_per_second", rays_per_second},
        {"samples", stats.samples},
        {"nan_samples", stats.nan_samples},
        {"level_sets", ss.level_sets},
        {"level_set_points", ss.level_set_points},
        {"bricks", ss.bricks},
        {"level_set_build_seconds", job.build.level_set_build_seconds},
        {"level_set_evaluations", stats.trace.march.evaluations},
        {"triangles", ss.triangles},
        {"meshes_converted", job.build.meshes_converted},
        {"mesh_cache_hits", job.build.mesh_cache_hits},
        {"mesh_seconds", job.build.mesh_seconds},
        {"cache_dir", job.build.cache_dir},
        {"cache_files", job.build.cache_files},
        {"warnings", job.build.warnings},
        {"outputs", {exr, png}},
    };
    write_stats(*stats_path, j);
  }
  for (const std::string& w : job.build.warnings) std::fprintf(stderr, "pbls render: warning: %s\n", w.c_str());
  if (!quiet && job.build.meshes_converted + job.build.mesh_cache_hits > 0)
    std::fprintf(stderr, "pbls render: meshes: %zu converted, %zu from the cache %s (%.2f s)\n",
                 job.build.meshes_converted, job.build.mesh_cache_hits,
                 job.build.cache_dir.empty() ? "(off)" : job.build.cache_dir.c_str(), job.build.mesh_seconds);
  if (!quiet) {
    std::fprintf(stderr, "pbls render: wrote %s and %s (%dx%d, %d spp, %s; build %.2f s, render %.2f s, %.3g rays/s)\n",
                 exr.c_str(), png.c_str(), job.settings.width, job.settings.height, job.settings.spp,
                 integrator->name().c_str(), job.build.seconds, stats.seconds, rays_per_second);
  }
  if (stats.nan_samples > 0)
    std::fprintf(stderr, "pbls render: warning: %llu samples had non-finite radiance and were counted as black\n",
                 static_cast<unsigned long long>(stats.nan_samples));
  return 0;
}

}  // namespace pbls::app
