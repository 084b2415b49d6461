/// @file openvdb_reference.h
/// @brief OpenVDB's side of `pbls bench vs-openvdb`: its grid level sets
/// built, advected and ray-traced with its own best tools, so the two
/// representations are measured on the same surfaces and rays in one run.
/// OpenVDB's headers stay inside openvdb_reference.cpp.
#pragma once

#include <array>
#include <cstddef>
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

struct VdbTraceResult {
  size_t active_voxels = 0;
  size_t bytes = 0;               ///< the grid's memUsage()
  double build_seconds = 0.0;     ///< building the grid from the shape
  double trace_seconds = 0.0;     ///< median over the repetitions
  double rays_per_second = 0.0;
  std::vector<float> t;           ///< hit distance per ray, +inf on a miss
};

/// Level set of the torus (major R, minor r, about z through the origin) on
/// voxels of size h, half-width `half_width` voxels, from the exact
/// distance; traced with tools::LevelSetRayIntersector (one per thread).
VdbTraceResult openvdb_trace_torus(double R, double r, double h, int half_width, const std::vector<BenchRay>& rays,
                                   int threads, int repetitions);

/// The same for a triangle mesh, converted with tools::meshToLevelSet.
VdbTraceResult openvdb_trace_mesh(const BenchMesh& mesh, double h, int half_width, const std::vector<BenchRay>& rays,
                                  int threads, int repetitions);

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

/// Enright's deformation test (DESIGN.md sec. 5) with
/// tools::LevelSetAdvection, HJWENO5 in space and TVD-RK3 in time, the
/// tracker renormalising with HJWENO5 / TVD-RK1, on voxels of size h.
VdbEnrightResult openvdb_enright(double h, int threads);

}  // namespace pbls::app
