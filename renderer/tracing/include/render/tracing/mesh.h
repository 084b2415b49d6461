/// @file mesh.h
/// @brief Indexed triangle meshes: loading through assimp, and an analytic
/// torus triangulation for the benchmark.
#pragma once

#include "render/shading/math.h"
#include "render/tracing/transform.h"

#include <cstdint>
#include <string>
#include <vector>

namespace pbls::render {

struct TriangleMesh {
  std::vector<Vec3f> positions;
  std::vector<Vec3f> normals;   ///< per vertex, unit; empty: flat shading
  std::vector<Vec2f> uvs;       ///< per vertex; may be empty
  std::vector<uint32_t> indices;  ///< three per triangle, counter-clockwise seen from the front
  size_t num_triangles() const { return indices.size() / 3; }
  /// Applies xf to positions and normals (normals renormalised).
  void transform(const Transform& xf);
};

/// Reads every mesh of a file that assimp understands (OBJ, PLY, OFF, STL,
/// glTF, FBX, ...) into one triangle mesh, triangulating polygons and
/// keeping the file's normals (smooth normals are generated when it has
/// none and `smooth` is set). Throws pbls::Error naming the path when the
/// file cannot be read, holds no triangles, or has non-finite vertices.
TriangleMesh load_mesh(const std::string& path, bool smooth = true);

/// Torus about the z axis through `center`: major radius R, tube radius r,
/// n_major x n_minor quads split into triangles, with exact normals. The
/// chordal error is at most (R + r)(1 - cos(pi / n_major)) + r (1 - cos(pi /
/// n_minor)).
TriangleMesh make_torus_mesh(const Vec3f& center, float major, float minor, int n_major, int n_minor);

}  // namespace pbls::render
