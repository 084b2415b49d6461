// pbls render SCENE.json: builds the scene, renders it and writes
// <out>/<scene name>.exr (linear, with the layers the film asks for) and
// <out>/<scene name>.png (the display view) through render_job
// (render/tracing/pipeline.h); this file adds the options, the progress bar,
// the --stats file and the messages. A scene with a "sequence" key
// renders its frames instead (render/sequence.h): <out>/<name>.<frame>.exr,
// .png and, when simulated, .ply, for every frame or those --frames names.
// Command-line options override the scene file. Nothing is written when the
// scene has an error.
#include "render/cli/args.h"
#include "pbls/base/timing.h"
#include "commands.h"

#include "pbls/base/atomic_file.h"
#include "render/tracing/level_set_geometry.h"
#include "render/tracing/pipeline.h"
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
#include <string_view>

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
  opt.simulate_only = args.flag("simulate-only");
  opt.from_caches = args.flag("from-caches");
  opt.claim = !args.flag("no-claim");
  opt.claim_timeout = args.number("claim-timeout");
  if (auto w = args.get("worker")) {
    // I/N, 0 <= I < N: where this worker starts in the range (farm.cpp).
    const size_t slash = w->find('/');
    char* end = nullptr;
    const long i = std::strtol(w->c_str(), &end, 10);
    const long n = slash == std::string::npos ? 0 : std::strtol(w->c_str() + slash + 1, nullptr, 10);
    if (slash == std::string::npos || end != w->c_str() + slash || n < 1 || i < 0 || i >= n)
      throw Error("pbls render: --worker must be I/N with 0 <= I < N, got '" + *w + "'");
    opt.worker = int(i);
    opt.workers = int(n);
  }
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
  if (!quiet && report.fluid_steps > 0)
    std::fprintf(stderr,
                 "pbls render: fluid: %zu solver steps (%.0f a frame), sound speed %.4g m/s, largest compression "
                 "%.3g%%, largest expansion %.3g%% (spray, p = 0)\n",
                 report.fluid_steps, double(report.fluid_steps) / report.simulated_steps, report.fluid_sound_speed,
                 100.0 * report.fluid_max_compression, 100.0 * report.fluid_max_expansion);
  uint64_t nan = 0;
  nlohmann::json frames = nlohmann::json::array();
  for (const auto& f : report.frames) {
    nan += f.nan_samples;
    frames.push_back({{"frame", f.frame},
                      {"time", f.time},
                      {"rendered", f.rendered},
                      {"by_other_worker", f.by_other},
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
                              {"fluid_steps", report.fluid_steps},
                              {"fluid_sound_speed", report.fluid_sound_speed},
                              {"fluid_max_compression", report.fluid_max_compression},
                              {"fluid_max_expansion", report.fluid_max_expansion},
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
  Args args("pbls render",
            "Renders a JSON scene (scenes/README.md) to <out>/<name>.exr (linear, with the layers the film asks "
            "for) and <out>/<name>.png (the display view), <name> being the file's stem. A scene with a "
            "\"sequence\" key renders its frames instead: <out>/<name>.<frame>.exr and .png, and .ply for a "
            "simulated level set. Nothing is written when the scene has an error.");
  args.add_positional("SCENE.json", "the scene file");
  args.add_option("--out", "DIR", "folder for the images (and a sequence's point caches), created if missing")
      .default_value("out");
  args.add_option("--stats", "FILE.json", "write timings and sizes (rays, points, bricks, mesh conversions, "
                  "per frame for a sequence) as JSON")
      .default_text("none");
  args.add_flag("--quiet", "no progress bar and no summary on stderr (warnings still print)");
  args.add_flag("--list-types", "print every kind of camera, filter, integrator, material, light, shape, "
                "simulation operation and velocity field that scene files accept, one line each, and exit "
                "(no SCENE.json needed)");
  args.group("scene overrides (each replaces the scene file's value)");
  args.add_option("--spp", "N", "samples per pixel (integrator \"spp\")")
      .integer(1, 1 << 24)
      .default_text("the scene's, 16 if it gives none");
  args.add_option("--resolution", "WxH", "image size in pixels (film \"resolution\")")
      .resolution(65536)
      .default_text("the scene's, 640x480 if it gives none");
  // Checked before the (possibly long) scene build.
  std::vector<std::string> integrators;
  {
    std::stringstream names(render::integrator_names());
    for (std::string n; std::getline(names, n, ',');) integrators.push_back(n.substr(n.find_first_not_of(' ')));
  }
  args.add_option("--integrator", "NAME", "integrator type (integrator \"type\"; its other keys still apply)")
      .choices(integrators)
      .default_text("the scene's");
  args.add_option("--seed", "N", "sampler seed (integrator \"seed\"): the image is a function of scene, seed and spp")
      .integer(0, LLONG_MAX)
      .default_text("the scene's, 0 if it gives none");
  args.add_option("--threads", "N", "threads for all the work, level-set builds included")
      .integer(1, 4096)
      .default_text("all cores");
  args.group("sequences (scenes with a \"sequence\" key)");
  args.add_option("--frames", "N|A-B", "render frame N only, or frames A to B inclusive (frames count from 0)")
      .default_text("every frame");
  args.add_flag("--force", "render frames whose EXR and PNG exist too, and ignore point caches (the simulation "
                "reruns from frame 0)");
  args.add_flag("--simulate-only", "run a simulated sequence's simulation alone: write the point cache of every "
                "frame up to the last of --frames, render nothing");
  args.add_flag("--from-caches", "render a simulated sequence's frames from their point caches only, never "
                "simulating; a missing or mismatched cache is an error naming the frame")
      .excludes("simulate-only");
  args.add_flag("--no-claim", "do not claim frames (<out>/.pbls-farm/claims) before rendering them; by default "
                "concurrent workers on one folder render each frame once");
  args.add_option("--claim-timeout", "SECONDS", "a claim whose holder sent no heartbeat for this long (another "
                  "host, or a hung process) is taken over; a dead process on this host is taken over at once")
      .number(0.001, 1e9)
      .default_value(120.0);
  args.add_option("--worker", "I/N", "this is worker I of N (0 <= I < N): start with the I-th share of the "
                  "frames, then claim the others' leftovers")
      .default_text("0/1");
  args.group("meshes (level sets converted from mesh files are cached)");
  args.add_option("--cache-dir", "DIR", "the cache folder")
      .default_text("$PBLS_CACHE_DIR (set but empty: no cache), else $XDG_CACHE_HOME/pbls, else ~/.cache/pbls")
      .excludes("no-cache");
  args.add_flag("--no-cache", "convert meshes without reading or writing the cache");
  // The list needs no scene, so it is answered before the positional is checked.
  for (int i = 0; i < argc; ++i)
    if (std::string_view(argv[i]) == "--list-types") {
      std::fputs(render::scene_types_text().c_str(), stdout);
      return 0;
    }
  args.parse(argc, argv);
  const std::string scene_path = args.positional()[0];
  render::SceneOverrides over;
  if (auto v = args.get_int("spp")) over.spp = int(*v);
  if (auto v = args.get_int("seed")) over.seed = uint64_t(*v);
  if (auto r = args.get_resolution("resolution")) {
    over.width = r->width;
    over.height = r->height;
  }
  if (auto v = args.get("integrator")) over.integrator = *v;
  std::unique_ptr<tbb::global_control> limit;
  int threads = tbb::this_task_arena::max_concurrency();
  if (auto v = args.get_int("threads")) {
    threads = int(*v);
    over.threads = threads;
    limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, size_t(threads));
  }
  if (auto d = args.get("cache-dir")) over.cache_dir = *d;
  if (args.flag("no-cache")) over.cache_dir = "";
  const std::filesystem::path out_dir = args.value("out");
  const bool quiet = args.flag("quiet");

  // Validated (not built) first: a sequence takes the other path.
  render::LoadOptions probe;
  probe.build = false;
  if (render::load_scene(scene_path, over, probe).sequence)
    return render_frames(args, scene_path, over, out_dir, quiet, threads);
  if (args.get("frames"))
    throw Error("pbls render: --frames is for scenes with a 'sequence' key; " + scene_path + " is a still");

  const render::RenderJob job = render::load_scene(scene_path, over);
  ProgressBar bar(!quiet && isatty(fileno(stderr)));
  render::RenderOptions ro;
  ro.exr = (out_dir / (job.name + ".exr")).string();
  ro.png = (out_dir / (job.name + ".png")).string();
  ro.progress = [&](double f) { bar.update(f); };
  const render::RenderOutputs outputs = render::render_job(job, ro);
  const render::RenderStats& stats = outputs.stats;
  const std::string& exr = outputs.exr;
  const std::string& png = outputs.png;

  const render::SceneStats& ss = job.scene->stats();
  const double rays_per_second = outputs.rays_per_second();
  if (auto stats_path = args.get("stats")) {
    const nlohmann::json j = {
        {"scene", job.path},
        {"resolution", {job.settings.width, job.settings.height}},
        {"spp", job.settings.spp},
        {"integrator", outputs.integrator},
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
        {"level_set_bytes", ss.level_set_bytes},
        {"level_set_bytes_per_point",
         ss.level_set_points ? double(ss.level_set_bytes) / double(ss.level_set_points) : 0.0},
        {"level_set_bvh_bytes", ss.level_set_bvh_bytes},
        {"level_set_brick_cache_blocks_per_thread", render::LevelSetGeometry::kBrickCacheSlots},
        {"level_set_brick_cache_bytes_all_threads", render::LevelSetGeometry::brick_cache_bytes()},
        {"level_set_block_builds", stats.trace.march.block_builds},
        {"level_set_build_seconds", job.build.level_set_build_seconds},
        {"level_set_evaluations", stats.trace.march.evaluations},
        {"level_set_core_samples", stats.trace.march.core_samples},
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
                 outputs.integrator.c_str(), job.build.seconds, stats.seconds, rays_per_second);
  }
  if (stats.nan_samples > 0)
    std::fprintf(stderr, "pbls render: warning: %llu samples had non-finite radiance and were counted as black\n",
                 static_cast<unsigned long long>(stats.nan_samples));
  return 0;
}

}  // namespace pbls::app
