/// @file camera.h
/// @brief Look-at cameras: pinhole, and thin lens for depth of field.
///
/// Film coordinates are continuous pixel positions: (0, 0) is the top-left
/// corner of the image, (width, height) the bottom-right, so pixel (x, y)
/// covers [x, x + 1) x [y, y + 1). The field of view is vertical.
///
/// The shutter is open over [shutter_open, shutter_close], seconds relative
/// to the frame's time (the instant the scene was built for). A ray's time
/// in [0, 1] is its place in that interval (docs/tracing.md sec. 4); an
/// interval of zero length means no motion blur, and no sample is drawn
/// for the time then, so such a render is bit-identical to one without a
/// shutter.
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
  float shutter_open = 0.0f;      ///< seconds relative to the frame's time
  float shutter_close = 0.0f;     ///< >= shutter_open; equal: no motion blur
  bool has_shutter() const { return shutter_close > shutter_open; }
  /// The instant, seconds relative to the frame, of ray time u in [0, 1].
  float shutter_time(float u) const { return shutter_open + u * (shutter_close - shutter_open); }
};

class Camera {
 public:
  /// Throws pbls::Error for a degenerate frame (eye == target, up parallel
  /// to the view direction), a field of view outside (0, 180) degrees, a
  /// negative aperture, a shutter that is not finite or closes before it
  /// opens, or a non-positive image size.
  Camera(const CameraParams& params, int width, int height);

  /// Primary ray through film position `film` (pixels). lens_u in [0, 1)^2
  /// picks the point on the lens (ignored by a pinhole). Unit direction.
  /// `time_u` in [0, 1) is the ray's time over the shutter (Ray::time).
  Ray generate_ray(const Vec2f& film, const Vec2f& lens_u, float time_u = 0.0f) const;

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
