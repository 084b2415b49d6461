/// @file ply.h
/// @brief Point clouds as PLY files: the level-set point cache format.
///
/// Written as binary little-endian PLY with one `vertex` element holding
/// float x, y, z, the signed distance as float `value`, when present
/// float `radius` and float vx, vy, vz, then the caller's extra float
/// properties (PlyInfo::extra, e.g. a fluid cache's `density`). Any point-cloud tool that reads PLY
/// (CloudCompare, MeshLab, Houdini, Blender importers) shows the points with
/// `value` as a scalar field. 2D clouds are written with z = 0.
///
/// Reading accepts ascii and both binary byte orders, every PLY scalar type,
/// extra properties and elements (skipped, or returned in PlyInfo::extra),
/// and the value under the names
/// value, phi, sdf, distance or scalar_value. Errors name the file and the
/// header line or the vertex index.
#pragma once

#include "pbls/core/point_cloud.h"

#include <iosfwd>
#include <map>
#include <string>
#include <vector>

namespace pbls {

struct PlyInfo {
  /// Header comments of the form `comment key value`, e.g. kernel_radius.
  std::map<std::string, std::string> comments;
  /// Per-vertex float properties beyond the cloud's own, one value a
  /// vertex. Written after the cloud's properties in name order (each
  /// must have cloud.size() values and a name the cloud's properties do
  /// not use); on reading, every scalar vertex property the cloud did not
  /// take, converted to float (not validated: the caller knows what the
  /// values mean).
  std::map<std::string, std::vector<float>> extra;
};

/// Writes atomically (a temporary file in the same directory, then rename).
template <int D>
void write_ply(const std::string& path, const PointCloud<D>& cloud, const PlyInfo& info = {});

/// Reads a cloud; validates it (non-finite input names the vertex index).
/// For D = 2 the z coordinate is ignored. Without require_value a file with
/// no distance property reads with values 0 (velocity point files).
template <int D>
PointCloud<D> read_ply(const std::string& path, PlyInfo* info = nullptr, bool require_value = true);
/// The same from a stream (seekable: the vertex count is checked against
/// what is left of it), `path` naming it in errors. The fuzz target reads
/// its inputs from memory through this (tests/fuzz/fuzz_ply.cpp).
template <int D>
PointCloud<D> read_ply(std::istream& in, const std::string& path, PlyInfo* info = nullptr,
                       bool require_value = true);

extern template void write_ply(const std::string&, const PointCloud<2>&, const PlyInfo&);
extern template void write_ply(const std::string&, const PointCloud<3>&, const PlyInfo&);
extern template PointCloud<2> read_ply(const std::string&, PlyInfo*, bool);
extern template PointCloud<3> read_ply(const std::string&, PlyInfo*, bool);
extern template PointCloud<2> read_ply(std::istream&, const std::string&, PlyInfo*, bool);
extern template PointCloud<3> read_ply(std::istream&, const std::string&, PlyInfo*, bool);

}  // namespace pbls
