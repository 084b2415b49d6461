/// @file velocity.h
/// @brief Velocity fields from other programs' files, for advection
/// (advection.h): OpenVDB vector grids (Houdini, Blender, FLIP and SPH
/// solvers write them) and PLY point files with velocities.
///
/// OpenVDB (read_vdb_velocity): a float vector grid (vec3s), one file or one
/// file per frame. The grid's transform maps world positions to index space
/// and is honoured as it is (any affine map: a velocity is a world-space
/// vector and is used as stored). Sampling follows the grid's class:
///  - GRID_STAGGERED (a MAC grid: component a of voxel ijk lives on the face
///    at ijk - e_a / 2): each component trilinearly from its own faces
///    (OpenVDB's StaggeredBoxSampler);
///  - any other class: trilinear at the voxel centres (BoxSampler).
/// Both reproduce a field linear in x exactly. Outside the active voxels the
/// grid's background value is used (0 for a fluid solver's grid), as OpenVDB
/// tools do. The Jacobian that carries normals is the central difference of
/// the sampled field over one voxel along each world axis (the slope of the
/// trilinear interpolant across the voxel; exact for a linear field).
///
/// A per-frame pattern has one run of '#' for the frame number, zero-padded
/// to the run's length (vel.####.vdb: vel.0001.vdb, ...), the convention of
/// Houdini and Blender. Frame f holds the velocity at time
/// (f - first_frame) / fps; between frames the velocity is interpolated
/// linearly in time; before the first frame the first is used. Frames are
/// read when the field is made: every consecutive frame from first_frame
/// on; a time beyond the last one found is an error naming the missing file.
///
/// Errors (pbls::Error, naming the file and grid): no such file, no grid of
/// that name (the grids present are listed), a grid that is not a float
/// vector grid (a scalar or level-set grid), a non-finite value (its voxel
/// and world position), a missing first frame.
///
/// PLY (read_ply_velocity): points with float vx, vy, vz (ply.h; a value
/// property is not needed), interpolated by the MLS machinery of
/// SampledField (velocity_field.h): a quadratic fit per component at every
/// point, blended by Dolbow's weighted average. Kernel radius: the argument,
/// else the file's `comment kernel_radius`; missing both is an error.
#pragma once

#include "pbls/evolution/velocity_field.h"

#include <string>

namespace pbls {

struct VdbVelocityParams {
  std::string grid;     ///< grid name; empty: the first float vector grid
  double fps = 24.0;    ///< frames per second of a per-frame pattern
  int first_frame = 0;  ///< the frame at time 0
};

/// One .vdb file (a steady field) or a pattern with '#'s (one per frame).
VelocityFieldPtr<3> read_vdb_velocity(const std::string& path, const VdbVelocityParams& params = {});

/// Whether `path` is a per-frame pattern (holds a '#').
bool is_frame_pattern(const std::string& path);
/// The pattern's file for frame f (pbls::Error if f does not fit the run
/// of '#', e.g. a negative frame).
std::string frame_path(const std::string& pattern, int frame);

/// A steady field from a PLY file with vx, vy, vz; radius 0: the file's
/// kernel_radius comment.
VelocityFieldPtr<3> read_ply_velocity(const std::string& path, float radius = 0.0f);

/// Installs the readers above for make_velocity_field's `vdb` and `points`
/// fields (set_velocity_file_reader, velocity_field.h). Idempotent.
void install_velocity_readers();

}  // namespace pbls
