/// @file bench_rays.h
/// @brief Primary rays shared by the ray-tracing benchmarks: one ray per
/// pixel through its centre, traced through our scene or handed to OpenVDB
/// (openvdb_reference.h) as the very same floats.
#pragma once

#include "openvdb_reference.h"
#include "pbls/base/timing.h"

#include "render/tracing/camera.h"
#include "render/tracing/scene.h"

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <chrono>
#include <vector>

namespace pbls::app {

/// Row by row, top to bottom.
inline std::vector<BenchRay> camera_rays(const render::Camera& cam) {
  std::vector<BenchRay> rays;
  rays.reserve(size_t(cam.width()) * size_t(cam.height()));
  for (int y = 0; y < cam.height(); ++y)
    for (int x = 0; x < cam.width(); ++x) {
      const render::Ray r = cam.generate_ray(render::Vec2f(float(x) + 0.5f, float(y) + 0.5f), render::Vec2f::Zero());
      rays.push_back({{r.o.x(), r.o.y(), r.o.z()}, {r.d.x(), r.d.y(), r.d.z()}});
    }
  return rays;
}

/// Closest hits of every ray through `scene` with `threads` threads: hit
/// distance per ray (+inf on a miss). Returns the seconds taken.
inline double trace_rays(const render::Scene& scene, const std::vector<BenchRay>& rays, int threads,
                         std::vector<float>& t, render::MarchCounters* counters = nullptr) {
  t.assign(rays.size(), render::kInf);
  tbb::enumerable_thread_specific<render::MarchCounters> local;
  tbb::task_arena arena(threads);
  const auto t0 = Clock::now();
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<size_t>(0, rays.size(), 1024), [&](const tbb::blocked_range<size_t>& r) {
      render::MarchCounters& c = local.local();
      for (size_t i = r.begin(); i != r.end(); ++i) {
        render::Ray ray;
        ray.o = render::Vec3f(rays[i].o[0], rays[i].o[1], rays[i].o[2]);
        ray.d = render::Vec3f(rays[i].d[0], rays[i].d[1], rays[i].d[2]);
        render::SurfaceHit hit;
        // Camera rays, so coherent queries, as the renderer's own camera
        // rays are (Scene::intersect; they use the brick cache from the
        // first sample, docs/tracing.md sec. 2).
        if (scene.intersect(ray, &hit, &c, true)) t[i] = hit.t;
      }
    });
  });
  const double s = seconds_since(t0);
  if (counters) {
    *counters = render::MarchCounters{};
    for (const auto& c : local) *counters += c;
  }
  return s;
}

/// Intersection over union of the rays two traces hit.
inline double hit_iou(const std::vector<float>& a, const std::vector<float>& b) {
  size_t inter = 0, uni = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    const bool ha = a[i] < render::kInf, hb = b[i] < render::kInf;
    inter += ha && hb;
    uni += ha || hb;
  }
  return uni ? double(inter) / double(uni) : 1.0;
}

}  // namespace pbls::app
