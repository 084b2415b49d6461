/// @file types.h
/// @brief Vector types and compile-time sizes shared by the whole library.
///
/// The library is written once for dimension D in {1, 2, 3}: the fluid
/// experiments of thesis ch. 7 are 1D and 2D, everything else is 3D.
/// Positions, values and fit coefficients are stored in float (the renderer
/// traces float rays; float keeps the per-point record at 56 bytes in 3D);
/// least-squares systems are assembled and solved in double.
#pragma once

#include <Eigen/Core>

#include <cstddef>
#include <cstdint>
#include <limits>

namespace pbls {

template <int D>
using Vec = Eigen::Matrix<float, D, 1>;
template <int D>
using VecD = Eigen::Matrix<double, D, 1>;
template <int D>
using Mat = Eigen::Matrix<float, D, D>;

using Vec2f = Vec<2>;
using Vec3f = Vec<3>;
using Vec3d = VecD<3>;

/// Number of distinct entries of a symmetric D x D matrix.
constexpr int sym_size(int d) { return d * (d + 1) / 2; }

/// Coefficients of a quadratic polynomial in D variables: 1 + D + D(D+1)/2.
constexpr int quadratic_size(int d) { return 1 + d + sym_size(d); }

/// Coefficients of a linear polynomial in D variables.
constexpr int linear_size(int d) { return 1 + d; }

/// Axis-aligned box.
template <int D>
struct Box {
  Vec<D> lo = Vec<D>::Constant(std::numeric_limits<float>::infinity());
  Vec<D> hi = Vec<D>::Constant(-std::numeric_limits<float>::infinity());

  bool empty() const { return (lo.array() > hi.array()).any(); }
  void extend(const Vec<D>& p) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  void extend(const Box& b) {
    lo = lo.cwiseMin(b.lo);
    hi = hi.cwiseMax(b.hi);
  }
  Vec<D> extent() const { return hi - lo; }
  Vec<D> center() const { return 0.5f * (lo + hi); }
  bool contains(const Vec<D>& p) const {
    return (p.array() >= lo.array()).all() && (p.array() <= hi.array()).all();
  }
};

}  // namespace pbls
