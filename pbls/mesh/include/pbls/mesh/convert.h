/// @file convert.h
/// @brief Triangle mesh to point-based level set (thesis ch. 5), with the
/// true signed distance at every point.
///
/// Pipeline (each stage timed):
///   load       read_mesh(): assimp, triangulation, merged vertices
///   validate   repair_mesh(): degenerate faces, orientation, holes counted
///   bvh        triangle BVH, winding-number moments, pseudo-normals
///   sizing     the spacing field h(x) (adaptivity, mesh_sizing.h)
///   surface    vertices, edge and face samples, offsets (mesh_sampling.h)
///   band       octree band (or volume) candidates
///   distance   exact unsigned distance (BVH closest point) of every
///              candidate and offset, the band test, and the sign by winding
///              number (or pseudo-normal); surface samples are 0. Two exact
///              shortcuts: a neighbour's distance plus the gap bounds each
///              closest-point search, and on meshes with integer winding
///              numbers a point inside a recent point's empty ball takes its
///              sign (MeshDistance::integer_winding)
///   level_set  LevelSet<3>: sort into cell order, MLS fit of every point
/// The thesis assigns offset samples the value of their offset and marches
/// the rest (sec. 3.2); here every value is the distance to the mesh itself,
/// so sharp edges (sec. 5.1, fig. 5.2) need no per-model tuning and no march.
///
/// The kernel radius of each point is radius_factor times its local spacing;
/// the level set's default radius is radius_factor * H. Every stage is
/// parallel (oneTBB) and deterministic: the cloud is identical, point for
/// point and bit for bit, for any number of threads.
#pragma once

#include "pbls/core/level_set.h"
#include "pbls/mesh/distance.h"
#include "pbls/mesh/sampling.h"
#include "pbls/io/ply.h"

#include <string>

namespace pbls {

struct MeshConvertParams {
  double spacing = 0.0;        ///< coarse spacing H; 0: chosen from `points`
  size_t points = 0;           ///< target point count when spacing is 0; both 0: H = box diagonal / 100
  double radius_factor = 2.0;  ///< kernel radius / local spacing
  SizingParams sizing;         ///< adaptivity; sizing.spacing is set to H
  MeshSamplingParams sampling; ///< offsets, band (in units of H) or volume, jitter, seed
  SignMethod sign = SignMethod::Winding;
  WindingParams winding;
  RepairParams repair;
  FitParams fit;               ///< passed on to the level set
};

struct ConversionTimes {
  double load = 0, validate = 0, bvh = 0, sizing = 0, surface = 0, band = 0, distance = 0, level_set = 0;
  double total() const { return load + validate + bvh + sizing + surface + band + distance + level_set; }
};

struct ConversionStats {
  double spacing = 0.0;          ///< H
  double finest_spacing = 0.0;   ///< H / 2^levels
  double kernel_radius = 0.0;    ///< radius_factor * H, the level set's default radius
  size_t points = 0;
  size_t by_kind[kSampleKinds] = {};
  size_t by_level[9] = {};       ///< points per refinement level (spacing H / 2^l)
  size_t candidates = 0;         ///< band candidates before the exact band test
  size_t inside = 0;             ///< points with a negative value
  int budget_iterations = 0;     ///< counting passes spent choosing H for `points`
  SizingStats sizing;
  size_t count(SampleKind k) const { return by_kind[size_t(k)]; }
};

struct MeshConversion {
  PointCloud<3> cloud;  ///< values are signed distances (negative inside), radius per point
  MeshReport report;
  ConversionStats stats;
  ConversionTimes times;
  LevelSetParams level_set_params;  ///< radius = kernel radius; the fit parameters
  bool cached = false;              ///< level_set_from_mesh read the cloud from its cache
  std::string cache_file;           ///< level_set_from_mesh: the cache entry read or written ("" without a cache)
  std::string cache_error;          ///< level_set_from_mesh: why the entry could not be written ("" if it was)
  /// Header comments for write_ply: kernel_radius, spacing, finest_spacing,
  /// points, sign, and the source when known.
  PlyInfo ply_info() const;
};

/// Converts a mesh that repair_mesh() has seen (orientation outward). The
/// report is copied into the result. Throws pbls::Error for bad parameters.
MeshConversion convert_mesh(const TriangleMesh& mesh, const MeshConvertParams& params,
                            const MeshReport& report = {});

/// load_mesh() then convert_mesh(), with load and validate times. The
/// repaired mesh is moved into `repaired` when given (for accuracy checks).
MeshConversion convert_mesh_file(const std::string& path, const MeshConvertParams& params,
                                 TriangleMesh* repaired = nullptr);

/// The entry point for scene files: the level set of a mesh file. With a
/// non-empty cache_dir, the converted cloud is kept there as
/// "<cache_dir>/<file stem>-<key>.ply" (key: mesh_conversion_key) and read
/// back instead of converting when present. `info`, if given, receives the
/// conversion (times.level_set included; cloud left empty; on a cache hit
/// only stats.kernel_radius, stats.points and times.level_set are set).
/// A cache entry that cannot be written (read-only or full disk) is not an
/// error: the level set is returned and info->cache_error says why.
LevelSet<3> level_set_from_mesh(const std::string& path, const MeshConvertParams& params,
                                const std::string& cache_dir = "", MeshConversion* info = nullptr);

/// 16 hex digits: FNV-1a (64 bit) of the file's bytes, every conversion
/// parameter and a format version. Equal keys mean equal clouds.
std::string mesh_conversion_key(const std::string& path, const MeshConvertParams& params);

/// The spacing H that MeshConvertParams resolves to for this mesh: `spacing`
/// if set; else, for a point budget, the H whose point count (counted without
/// signs) is within 3% of it, by a secant search on log N against log H.
double resolve_spacing(const TriangleMesh& mesh, const MeshDistance& distance, const MeshConvertParams& params,
                       int* iterations = nullptr);

}  // namespace pbls
