/// @file vdb.h
/// @brief Interchange with OpenVDB: level-set grids in and out, and the zero
/// set as a polygon mesh through OpenVDB's mesher.
///
/// An OpenVDB level set keeps signed distances on the active voxels of a
/// narrow band (3 voxels each side by default): exactly a point cloud on a
/// lattice, so import is one point per active voxel, at the voxel centre
/// (index-space integer coordinates), with the stored distance as its value.
/// Export samples the Dolbow interpolant at every voxel centre within the
/// band and lets OpenVDB's signed flood fill give the inactive voxels their
/// sign, as OpenVDB's own level-set tools expect.
///
/// This header does not include OpenVDB, so including it stays cheap.
#pragma once

#include "pbls/core/level_set.h"

#include <string>
#include <vector>

namespace pbls {

struct VdbGridInfo {
  std::string name;
  double voxel_size = 0.0;    ///< world units; the grid's transform must be a uniform scale
  size_t active_voxels = 0;   ///< points imported
  size_t active_tiles = 0;    ///< active tiles are not narrow-band voxels and are skipped
  float background = 0.0f;    ///< the band's half-width in world units
};

/// Registers OpenVDB's grid types once per process (thread-safe); every
/// reader and writer of .vdb files calls it first.
void init_openvdb();

/// Reads the level-set grid `grid_name` (empty: the first float grid whose
/// class is level set) of a .vdb file. Throws pbls::Error naming the file
/// for an unreadable file, a missing grid (listing the grids present), a
/// grid that is not a float level set, or a non-uniform voxel size.
PointCloud<3> read_vdb_level_set(const std::string& path, const std::string& grid_name = "",
                                 VdbGridInfo* info = nullptr);

struct VdbExportParams {
  double voxel_size = 0.0;  ///< > 0, world units
  int half_width = 3;       ///< narrow-band half-width in voxels (OpenVDB's default)
  std::string grid_name = "level_set";
};

/// Writes the level set as an OpenVDB level-set grid (atomically). Returns the
/// number of active voxels written.
size_t write_vdb_level_set(const std::string& path, const LevelSet<3>& ls, const VdbExportParams& params);

struct PolygonMesh {
  std::vector<Vec3f> vertices;
  std::vector<std::vector<uint32_t>> faces;  ///< triangles and quads, counter-clockwise seen from outside
  double signed_volume() const;
};

/// The zero set as a mesh: Dolbow phi sampled on voxels of `params`, then
/// OpenVDB's volumeToMesh (adaptivity 0: quads of voxel size; up to 1:
/// fewer, larger polygons where the surface is flat). Faces point outwards.
PolygonMesh zero_set_mesh(const LevelSet<3>& ls, const VdbExportParams& params, double adaptivity = 0.0);

/// Writes a mesh with assimp (format from the extension: .obj, .ply binary,
/// .stl binary), atomically. STL gets quads split into triangles.
void write_mesh(const std::string& path, const PolygonMesh& mesh);

}  // namespace pbls
