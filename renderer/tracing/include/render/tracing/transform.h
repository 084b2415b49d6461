/// @file transform.h
/// @brief Affine object-to-world transforms of shapes and instances.
///
/// x_world = linear * x_object + translation. Normals map by the inverse
/// transpose of `linear`, so non-uniform scales keep them perpendicular to
/// the surface. Ray parameters t are unchanged by a transform when the
/// direction is transformed along with the origin (Embree's convention for
/// instances), which is why the level-set marcher accepts non-unit
/// directions.
#pragma once

#include "render/shading/math.h"

namespace pbls::render {

struct Transform {
  Mat3f linear = Mat3f::Identity();
  Vec3f translation = Vec3f::Zero();

  Vec3f point(const Vec3f& p) const { return linear * p + translation; }
  Vec3f vector(const Vec3f& v) const { return linear * v; }
  /// Unnormalised: callers normalise after summing or interpolating.
  Vec3f normal(const Vec3f& n) const { return linear.inverse().transpose() * n; }
  bool is_identity() const { return linear.isIdentity(0.0f) && translation.isZero(0.0f); }
  /// Throws nothing; a singular transform gives non-finite entries, which
  /// scene construction rejects.
  Transform inverse() const {
    Transform t;
    t.linear = linear.inverse();
    t.translation = -(t.linear * translation);
    return t;
  }
  /// this after other: (this * other)(x) = this(other(x)).
  Transform operator*(const Transform& other) const {
    Transform t;
    t.linear = linear * other.linear;
    t.translation = linear * other.translation + translation;
    return t;
  }
  static Transform translate(const Vec3f& v) {
    Transform t;
    t.translation = v;
    return t;
  }
  static Transform scale(const Vec3f& s) {
    Transform t;
    t.linear = s.asDiagonal();
    return t;
  }
  /// Right-handed rotation by `degrees` about `axis` (need not be unit).
  static Transform rotate(const Vec3f& axis, float degrees) {
    Transform t;
    t.linear = Eigen::AngleAxisf(degrees * kPi / 180.0f, axis.normalized()).toRotationMatrix();
    return t;
  }
};

}  // namespace pbls::render
