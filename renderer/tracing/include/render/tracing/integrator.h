/// @file integrator.h
/// @brief Light transport: the unidirectional path tracer, and primary-hit
/// integrators (normals, depth) for checks and speed measurements.
///
/// An integrator estimates the radiance arriving along one camera ray and
/// reports what the first surface seen along it is (for the albedo, normal
/// and depth layers). It draws its random numbers from the sampler in a
/// fixed order per bounce, so its result depends only on the sampler's
/// (seed, pixel, sample index).
#pragma once

#include "render/tracing/level_set_geometry.h"
#include "render/shading/math.h"
#include "render/shading/sampler.h"
#include "render/tracing/scene.h"

#include <memory>
#include <string>
#include <vector>

namespace pbls::render {

struct IntegratorParams {
  std::string type = "path";  ///< one of integrator_names()
  int max_depth = 8;          ///< scattering events on a path (0: emitters seen directly only)
  int rr_depth = 3;           ///< Russian roulette from this many scattering events on
};

/// The valid types, in the order of their documentation: "path, normals,
/// depth" (the registry is in the scene-file reader, with each kind's keys).
std::string integrator_names();

/// What the camera ray saw first (zero where it escaped).
struct FirstHit {
  Spectrum albedo = Spectrum::Zero();
  Vec3f normal = Vec3f::Zero();
  float depth = 0.0f;
};

/// Work counted while integrating, per thread; summed by the render loop.
struct TraceCounters {
  uint64_t rays = 0;         ///< closest-hit and shadow rays
  MarchCounters march;       ///< level-set marching inside those rays
  TraceCounters& operator+=(const TraceCounters& o) {
    rays += o.rays;
    march += o.march;
    return *this;
  }
};

class Integrator {
 public:
  virtual ~Integrator() = default;
  /// Radiance arriving at the camera along `ray` (unit direction).
  virtual Spectrum li(const Ray& ray, Sampler& sampler, TraceCounters& counters, FirstHit* first) const = 0;
  virtual std::string name() const = 0;
};

/// Builds the integrator for `scene` (which must outlive it). Throws
/// pbls::Error for an unknown type (the message lists the valid ones) or
/// parameters out of range.
std::unique_ptr<Integrator> make_integrator(const IntegratorParams& params, const Scene& scene);

/// Power heuristic with exponent 2 (Veach 1997, sec. 9.2.4): the weight of a
/// sample drawn with density pa when pb could also have drawn it.
/// Written as 1 / (1 + (pb / pa)^2) so that large densities cannot
/// overflow into inf / inf.
inline float power_heuristic(float pa, float pb) {
  if (!(pa > 0.0f)) return 0.0f;
  if (!(pb > 0.0f)) return 1.0f;
  if (pa == kInf) return pb == kInf ? 0.5f : 1.0f;
  const float r = pb / pa;
  return 1.0f / (1.0f + r * r);
}

}  // namespace pbls::render
