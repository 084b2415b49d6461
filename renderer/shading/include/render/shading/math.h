/// @file math.h
/// @brief Vectors, colours, rays and local frames used throughout the renderer.
///
/// Colour is linear RGB with Rec. 709 primaries (the scene-linear space of
/// the shipped OpenColorIO config). Directions in a Frame's local coordinates
/// have z along the frame's normal.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cmath>
#include <cstdint>
#include <limits>

namespace pbls::render {

using Vec2f = Eigen::Vector2f;
using Vec3f = Eigen::Vector3f;
using Vec2i = Eigen::Vector2i;
using Mat3f = Eigen::Matrix3f;
using Spectrum = Eigen::Array3f;

constexpr float kPi = 3.14159265358979323846f;
constexpr float kInvPi = 1.0f / kPi;
constexpr float kInf = std::numeric_limits<float>::infinity();

inline float luminance(const Spectrum& s) { return 0.2126f * s[0] + 0.7152f * s[1] + 0.0722f * s[2]; }
inline bool is_black(const Spectrum& s) { return s[0] == 0.0f && s[1] == 0.0f && s[2] == 0.0f; }
inline bool is_finite(const Spectrum& s) {
  return std::isfinite(s[0]) && std::isfinite(s[1]) && std::isfinite(s[2]);
}

struct Ray {
  Vec3f o = Vec3f::Zero();
  Vec3f d = Vec3f(0, 0, 1);  ///< need not be unit length; t is in units of |d|
  float tmin = 0.0f;
  float tmax = kInf;
  float time = 0.0f;  ///< in [0, 1] over the shutter interval
  Vec3f at(float t) const { return o + t * d; }
};

/// Orthonormal basis around a unit normal n (Duff et al. 2017, "Building an
/// Orthonormal Basis, Revisited", JCGT 6(1)): branchless and continuous
/// except across n.z = 0's sign flip.
struct Frame {
  Vec3f s, t, n;
  Frame() : s(1, 0, 0), t(0, 1, 0), n(0, 0, 1) {}
  explicit Frame(const Vec3f& nn) : n(nn) {
    const float sign = std::copysign(1.0f, n.z());
    const float a = -1.0f / (sign + n.z());
    const float b = n.x() * n.y() * a;
    s = Vec3f(1.0f + sign * n.x() * n.x() * a, sign * b, -sign * n.x());
    t = Vec3f(b, sign + n.y() * n.y() * a, -n.y());
  }
  Vec3f to_local(const Vec3f& v) const { return Vec3f(v.dot(s), v.dot(t), v.dot(n)); }
  Vec3f to_world(const Vec3f& v) const { return v.x() * s + v.y() * t + v.z() * n; }
};

/// A surface point found by a ray. Normals point out of the object (the side
/// where the level set is positive, or a mesh's front side); they are not
/// flipped towards the ray.
struct SurfaceHit {
  float t = kInf;
  Vec3f p = Vec3f::Zero();
  Vec3f ng = Vec3f(0, 0, 1);  ///< geometric normal, unit
  Vec3f ns = Vec3f(0, 0, 1);  ///< shading normal, unit
  Vec2f uv = Vec2f::Zero();
  uint32_t geom_id = 0xFFFFFFFFu;
  uint32_t prim_id = 0xFFFFFFFFu;
  int material = -1;  ///< index into the scene's materials
  int emitter = -1;   ///< index into the scene's lights if the surface emits
  bool valid() const { return t < kInf; }
};

}  // namespace pbls::render
