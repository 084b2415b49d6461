#include "render/tracing/camera.h"
#include "render/shading/warp.h"

#include "pbls/base/error.h"

#include <cmath>

namespace pbls::render {

Camera::Camera(const CameraParams& params, int width, int height) : p_(params), w_(width), h_(height) {
  if (width <= 0 || height <= 0) throw Error("camera: the image size must be positive");
  if (!p_.eye.allFinite() || !p_.target.allFinite() || !p_.up.allFinite())
    throw Error("camera: eye, target and up must be finite");
  const Vec3f view = p_.target - p_.eye;
  if (!(view.norm() > 0.0f)) throw Error("camera: eye and target coincide");
  forward_ = view.normalized();
  const Vec3f r = forward_.cross(p_.up);
  if (!(r.norm() > 1e-6f * p_.up.norm())) throw Error("camera: up is parallel to the view direction");
  right_ = r.normalized();
  up_ = right_.cross(forward_);
  if (!(p_.fov_degrees > 0.0f && p_.fov_degrees < 180.0f))
    throw Error("camera: fov must be in (0, 180) degrees");
  if (!(p_.aperture_radius >= 0.0f) || !std::isfinite(p_.aperture_radius))
    throw Error("camera: aperture must be finite and non-negative");
  if (!(p_.focus_distance >= 0.0f) || !std::isfinite(p_.focus_distance))
    throw Error("camera: focus_distance must be finite and non-negative");
  if (!std::isfinite(p_.shutter_open) || !std::isfinite(p_.shutter_close))
    throw Error("camera: the shutter's open and close times must be finite");
  if (!(p_.shutter_close >= p_.shutter_open)) throw Error("camera: the shutter closes before it opens");
  tan_half_ = std::tan(0.5f * p_.fov_degrees * kPi / 180.0f);
  aspect_ = float(width) / float(height);
  focus_ = p_.focus_distance > 0.0f ? p_.focus_distance : view.norm();
}

Ray Camera::generate_ray(const Vec2f& film, const Vec2f& lens_u, float time_u) const {
  const float sx = (2.0f * film.x() / float(w_) - 1.0f) * tan_half_ * aspect_;
  const float sy = (1.0f - 2.0f * film.y() / float(h_)) * tan_half_;
  const Vec3f dir = forward_ + sx * right_ + sy * up_;  // forward component 1
  Ray ray;
  ray.time = time_u;
  if (p_.aperture_radius == 0.0f) {
    ray.o = p_.eye;
    ray.d = dir.normalized();
    return ray;
  }
  // Thin lens: every ray through the lens meets the pinhole ray on the plane
  // of focus, focus_ along the view axis.
  const Vec3f focus_point = p_.eye + focus_ * dir;
  const Vec2f disk = square_to_concentric_disk(lens_u) * p_.aperture_radius;
  ray.o = p_.eye + disk.x() * right_ + disk.y() * up_;
  ray.d = (focus_point - ray.o).normalized();
  return ray;
}

}  // namespace pbls::render
