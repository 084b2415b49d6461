/// @file surface_samples.h
/// @brief The set P of thesis sec. 3.2: points on the zero set with normals,
/// made by copying the near-interface points of a level set and projecting
/// the copies onto phi = 0.
///
/// Near-interface points are those with a neighbour of the opposite sign
/// within their kernel radius (a value of exactly 0 counts as on the
/// interface). A copy at x is projected by repeated steps along the Dolbow
/// gradient of eq. 2.11 (Alexa et al. 2001, "Point set surfaces", move to the
/// surface along the local gradient and repeat):
///   x <- x - phi(x) g(x) / |g(x)|^2,
/// a Newton step for phi along g, with each step capped at max_step * R so
/// that a poor gradient far from the surface cannot throw the point away.
/// The iteration stops when |phi(x)| <= tolerance * R, or when a step falls
/// below the float resolution of x (the residual is then recorded); copies
/// that leave the level set's support, meet a vanishing gradient or run out
/// of iterations are dropped and counted. The normal stored with a sample is
/// g / |g| at its final position (pointing to increasing phi, i.e. outward).
#pragma once

#include "pbls/core/level_set.h"

#include <array>
#include <vector>

namespace pbls {

template <int D>
struct SurfaceSamples {
  std::array<std::vector<float>, D> pos;
  std::array<std::vector<float>, D> normal;  ///< unit, outward (towards phi > 0)
  /// When the sample was made (0: initially; resampling stamps later ones).
  /// Resampling keeps older samples first, so samples that were carried
  /// exactly by the flow are the last to go.
  std::vector<uint32_t> generation;

  size_t size() const { return generation.size(); }
  bool empty() const { return generation.empty(); }
  Vec<D> position(size_t i) const {
    Vec<D> p;
    for (int k = 0; k < D; ++k) p[k] = pos[k][i];
    return p;
  }
  Vec<D> normal_of(size_t i) const {
    Vec<D> n;
    for (int k = 0; k < D; ++k) n[k] = normal[k][i];
    return n;
  }
  void set(size_t i, const Vec<D>& p, const Vec<D>& n) {
    for (int k = 0; k < D; ++k) {
      pos[k][i] = p[k];
      normal[k][i] = n[k];
    }
  }
  void push_back(const Vec<D>& p, const Vec<D>& n, uint32_t gen) {
    for (int k = 0; k < D; ++k) {
      pos[k].push_back(p[k]);
      normal[k].push_back(n[k]);
    }
    generation.push_back(gen);
  }
  void reserve(size_t n) {
    for (int k = 0; k < D; ++k) {
      pos[k].reserve(n);
      normal[k].reserve(n);
    }
    generation.reserve(n);
  }
  void clear() {
    for (int k = 0; k < D; ++k) {
      pos[k].clear();
      normal[k].clear();
    }
    generation.clear();
  }
  /// Keeps the samples with keep[i] true, in order.
  void compact(const std::vector<char>& keep);
  /// The positions as a point cloud (values 0), e.g. to build a grid over P.
  PointCloud<D> as_cloud() const;
};

struct ProjectionParams {
  float tolerance = 1e-5f;  ///< converged when |phi| <= tolerance * R
  int max_iterations = 30;
  float max_step = 0.5f;    ///< longest single step, times R
};

struct ProjectionReport {
  size_t candidates = 0;      ///< copies attempted
  size_t projected = 0;       ///< copies kept in P
  size_t failed = 0;          ///< dropped: left the support, zero gradient, or no convergence
  size_t float_limited = 0;   ///< kept, stopped by float resolution above the tolerance
  int max_iterations = 0;     ///< most iterations any kept copy needed
  float max_residual = 0.0f;  ///< largest |phi| at a kept sample
};

/// Projects x onto the zero set of ls; returns false (x undefined) on
/// failure. On success *normal (if given) is the unit Dolbow gradient there.
template <int D>
bool project_to_zero_set(const LevelSet<D>& ls, Vec<D>& x, Vec<D>* normal, const ProjectionParams& params,
                         int* iterations = nullptr, float* residual = nullptr, bool* float_limited = nullptr);

/// Indices (in ls.points() order) of the points with a neighbour of the
/// opposite sign within their kernel radius.
template <int D>
std::vector<uint32_t> near_interface_points(const LevelSet<D>& ls);

/// Mean curvature (average of the principal curvatures, 1/r on a sphere of
/// radius r, positive where the surface is convex towards its normal) of
/// each sample, from its neighbours' normals: the normal curvature towards a
/// neighbour q is (n_q - n_p) . (q - p) / |q - p|^2, exact on a sphere, and
/// its average over the same-side neighbours (normals within 60 degrees)
/// within `radius` approximates the mean of the normal curvatures over
/// directions, (k1 + k2) / 2. 0 for a sample with no such neighbour.
template <int D>
std::vector<float> estimate_curvatures(const SurfaceSamples<D>& P, float radius);

/// The set P: copies of the near-interface points projected onto phi = 0,
/// in parallel (deterministic: sample i comes from the i-th near-interface
/// point that projected). `origin`, if given, receives each sample's point.
template <int D>
SurfaceSamples<D> project_near_interface(const LevelSet<D>& ls, const ProjectionParams& params = {},
                                         ProjectionReport* report = nullptr, std::vector<uint32_t>* origin = nullptr,
                                         uint32_t generation = 0);

extern template std::vector<float> estimate_curvatures(const SurfaceSamples<2>&, float);
extern template std::vector<float> estimate_curvatures(const SurfaceSamples<3>&, float);
extern template struct SurfaceSamples<2>;
extern template struct SurfaceSamples<3>;

}  // namespace pbls
