// One render job to its files: the stages of render/tracing/pipeline.h.
#include "render/tracing/pipeline.h"

#include "render/imaging/color.h"
#include "render/tracing/film.h"
#include "render/tracing/integrator.h"

#include "pbls/base/atomic_file.h"
#include "pbls/base/error.h"
#include "pbls/base/interrupt.h"

#include <tbb/task_arena.h>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <system_error>
#include <vector>

namespace pbls::render {

namespace {

namespace fs = std::filesystem;

// Stage 1. The processor's errors name the config, display or view; the
// scene file says whose film asked for them.
DisplayProcessor display_processor(const RenderJob& job) {
  try {
    return DisplayProcessor(job.display);
  } catch (const Error& e) {
    throw Error(job.path + ": " + e.what());
  }
}

void create_parent(const std::string& file) {
  const fs::path dir = fs::path(file).parent_path();
  if (dir.empty()) return;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw Error("cannot create the output directory " + dir.string() + ": " + ec.message());
}

}  // namespace

void check_outputs(const RenderJob& job) { display_processor(job); }

RenderOutputs render_job(const RenderJob& job, const RenderOptions& options) {
  if (!job.scene) throw Error("render_job: the job of '" + job.path + "' has no scene");
  const DisplayProcessor display = display_processor(job);
  for (const std::string* f : {&options.exr, &options.png})
    if (!f->empty()) create_parent(*f);

  const Camera camera(options.camera ? *options.camera : job.camera, job.settings.width, job.settings.height);
  const Filter filter(job.filter);
  const auto integrator = make_integrator(job.integrator, *job.scene);
  RenderOutputs out;
  out.integrator = integrator->name();
  auto run = [&] {
    out.layers = render(*job.scene, camera, filter, *integrator, job.settings, &out.stats, options.progress);
  };
  if (options.threads > 0) tbb::task_arena(options.threads).execute(run);
  else run();

  auto& meta = out.layers.metadata;
  meta["pbls:scene"] = job.path;
  meta["pbls:resolution"] = std::to_string(job.settings.width) + "x" + std::to_string(job.settings.height);
  if (options.frame) {
    meta["pbls:frame"] = std::to_string(options.frame->frame);
    char b[40];
    std::snprintf(b, sizeof b, "%.17g", options.frame->time);
    meta["pbls:time"] = b;
  }

  // Everything that can fail short of the file system comes before the
  // first byte is written.
  std::vector<std::uint8_t> png_pixels;
  if (!options.png.empty()) png_pixels = encode_8bit(display.apply(out.layers.color));
  AtomicBatch batch;
  if (!options.exr.empty()) write_exr(options.exr, out.layers, &batch);
  if (!options.png.empty())
    write_png_8bit(options.png, out.layers.color.width(), out.layers.color.height(), 3, png_pixels, &batch);
  // A SIGINT during the writes leaves the old files: the batch is dropped
  // uncommitted and its temporaries removed.
  check_interrupt();
  batch.commit();
  out.exr = options.exr;
  out.png = options.png;
  return out;
}

}  // namespace pbls::render
