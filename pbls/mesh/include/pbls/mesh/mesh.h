/// @file mesh.h
/// @brief Triangle meshes: the data, reading any format assimp knows, and the
/// report of what loading and repair did to it. The one mesh type and loader
/// of the project: the conversion to level sets (convert.h) and the
/// renderer's mesh shapes both read files through read_mesh().
///
/// Thesis ch. 5 starts from "consistent face normals"; real files rarely give
/// them. Loading therefore has two halves: read_mesh() turns a file into
/// triangles over merged vertices (assimp triangulates polygons and joins
/// identical vertices; we then weld equal positions across assimp's separate
/// meshes), and repair_mesh() (repair.h) checks and fixes what the
/// conversion depends on. load_mesh() does both.
///
/// Coordinates are kept in double: the distance and winding-number queries
/// that decide every sample's value subtract nearby vertices, and assimp's
/// float input is exactly representable in double, so a renderer that casts
/// them back to float gets the file's coordinates bit for bit.
#pragma once

#include "pbls/core/types.h"

#include <Eigen/Geometry>

#include <array>
#include <cstddef>
#include <string>
#include <vector>

namespace pbls {

using Face = std::array<uint32_t, 3>;
using BoxD = Eigen::AlignedBox<double, 3>;

struct TriangleMesh {
  std::vector<Vec3d> vertices;
  std::vector<Face> faces;  ///< counter-clockwise seen from outside after repair

  size_t num_vertices() const { return vertices.size(); }
  size_t num_faces() const { return faces.size(); }
  bool empty() const { return faces.empty(); }
  const Vec3d& corner(size_t f, int k) const { return vertices[faces[f][size_t(k)]]; }
  /// (v1 - v0) x (v2 - v0): twice the area times the unit normal.
  Vec3d area_vector(size_t f) const { return (corner(f, 1) - corner(f, 0)).cross(corner(f, 2) - corner(f, 0)); }
  double area(size_t f) const { return 0.5 * area_vector(f).norm(); }
  double total_area() const;
  BoxD bounds() const;
};

/// What a renderer shades with and the conversion does not use: normals and
/// texture coordinates per face corner, entry 3 f + k for corner k of face f.
/// Per corner rather than per vertex because the position weld joins
/// vertices that a file keeps apart exactly where these differ (a crease, a
/// texture seam). Each array is empty or holds 3 num_faces() entries.
struct MeshShading {
  std::vector<Vec3f> normals;  ///< unit
  std::vector<Vec2f> uvs;      ///< the file's first set of texture coordinates
};

/// What loading and repair found and changed. Every repair is counted, so a
/// caller can print it and a test can check it.
struct MeshReport {
  std::string source;               ///< path, or a name for generated meshes
  size_t input_vertices = 0;        ///< as the reader produced them, before merging
  size_t input_faces = 0;           ///< polygons as read (before triangulation)
  size_t polygons_split = 0;        ///< input faces with more than 3 corners
  size_t non_triangles_dropped = 0; ///< point and line primitives, ignored
  size_t vertices_merged = 0;       ///< duplicates joined (assimp, then our weld)
  size_t unreferenced_vertices = 0; ///< vertices no face uses, removed
  size_t degenerate_faces = 0;      ///< zero-area faces (or repeated corners), dropped
  size_t duplicate_faces = 0;       ///< second copies of a face, dropped
  size_t patches = 0;               ///< connected through manifold edges
  size_t faces_reoriented = 0;      ///< flipped to agree with their patch
  size_t patches_inverted = 0;      ///< whole patches flipped to face outward
  size_t cavities = 0;              ///< patches inside an odd number of others, facing inward
  size_t non_orientable_patches = 0;///< no consistent orientation exists (Moebius-like)
  size_t boundary_edges = 0;        ///< edges of one face: the mesh has holes
  size_t non_manifold_edges = 0;    ///< edges of three or more faces
  size_t triangles = 0;             ///< faces after repair

  bool closed() const { return boundary_edges == 0 && non_manifold_edges == 0; }
  /// One line per repair or warning, empty for a clean closed mesh.
  std::vector<std::string> notes() const;
};

/// Reads a mesh with assimp: polygons triangulated (aiProcess_Triangulate),
/// identical vertices joined (aiProcess_JoinIdenticalVertices, normals and
/// texture coordinates removed first so that only positions decide), node
/// transforms applied; then vertices at bit-identical positions are welded
/// across assimp's meshes. Throws pbls::Error:
///  - "PATH: cannot read mesh: <assimp's message>" for a missing or unreadable file;
///  - "PATH: mesh N, vertex I has a non-finite coordinate ..." (I is the index
///    in the file's vertex list for OFF and PLY, whose readers keep it);
///  - "PATH: the file holds no triangles" for an empty mesh.
/// Does not repair; see load_mesh().
///
/// With `shading`, also fills it for rendering: the file's normals, or where
/// the file has none smooth ones (aiProcess_GenSmoothNormals), and its
/// texture coordinates; an attribute some of the file's meshes lack is left
/// out for all. Point and line primitives are then dropped by assimp
/// (aiProcess_SortByPType) and normals and texture coordinates take part in
/// assimp's join, as a renderer wants; the weld still joins by position, so
/// the triangles are the same, but the report's merge counts may differ
/// from a read without shading. assimp's smooth normal is the normalised sum
/// of the unit normals of the faces around a position when the reader gives
/// it one vertex per face corner (OBJ, STL); readers that share vertices
/// (OFF, PLY) leave each vertex with the normal of one of its faces. That
/// is what the renderer has always shaded with (the mesh regression image
/// depends on it), so it is kept.
TriangleMesh read_mesh(const std::string& path, MeshReport* report = nullptr, MeshShading* shading = nullptr);

/// read_mesh() followed by repair_mesh() (repair.h).
TriangleMesh load_mesh(const std::string& path, MeshReport* report = nullptr);
/// load_mesh() of a file's bytes held in memory, read as the file `name`
/// would be (the format from its extension; errors name it). For the fuzz
/// target (tests/fuzz/fuzz_mesh.cpp): no file system in the loop.
TriangleMesh load_mesh_from_memory(const void* data, size_t size, const std::string& name,
                                   MeshReport* report = nullptr);

/// Writes an ASCII OFF file (atomically). For tests and for exporting
/// generated meshes.
void write_off(const std::string& path, const TriangleMesh& mesh);

}  // namespace pbls
