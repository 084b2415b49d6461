/// @file renderer.h
/// @brief The render loop: tiles in parallel (oneTBB), filter-importance-
/// sampled camera rays, per-pixel means and the variance of each mean.
///
/// Determinism: a pixel's samples are drawn from the sampler keyed by
/// (seed, pixel, sample index) and accumulated by one task in a fixed
/// order, and pixels never share samples, so the image is bit-identical for
/// any number of threads and any tile schedule.
#pragma once

#include "render/tracing/camera.h"
#include "render/tracing/film.h"
#include "render/imaging/image.h"
#include "render/tracing/integrator.h"
#include "render/tracing/scene.h"

#include <functional>

namespace pbls::render {

struct RenderSettings {
  int width = 640, height = 480;
  int spp = 16;
  uint64_t seed = 0;
  int tile_size = 16;
  bool variance = false, albedo = false, normal = false, depth = false;  ///< optional layers
};

struct RenderStats {
  double seconds = 0.0;
  uint64_t samples = 0;      ///< camera samples
  uint64_t nan_samples = 0;  ///< samples whose radiance was not finite; counted as black
  TraceCounters trace;
};

/// Called from worker threads with the fraction of tiles done; must be
/// thread-safe. The render cannot be cancelled through it.
using ProgressCallback = std::function<void(double)>;

/// Renders with the integrator into the requested layers. Uses the calling
/// thread's TBB arena (limit its concurrency with tbb::global_control or a
/// task_arena). Throws pbls::Error for settings out of range.
RenderLayers render(const Scene& scene, const Camera& camera, const Filter& filter, const Integrator& integrator,
                    const RenderSettings& settings, RenderStats* stats = nullptr,
                    const ProgressCallback& progress = {});

}  // namespace pbls::render
