#include "render/tracing/renderer.h"
#include "render/imaging/image_diff.h"
#include "pbls/base/timing.h"

#include "pbls/base/error.h"
#include "pbls/base/interrupt.h"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <atomic>
#include <chrono>

namespace pbls::render {

namespace {

struct ThreadTally {
  TraceCounters trace;
  uint64_t nan_samples = 0;
};

}  // namespace

RenderLayers render(const Scene& scene, const Camera& camera, const Filter& filter, const Integrator& integrator,
                    const RenderSettings& s, RenderStats* stats, const ProgressCallback& progress) {
  if (s.width <= 0 || s.height <= 0 || s.width > 65536 || s.height > 65536)
    throw Error("render: the resolution must be between 1x1 and 65536x65536");
  if (s.spp < 1) throw Error("render: spp must be at least 1");
  if (s.tile_size < 1) throw Error("render: tile_size must be at least 1");
  if (camera.width() != s.width || camera.height() != s.height)
    throw Error("render: the camera was set up for another resolution");
  // Moving geometry was placed over the scene's shutter; a camera with
  // another would blur over the wrong interval.
  if (scene.has_motion() && (camera.params().shutter_open != scene.shutter_open() ||
                             camera.params().shutter_close != scene.shutter_close()))
    throw Error("render: the camera's shutter is not the one the scene's moving geometry was built for");
  const auto t0 = Clock::now();
  RenderLayers out;
  out.color = Image(s.width, s.height, 3);
  if (s.variance) out.variance = Image(s.width, s.height, 3);
  if (s.albedo) out.albedo = Image(s.width, s.height, 3);
  if (s.normal) out.normal = Image(s.width, s.height, 3);
  if (s.depth) out.depth = Image(s.width, s.height, 1);
  const bool want_first = s.albedo || s.normal || s.depth;
  const bool shutter = camera.params().has_shutter();

  const int tx = (s.width + s.tile_size - 1) / s.tile_size;
  const int ty = (s.height + s.tile_size - 1) / s.tile_size;
  const int tiles = tx * ty;
  std::atomic<int> done{0};
  tbb::enumerable_thread_specific<ThreadTally> tallies;
  tbb::parallel_for(0, tiles, 1, [&](int tile) {
    // SIGINT (interrupt.h): the rest of the tile and the remaining tiles are
    // skipped, polled once per pixel (a tile at a high sample count takes
    // minutes), and the render throws below, before anything is written.
    if (interrupt_requested()) return;
    ThreadTally& tally = tallies.local();
    Sampler sampler(s.seed, s.spp);
    const int x0 = (tile % tx) * s.tile_size, y0 = (tile / tx) * s.tile_size;
    const int x1 = std::min(x0 + s.tile_size, s.width), y1 = std::min(y0 + s.tile_size, s.height);
    for (int y = y0; y < y1; ++y) {
      for (int x = x0; x < x1; ++x) {
        if (interrupt_requested()) return;
        // Welford's running mean and sum of squared deviations, in double.
        Eigen::Array3d mean = Eigen::Array3d::Zero(), m2 = Eigen::Array3d::Zero();
        Eigen::Array3d albedo = Eigen::Array3d::Zero(), normal = Eigen::Array3d::Zero();
        double depth = 0.0;
        for (int i = 0; i < s.spp; ++i) {
          sampler.start(Vec2i(x, y), i);
          const Vec2f offset = filter.sample(sampler.get_pixel_2d());
          const Vec2f lens = sampler.get_2d();
          // The time over the shutter, drawn only when it is open: a closed
          // shutter leaves every later dimension where it was, so the image
          // is bit-identical to one rendered without a shutter.
          const float time = shutter ? sampler.get_1d() : 0.0f;
          const Ray ray =
              camera.generate_ray(Vec2f(float(x) + 0.5f + offset.x(), float(y) + 0.5f + offset.y()), lens, time);
          FirstHit first;
          Spectrum L = integrator.li(ray, sampler, tally.trace, want_first ? &first : nullptr);
          if (!is_finite(L)) {
            ++tally.nan_samples;
            L = Spectrum::Zero();
          }
          const Eigen::Array3d v = L.cast<double>();
          const Eigen::Array3d delta = v - mean;
          mean += delta / double(i + 1);
          m2 += delta * (v - mean);
          if (want_first) {
            albedo += first.albedo.cast<double>();
            normal += first.normal.array().cast<double>();
            depth += double(first.depth);
          }
        }
        const double n = double(s.spp);
        float* c = out.color.pixel(x, y);
        for (int k = 0; k < 3; ++k) c[k] = float(mean[k]);
        if (s.variance) {
          // Variance of the mean: the sample variance over n.
          float* vv = out.variance.pixel(x, y);
          for (int k = 0; k < 3; ++k) vv[k] = s.spp > 1 ? float(m2[k] / (n - 1.0) / n) : 0.0f;
        }
        if (s.albedo)
          for (int k = 0; k < 3; ++k) out.albedo.pixel(x, y)[k] = float(albedo[k] / n);
        if (s.normal)
          for (int k = 0; k < 3; ++k) out.normal.pixel(x, y)[k] = float(normal[k] / n);
        if (s.depth) out.depth.pixel(x, y)[0] = float(depth / n);
      }
    }
    const int d = done.fetch_add(1) + 1;
    if (progress) progress(double(d) / double(tiles));
  });
  check_interrupt();
  if (stats) {
    *stats = RenderStats{};
    for (const auto& t : tallies) {
      stats->trace += t.trace;
      stats->nan_samples += t.nan_samples;
    }
    stats->samples = uint64_t(s.width) * uint64_t(s.height) * uint64_t(s.spp);
    stats->seconds = seconds_since(t0);
  }
  out.metadata[kSamplesMetadata] = std::to_string(s.spp);  // read by compare_images (image_diff.h)
  out.metadata["pbls:seed"] = std::to_string(s.seed);
  out.metadata["pbls:integrator"] = integrator.name();
  return out;
}

}  // namespace pbls::render
