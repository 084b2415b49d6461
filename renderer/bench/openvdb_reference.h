/// @file openvdb_reference.h
/// @brief OpenVDB's side of `pbls bench render` and `pbls bench vs-openvdb`:
/// its grid level sets built, advected and ray-traced with its own best
/// tools, so the two representations are measured on the same surfaces and
/// rays in one run. OpenVDB's headers stay inside openvdb_reference.cpp.
#pragma once

#include <array>
#include <cstddef>
#include <functional>
#include <memory>
#include <vector>

namespace pbls::app {

struct BenchRay {
  std::array<float, 3> o, d;  ///< d unit length
};

/// A triangle mesh for OpenVDB's mesh-to-level-set conversion.
struct BenchMesh {
  std::vector<std::array<float, 3>> vertices;
  std::vector<std::array<unsigned, 3>> triangles;
};

/// What tracing a set of rays found: per ray, the hit distance (+inf on a
/// miss), and the hit point and unit normal (zero on a miss).
struct BenchHits {
  std::vector<float> t;
  std::vector<std::array<float, 3>> point, normal;
};

/// A narrow-band FloatGrid level set (OpenVDB's GRID_LEVEL_SET class) and
/// its tools::LevelSetRayIntersector.
class VdbLevelSet {
 public:
  /// Exact distances at the voxel centres (voxel size h) within
  /// `half_width` voxels of the zero set of `sdf`, a 1-Lipschitz signed
  /// distance (negative inside) whose zero set lies in [lo, hi]; the rest
  /// is flood-filled with the sign. Blocks of 8^3 voxels are skipped when
  /// the distance at their centre proves them outside the band.
  static VdbLevelSet from_sdf(const std::function<double(double, double, double)>& sdf,
                              const std::array<double, 3>& lo, const std::array<double, 3>& hi, double h,
                              int half_width);
  /// tools::meshToLevelSet of a triangle mesh at voxel size h.
  static VdbLevelSet from_mesh(const BenchMesh& mesh, double h, int half_width, int threads);

  size_t active_voxels() const;
  size_t bytes() const;  ///< the grid's memUsage()
  double build_seconds() const { return build_seconds_; }

  /// Traces every ray once with `threads` threads (one intersector per
  /// thread: they hold value accessors); returns the seconds taken.
  /// `secant_iterations` (0 to kMaxSecantIterations) is the Iterations
  /// parameter of tools::LinearSearchImpl: 0, OpenVDB's default, takes one
  /// linear interpolation between the two samples that bracket the zero;
  /// each further iteration is a secant step on the trilinear interpolant.
  double trace(const std::vector<BenchRay>& rays, int threads, BenchHits& out, int secant_iterations = 0) const;
  static constexpr int kMaxSecantIterations = 4;

 private:
  struct Impl;
  std::shared_ptr<const Impl> impl_;
  double build_seconds_ = 0.0;
};

struct VdbEnrightResult {
  double voxel_size = 0.0;
  size_t active_voxels_t0 = 0;
  size_t bytes_t0 = 0;
  double volume_t0 = 0.0;
  double volume_loss_t1_5 = 0.0;  ///< fraction of the initial volume
  double volume_loss_t3 = 0.0;
  double shape_error_t3 = 0.0;    ///< largest distance of the t = 3 zero set from the initial sphere
  double seconds = 0.0;
  int steps = 0;
};

/// Enright's deformation test (docs/reference-tests.md sec. 2) with
/// tools::LevelSetAdvection, HJWENO5 in space and TVD-RK3 in time, the
/// tracker renormalising with HJWENO5 / TVD-RK1, on voxels of size h.
VdbEnrightResult openvdb_enright(double h, int threads);

}  // namespace pbls::app
