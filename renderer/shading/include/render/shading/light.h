/// @file light.h
/// @brief The emitter interface: area lights (quads, spheres), a directional
/// sun, and environments (constant or an importance-sampled HDR map).
#pragma once

#include "render/shading/math.h"

#include <memory>
#include <optional>
#include <string>

namespace pbls::render {

struct LightSample {
  Vec3f wi = Vec3f(0, 0, 1);  ///< unit direction from the shading point towards the light
  float dist = kInf;          ///< distance to the sampled point (kInf for sun and environment)
  Spectrum radiance = Spectrum::Zero();  ///< emitted radiance arriving along -wi (not divided by pdf)
  float pdf = 0.0f;           ///< solid-angle density at the shading point; 1 for delta lights
  bool delta = false;         ///< sun: cannot be hit by BSDF rays, no MIS
};

class Light {
 public:
  virtual ~Light() = default;
  /// Samples a direction towards the light as seen from p.
  virtual std::optional<LightSample> sample(const Vec3f& p, const Vec2f& u) const = 0;
  /// Solid-angle density with which sample(p, .) would have produced the
  /// direction wi that reached point `on_light` (with unit normal n_light) on
  /// this light; for environments `on_light` and n_light are unused.
  virtual float pdf(const Vec3f& p, const Vec3f& wi, const Vec3f& on_light, const Vec3f& n_light) const = 0;
  /// Radiance leaving the light's surface point with normal n towards -wi
  /// (area lights: one-sided, zero behind), or arriving from direction wi
  /// (environments).
  virtual Spectrum radiance(const Vec3f& wi, const Vec3f& n) const = 0;
  virtual bool is_environment() const { return false; }
  virtual bool is_delta() const { return false; }
  /// Total emitted power estimate (for light selection probabilities);
  /// `scene_radius` bounds the scene for sun and environment power.
  virtual float power(float scene_radius) const = 0;
  virtual std::string type() const = 0;
};

using LightPtr = std::shared_ptr<const Light>;

}  // namespace pbls::render
