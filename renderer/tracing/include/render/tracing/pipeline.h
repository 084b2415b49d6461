/// @file pipeline.h
/// @brief One render job, from a loaded scene to its files: the only place a
/// still (`pbls render`), a sequence frame (sequence.h) or a test renders a
/// scene file's job.
///
/// render_job runs these stages, in this order:
///   1. check: the display transform (OpenColorIO config, display, view,
///      exposure) is built, so that a display the config lacks fails before
///      any work, not after the render;
///   2. directories: the output files' directories are created;
///   3. render: camera (the job's, or the one the options give), filter and
///      integrator from the job, render() with the job's settings, in the
///      calling thread's TBB arena or one of `threads` threads;
///   4. stamp: the EXR header gets pbls:scene, pbls:resolution and, for a
///      sequence frame, pbls:frame and pbls:time (17 digits: the double
///      reads back exactly), beside render()'s pbls:spp, pbls:seed and
///      pbls:integrator;
///   5. encode: the colour layer through the display transform to 8 bits;
///   6. write: the linear EXR (every layer the film asks for) and the
///      display PNG, each to a temporary beside its target, then both
///      renamed together, EXR first and PNG last (pbls::AtomicBatch). A
///      sequence treats a frame whose EXR and PNG both exist as done, so the
///      PNG must be the last file to appear.
/// Any error throws pbls::Error and leaves both targets as they were: no
/// file is half-written and no output of this job appears alone (at worst
/// stage 2 leaves an empty directory).
///
/// The image depends on the job and the camera only: render() is
/// bit-identical for any thread count (renderer.h).
#pragma once

#include "render/tracing/camera.h"
#include "render/tracing/renderer.h"
#include "render/tracing/scene_file.h"

#include <optional>
#include <string>

namespace pbls::render {

/// A sequence frame's place on the sequence's clock.
struct FrameStamp {
  int frame = 0;
  double time = 0.0;  ///< seconds
};

struct RenderOptions {
  /// Where the linear EXR and the display PNG go; an empty path is not
  /// written (a test that needs only the layers leaves both empty).
  std::string exr, png;
  /// Rendered from in place of job.camera: a sequence in which only the
  /// camera moves builds one job and renders every frame from it.
  std::optional<CameraParams> camera;
  /// Set for a sequence frame: recorded in the EXR header.
  std::optional<FrameStamp> frame;
  /// The fraction of tiles done, from worker threads (thread-safe).
  ProgressCallback progress;
  /// 0: the calling thread's TBB arena; n > 0: a task arena of n threads.
  int threads = 0;
};

struct RenderOutputs {
  /// The layers written, with the EXR header's metadata.
  RenderLayers layers;
  RenderStats stats;
  std::string integrator;  ///< the integrator's name
  std::string exr, png;    ///< the files written (the options' paths)

  /// Rays traced per second of render time; 0 for an instant render.
  double rays_per_second() const {
    return stats.seconds > 0.0 ? double(stats.trace.rays) / stats.seconds : 0.0;
  }
};

/// Renders the job and writes its outputs (see the file comment). pbls::Error
/// for a display transform the OCIO config lacks (naming the scene file),
/// an output directory that cannot be created, settings out of range, or a
/// file that cannot be written (naming it).
RenderOutputs render_job(const RenderJob& job, const RenderOptions& options = {});

/// Stage 1 alone, for a caller that writes files of its own before the
/// first render_job (a sequence's point caches): pbls::Error as render_job
/// would give. Needs no built scene (LoadOptions::build = false suffices).
void check_outputs(const RenderJob& job);

}  // namespace pbls::render
