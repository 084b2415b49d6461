#include "pbls/core/shapes.h"

#include "pbls/base/error.h"

#include <cmath>
#include <numbers>

namespace pbls {

namespace {
template <int D>
Box<D> box_of(const VecD<D>& lo, const VecD<D>& hi) {
  Box<D> b;
  b.lo = lo.template cast<float>();
  b.hi = hi.template cast<float>();
  return b;
}
// Volume of the unit ball in D dimensions.
constexpr double unit_ball(int d) { return d == 1 ? 2.0 : (d == 2 ? std::numbers::pi : 4.0 / 3.0 * std::numbers::pi); }
}  // namespace

// ---------------------------------------------------------------- Shape ----

template <int D>
VecD<D> Shape<D>::gradient(const VecD<D>& x) const {
  // Central differences; step 1e-6 balances truncation (h^2 f''') and
  // rounding (eps / h) for O(1) coordinates.
  const double h = 1e-6;
  VecD<D> g;
  for (int k = 0; k < D; ++k) {
    VecD<D> a = x, b = x;
    a[k] += h;
    b[k] -= h;
    g[k] = (sdf(a) - sdf(b)) / (2.0 * h);
  }
  return g;
}

template <int D>
double Shape<D>::mean_curvature(const VecD<D>& x) const {
  // div of the unit normal by central differences of gradient(); step 1e-4
  // because gradient() itself carries ~1e-10 of rounding.
  const double h = 1e-4;
  double div = 0.0;
  for (int k = 0; k < D; ++k) {
    VecD<D> a = x, b = x;
    a[k] += h;
    b[k] -= h;
    div += (gradient(a).normalized()[k] - gradient(b).normalized()[k]) / (2.0 * h);
  }
  return div;
}

// --------------------------------------------------------------- Sphere ----

template <int D>
Sphere<D>::Sphere(const VecD<D>& center, double radius) : c_(center), r_(radius) {
  if (!(radius > 0.0)) throw Error("sphere: radius must be positive");
}
template <int D>
double Sphere<D>::sdf(const VecD<D>& x) const { return (x - c_).norm() - r_; }
template <int D>
VecD<D> Sphere<D>::gradient(const VecD<D>& x) const {
  const VecD<D> d = x - c_;
  const double n = d.norm();
  if (n == 0.0) return VecD<D>::Zero();
  return d / n;
}
template <int D>
double Sphere<D>::mean_curvature(const VecD<D>& x) const {
  const double n = (x - c_).norm();
  return n > 0.0 ? double(D - 1) / n : 0.0;
}
template <int D>
Box<D> Sphere<D>::bounds() const {
  return box_of<D>(c_.array() - r_, c_.array() + r_);
}
template <int D>
double Sphere<D>::volume() const { return unit_ball(D) * std::pow(r_, D); }

// ------------------------------------------------------------------ Box ----

template <int D>
BoxShape<D>::BoxShape(const VecD<D>& center, const VecD<D>& half) : c_(center), h_(half) {
  if (!((half.array() > 0.0).all())) throw Error("box: half extents must be positive");
}
template <int D>
double BoxShape<D>::sdf(const VecD<D>& x) const {
  const VecD<D> q = (x - c_).cwiseAbs() - h_;
  return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
}
template <int D>
Box<D> BoxShape<D>::bounds() const { return box_of<D>(c_ - h_, c_ + h_); }
template <int D>
double BoxShape<D>::volume() const { return (2.0 * h_).prod(); }

// ---------------------------------------------------------------- Torus ----

Torus::Torus(const Vec3d& center, double major, double minor) : c_(center), R_(major), r_(minor) {
  if (!(minor > 0.0 && major > minor)) throw Error("torus: need major > minor > 0");
}
double Torus::sdf(const Vec3d& x) const {
  const Vec3d p = x - c_;
  const double q = std::hypot(p.x(), p.y()) - R_;
  return std::hypot(q, p.z()) - r_;
}
Vec3d Torus::gradient(const Vec3d& x) const {
  const Vec3d p = x - c_;
  const double rho_xy = std::hypot(p.x(), p.y());
  if (rho_xy == 0.0) return Vec3d(0, 0, p.z() > 0 ? 1 : -1);
  // Nearest point on the tube's centre circle, then the radial direction.
  const Vec3d on_circle(p.x() / rho_xy * R_, p.y() / rho_xy * R_, 0.0);
  const Vec3d d = p - on_circle;
  const double n = d.norm();
  return n > 0.0 ? Vec3d(d / n) : Vec3d::Zero();
}
double Torus::mean_curvature(const Vec3d& x) const {
  const Vec3d p = x - c_;
  const double q = std::hypot(p.x(), p.y());
  const double rho = sdf(x) + r_;
  if (rho <= 0.0 || q <= 0.0) return 0.0;
  return 1.0 / rho + (q - R_) / (rho * q);
}
Box<3> Torus::bounds() const {
  const Vec3d e(R_ + r_, R_ + r_, r_);
  return box_of<3>(c_ - e, c_ + e);
}
double Torus::volume() const { return 2.0 * std::numbers::pi * std::numbers::pi * R_ * r_ * r_; }

// -------------------------------------------------------------- Capsule ----

template <int D>
Capsule<D>::Capsule(const VecD<D>& a, const VecD<D>& b, double radius) : a_(a), b_(b), r_(radius) {
  if (!(radius > 0.0)) throw Error("capsule: radius must be positive");
}
template <int D>
double Capsule<D>::sdf(const VecD<D>& x) const {
  const VecD<D> ab = b_ - a_, ax = x - a_;
  const double l2 = ab.squaredNorm();
  const double t = l2 > 0.0 ? std::clamp(ax.dot(ab) / l2, 0.0, 1.0) : 0.0;
  return (ax - t * ab).norm() - r_;
}
template <int D>
Box<D> Capsule<D>::bounds() const {
  return box_of<D>(a_.cwiseMin(b_).array() - r_, a_.cwiseMax(b_).array() + r_);
}
template <int D>
double Capsule<D>::volume() const {
  const double L = (b_ - a_).norm();
  if constexpr (D == 2) return 2.0 * r_ * L + std::numbers::pi * r_ * r_;
  else return std::numbers::pi * r_ * r_ * L + unit_ball(3) * r_ * r_ * r_;
}

// ---------------------------------------------------------- Transformed ----

template <int D>
Transformed<D>::Transformed(ShapePtr<D> inner, const Rot& rotation, const VecD<D>& translation)
    : inner_(std::move(inner)), R_(rotation), t_(translation) {}
template <int D>
double Transformed<D>::sdf(const VecD<D>& x) const { return inner_->sdf(VecD<D>(R_.transpose() * (x - t_))); }
template <int D>
VecD<D> Transformed<D>::gradient(const VecD<D>& x) const {
  return R_ * inner_->gradient(VecD<D>(R_.transpose() * (x - t_)));
}
template <int D>
double Transformed<D>::mean_curvature(const VecD<D>& x) const {
  return inner_->mean_curvature(VecD<D>(R_.transpose() * (x - t_)));
}
template <int D>
Box<D> Transformed<D>::bounds() const {
  const Box<D> b = inner_->bounds();
  Box<D> out;
  for (int corner = 0; corner < (1 << D); ++corner) {
    VecD<D> p;
    for (int k = 0; k < D; ++k) p[k] = (corner >> k) & 1 ? b.hi[k] : b.lo[k];
    out.extend(Vec<D>((R_ * p + t_).template cast<float>()));
  }
  return out;
}

// ------------------------------------------------------------------ Csg ----

template <int D>
Csg<D>::Csg(CsgOp op, ShapePtr<D> a, ShapePtr<D> b) : op_(op), a_(std::move(a)), b_(std::move(b)) {}
template <int D>
double Csg<D>::sdf(const VecD<D>& x) const {
  const double a = a_->sdf(x), b = b_->sdf(x);
  switch (op_) {
    case CsgOp::Union: return std::min(a, b);
    case CsgOp::Intersection: return std::max(a, b);
    case CsgOp::Difference: return std::max(a, -b);
  }
  return a;
}
template <int D>
Box<D> Csg<D>::bounds() const {
  Box<D> b = a_->bounds();
  if (op_ == CsgOp::Union) b.extend(b_->bounds());
  if (op_ == CsgOp::Intersection) {
    const Box<D> c = b_->bounds();
    b.lo = b.lo.cwiseMax(c.lo);
    b.hi = b.hi.cwiseMin(c.hi);
  }
  return b;
}
template <int D>
std::string Csg<D>::name() const {
  const char* n[] = {"union", "intersection", "difference"};
  return n[int(op_)];
}

template class Shape<1>;
template class Shape<2>;
template class Shape<3>;
template class Sphere<1>;
template class Sphere<2>;
template class Sphere<3>;
template class BoxShape<2>;
template class BoxShape<3>;
template class Capsule<2>;
template class Capsule<3>;
template class Transformed<2>;
template class Transformed<3>;
template class Csg<1>;
template class Csg<2>;
template class Csg<3>;

}  // namespace pbls
