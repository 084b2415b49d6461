/// @file material.h
/// @brief The BSDF interface of every material.
///
/// All directions are in the local shading frame (z = shading normal, which
/// points out of the object) and point away from the surface. wo.z() < 0
/// means the path arrived from inside the object (refraction): dielectrics
/// handle both sides; opaque materials return zero below the surface.
#pragma once

#include "render/shading/math.h"

#include <memory>
#include <optional>
#include <string>

namespace pbls::render {

struct BsdfSample {
  Vec3f wi = Vec3f(0, 0, 1);
  /// f(wo, wi) |cos theta_i| / pdf: the path throughput multiplier.
  Spectrum weight = Spectrum::Zero();
  /// Solid-angle density of wi; for a delta lobe, the probability of having
  /// chosen that lobe (used only for Russian roulette and bookkeeping).
  float pdf = 0.0f;
  bool delta = false;
  /// Relative index of refraction crossed (eta_t / eta_i), 1 for reflection.
  float eta = 1.0f;
};

class Material {
 public:
  virtual ~Material() = default;
  /// f(wo, wi) |cos theta_i|; zero for delta lobes.
  virtual Spectrum eval(const Vec3f& wo, const Vec3f& wi) const = 0;
  /// Solid-angle pdf with which sample() returns wi; zero for delta lobes.
  virtual float pdf(const Vec3f& wo, const Vec3f& wi) const = 0;
  /// u_lobe picks a lobe, u the direction within it. Empty if no direction.
  virtual std::optional<BsdfSample> sample(const Vec3f& wo, float u_lobe, const Vec2f& u) const = 0;
  /// True when every lobe is a delta (no next-event estimation possible).
  virtual bool is_delta() const { return false; }
  /// Hemispherical reflectance estimate for the albedo output layer.
  virtual Spectrum albedo() const = 0;
  virtual std::string type() const = 0;
};

using MaterialPtr = std::shared_ptr<const Material>;

}  // namespace pbls::render
