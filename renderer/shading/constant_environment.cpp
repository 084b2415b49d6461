#include "render/shading/lights.h"
#include "render/shading/warp.h"
#include "validate.h"

namespace pbls::render {

ConstantEnvironment::ConstantEnvironment(const Spectrum& radiance) : radiance_(radiance) {
  detail::check_nonnegative_spectrum("constant environment", "radiance", radiance);
}

std::optional<LightSample> ConstantEnvironment::sample(const Vec3f&, const Vec2f& u) const {
  LightSample s;
  s.wi = square_to_uniform_sphere(u);
  s.radiance = radiance_;
  s.pdf = uniform_sphere_pdf();
  return s;
}

float ConstantEnvironment::pdf(const Vec3f&, const Vec3f&, const Vec3f&, const Vec3f&) const {
  return uniform_sphere_pdf();
}

float ConstantEnvironment::power(float scene_radius) const {
  // Flux into the scene's bounding disk, integrated over all directions:
  // pi r^2 int L dOmega.
  return luminance(radiance_) * 4.0f * kPi * kPi * scene_radius * scene_radius;
}

}  // namespace pbls::render
