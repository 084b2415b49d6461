/// @file generate.h
/// @brief Generated triangle meshes with known geometry, for tests and
/// benchmarks when no scanned or CAD mesh is at hand: a box with sharp edges,
/// a torus, a sphere, a box with a square hole. All face outward.
#pragma once

#include "pbls/mesh/mesh.h"

namespace pbls {

/// Axis-aligned box [lo, hi], each side an n x n grid of quads split into
/// two triangles: 12 n^2 triangles, 6 n^2 + 2 vertices. Every box edge is a
/// 90 degree feature.
TriangleMesh make_box_mesh(const Vec3d& lo, const Vec3d& hi, int n);

/// Torus about the z axis through `center`: major radius R, minor radius r,
/// nu segments around the axis and nv around the tube (2 nu nv triangles).
/// `normals`, if given, receives the exact surface normal at every corner
/// (for shading; no texture coordinates). The chordal error is at most
/// (R + r)(1 - cos(pi / nu)) + r (1 - cos(pi / nv)).
TriangleMesh make_torus_mesh(const Vec3d& center, double major, double minor, int nu, int nv,
                             MeshShading* normals = nullptr);

/// Sphere: the box grid of make_box_mesh projected onto the sphere.
TriangleMesh make_sphere_mesh(const Vec3d& center, double radius, int n);

/// make_box_mesh with the faces of the top side (z = hi.z) removed whose
/// centroids lie within `hole` of the side's centre in x and y: an open mesh
/// with one square hole of half-width about `hole`.
TriangleMesh make_box_with_hole(const Vec3d& lo, const Vec3d& hi, int n, double hole);

}  // namespace pbls
