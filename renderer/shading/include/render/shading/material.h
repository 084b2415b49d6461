/// @file material.h
/// @brief The BSDF interface of every material.
///
/// All directions are in the local shading frame (z = shading normal, which
/// points out of the object) and point away from the surface. wo.z() < 0
/// means the path arrived from inside the object (refraction): dielectrics
/// handle both sides; opaque materials return zero below the surface, and
/// the integrator shades the back of a surface with a two_sided() material
/// by turning the frame towards the arriving ray.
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
  /// two_sided: see two_sided(); ignored (false) for materials with an
  /// interior.
  explicit Material(bool two_sided = true) : two_sided_(two_sided) {}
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

  /// True for materials that separate an inside from an outside
  /// (dielectrics): the integrator keeps the frame's orientation (the
  /// normal points out of the object) and tracks the medium a path is in.
  virtual bool has_interior() const { return false; }
  /// Beer-Lambert absorption coefficient sigma_a of the interior, per
  /// channel, in 1 / scene unit: radiance crossing a length t inside is
  /// scaled by exp(-sigma_a t). Zero for materials without an interior.
  virtual Spectrum absorption() const { return Spectrum::Zero(); }
  /// Opaque materials: whether a ray arriving at the back of a surface
  /// (against its outward normal) sees the same BSDF as at the front, as
  /// Cycles and pbrt shade by default. Always false with an interior.
  bool two_sided() const { return two_sided_ && !has_interior(); }

 private:
  bool two_sided_;
};

using MaterialPtr = std::shared_ptr<const Material>;

}  // namespace pbls::render
