/// @file shapes.h
/// @brief Analytic signed distance shapes, for tests, benchmarks and scenes.
///
/// Every shape's sdf() is an exact signed distance (negative inside) except
/// the Boolean combinations, which are the usual min/max bounds: still
/// 1-Lipschitz and exact outside a union, which is all sampling needs.
/// Gradients and mean curvatures are analytic where noted, else central
/// differences in double (accurate to about 1e-8, far below what tests ask).
#pragma once

#include "pbls/core/types.h"

#include <Eigen/Geometry>

#include <memory>
#include <string>
#include <vector>

namespace pbls {

template <int D>
class Shape {
 public:
  virtual ~Shape() = default;
  virtual double sdf(const VecD<D>& x) const = 0;
  /// Gradient of sdf (unit length where sdf is a true distance).
  virtual VecD<D> gradient(const VecD<D>& x) const;
  /// div(grad sdf / |grad sdf|): the sum of principal curvatures of the
  /// level set through x (2/r on a sphere, 1/r on a circle).
  virtual double mean_curvature(const VecD<D>& x) const;
  /// A box containing the shape (the region where sdf <= 0).
  virtual Box<D> bounds() const = 0;
  /// Exact volume (area in 2D, length in 1D), or a negative number if unknown.
  virtual double volume() const { return -1.0; }
  virtual std::string name() const = 0;

  float sdf(const Vec<D>& x) const { return float(sdf(VecD<D>(x.template cast<double>()))); }
};

template <int D>
using ShapePtr = std::shared_ptr<const Shape<D>>;

/// Ball (a disk in 2D, an interval in 1D).
template <int D>
class Sphere : public Shape<D> {
 public:
  Sphere(const VecD<D>& center, double radius);
  double sdf(const VecD<D>& x) const override;
  VecD<D> gradient(const VecD<D>& x) const override;
  double mean_curvature(const VecD<D>& x) const override;
  Box<D> bounds() const override;
  double volume() const override;
  std::string name() const override { return "sphere"; }
  const VecD<D>& center() const { return c_; }
  double radius() const { return r_; }

 private:
  VecD<D> c_;
  double r_;
};

/// Axis-aligned box with half extents `half` (wrap in Transformed to rotate).
template <int D>
class BoxShape : public Shape<D> {
 public:
  BoxShape(const VecD<D>& center, const VecD<D>& half);
  double sdf(const VecD<D>& x) const override;
  Box<D> bounds() const override;
  double volume() const override;
  std::string name() const override { return "box"; }

 private:
  VecD<D> c_, h_;
};

/// Torus about the z axis: major radius R (centre to tube centre), minor r.
class Torus : public Shape<3> {
 public:
  Torus(const Vec3d& center, double major, double minor);
  double sdf(const Vec3d& x) const override;
  Vec3d gradient(const Vec3d& x) const override;
  /// Level sets of the torus sdf are tori of tube radius rho = r + sdf, so
  /// kappa = 1/rho + (q - R) / (rho q), q the distance from the axis.
  double mean_curvature(const Vec3d& x) const override;
  Box<3> bounds() const override;
  double volume() const override;
  std::string name() const override { return "torus"; }

 private:
  Vec3d c_;
  double R_, r_;
};

/// Segment [a, b] swept by a ball of radius r.
template <int D>
class Capsule : public Shape<D> {
 public:
  Capsule(const VecD<D>& a, const VecD<D>& b, double radius);
  double sdf(const VecD<D>& x) const override;
  Box<D> bounds() const override;
  double volume() const override;
  std::string name() const override { return "capsule"; }

 private:
  VecD<D> a_, b_;
  double r_;
};

/// Rigid motion of a shape: sdf(x) = inner.sdf(R^T (x - t)).
template <int D>
class Transformed : public Shape<D> {
 public:
  using Rot = Eigen::Matrix<double, D, D>;
  Transformed(ShapePtr<D> inner, const Rot& rotation, const VecD<D>& translation);
  double sdf(const VecD<D>& x) const override;
  VecD<D> gradient(const VecD<D>& x) const override;
  double mean_curvature(const VecD<D>& x) const override;
  Box<D> bounds() const override;
  double volume() const override { return inner_->volume(); }
  std::string name() const override { return inner_->name(); }

 private:
  ShapePtr<D> inner_;
  Rot R_;
  VecD<D> t_;
};

enum class CsgOp { Union, Intersection, Difference };

/// min (union), max (intersection), max(a, -b) (difference) of two shapes.
template <int D>
class Csg : public Shape<D> {
 public:
  Csg(CsgOp op, ShapePtr<D> a, ShapePtr<D> b);
  double sdf(const VecD<D>& x) const override;
  Box<D> bounds() const override;
  std::string name() const override;

 private:
  CsgOp op_;
  ShapePtr<D> a_, b_;
};

extern template class Shape<1>;
extern template class Shape<2>;
extern template class Shape<3>;
extern template class Sphere<1>;
extern template class Sphere<2>;
extern template class Sphere<3>;
extern template class BoxShape<2>;
extern template class BoxShape<3>;
extern template class Capsule<2>;
extern template class Capsule<3>;
extern template class Transformed<2>;
extern template class Transformed<3>;
extern template class Csg<1>;
extern template class Csg<2>;
extern template class Csg<3>;

}  // namespace pbls
