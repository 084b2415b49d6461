/// @file camera.h
/// @brief Look-at cameras: pinhole, and thin lens for depth of field.
///
/// Film coordinates are continuous pixel positions: (0, 0) is the top-left
/// corner of the image, (width, height) the bottom-right, so pixel (x, y)
/// covers [x, x + 1) x [y, y + 1). The field of view is vertical.
#pragma once

#include "render/shading/math.h"

#include <string>

namespace pbls::render {

struct CameraParams {
  Vec3f eye = Vec3f(0, 0, 5);
  Vec3f target = Vec3f::Zero();
  Vec3f up = Vec3f(0, 1, 0);
  float fov_degrees = 40.0f;      ///< vertical, in (0, 180)
  float aperture_radius = 0.0f;   ///< lens radius, world units; 0 is a pinhole
  float focus_distance = 0.0f;    ///< along the view axis; 0 means |target - eye|
};

class Camera {
 public:
  /// Throws pbls::Error for a degenerate frame (eye == target, up parallel
  /// to the view direction), a field of view outside (0, 180) degrees, a
  /// negative aperture or a non-positive image size.
  Camera(const CameraParams& params, int width, int height);

  /// Primary ray through film position `film` (pixels). lens_u in [0, 1)^2
  /// picks the point on the lens (ignored by a pinhole). Unit direction.
  Ray generate_ray(const Vec2f& film, const Vec2f& lens_u) const;

  const CameraParams& params() const { return p_; }
  bool is_pinhole() const { return p_.aperture_radius == 0.0f; }
  int width() const { return w_; }
  int height() const { return h_; }
  const Vec3f& forward() const { return forward_; }

 private:
  CameraParams p_;
  int w_, h_;
  Vec3f forward_, right_, up_;
  float tan_half_, aspect_, focus_;
};

}  // namespace pbls::render
