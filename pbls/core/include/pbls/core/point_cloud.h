/// @file point_cloud.h
/// @brief Scattered signed distance samples, stored as a structure of arrays.
///
/// A point-based level set (thesis ch. 2) is a cloud of points x_j carrying
/// signed distance samples s_j, negative inside. Positions are kept one array
/// per coordinate so that neighbour searches read them with SIMD loads.
/// Per-point kernel radius and velocity are optional. They are present when
/// enabled (enable_radius(), enable_velocity(), which also works on an empty
/// cloud that is filled by push_back() later) or when their arrays were
/// assigned whole; absent, the level set uses its default radius and there
/// is no velocity.
#pragma once

#include "pbls/core/types.h"

#include <array>
#include <string>
#include <vector>

namespace pbls {

template <int D>
struct PointCloud {
  std::array<std::vector<float>, D> pos;        ///< pos[k][i]: coordinate k of point i
  std::vector<float> value;                     ///< signed distance sample s_i
  std::vector<float> radius;                    ///< optional per-point kernel radius
  std::array<std::vector<float>, D> velocity;   ///< optional, all D arrays or none

  bool radius_enabled = false;
  bool velocity_enabled = false;

  size_t size() const { return value.size(); }
  bool empty() const { return value.empty(); }
  bool has_radius() const { return radius_enabled || !radius.empty(); }
  bool has_velocity() const { return velocity_enabled || !velocity[0].empty(); }

  Vec<D> position(size_t i) const {
    Vec<D> p;
    for (int k = 0; k < D; ++k) p[k] = pos[k][i];
    return p;
  }
  void set_position(size_t i, const Vec<D>& p) {
    for (int k = 0; k < D; ++k) pos[k][i] = p[k];
  }
  Vec<D> velocity_of(size_t i) const {
    Vec<D> v;
    for (int k = 0; k < D; ++k) v[k] = velocity[k][i];
    return v;
  }

  void reserve(size_t n);
  void clear();
  /// Appends a point; radius and velocity arrays, when present, get `r` and `v`.
  void push_back(const Vec<D>& p, float s, float r = 0.0f, const Vec<D>& v = Vec<D>::Zero());
  /// Adds a per-point radius array filled with r (no-op if present).
  void enable_radius(float r);
  /// Adds velocity arrays filled with zero (no-op if present).
  void enable_velocity();
  /// Appends every point of another cloud. Optional arrays present in either
  /// cloud are kept; the missing side is filled with `default_radius` / zero.
  void append(const PointCloud& other, float default_radius = 0.0f);

  Box<D> bounds() const;

  /// Throws pbls::Error naming the first bad point: non-finite position,
  /// value, radius or velocity; a non-positive radius; arrays of mismatched
  /// length. `what` names the cloud in the message (a file name, say).
  void validate(const std::string& what = "point cloud") const;

  /// Reorders all arrays so that new point i is old point perm[i].
  void permute(const std::vector<uint32_t>& perm);
};

extern template struct PointCloud<1>;
extern template struct PointCloud<2>;
extern template struct PointCloud<3>;

}  // namespace pbls
