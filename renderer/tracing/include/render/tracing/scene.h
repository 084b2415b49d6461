/// @file scene.h
/// @brief The ray-tracing scene: Embree 3 geometry (triangle meshes, quads,
/// analytic spheres, point-based level sets as user geometry in instances),
/// the materials and lights attached to it, and ray queries.
///
/// Embree's headers are confined to scene.cpp; this header exposes none of
/// its types. Errors Embree reports through its device error callback are
/// collected and rethrown as pbls::Error by the call that caused them.
#pragma once

#include "render/tracing/level_set_geometry.h"
#include "render/shading/light.h"
#include "render/shading/material.h"
#include "render/shading/math.h"
#include "render/tracing/transform.h"

#include "pbls/mesh/mesh.h"

#include <memory>
#include <string>
#include <vector>

namespace pbls::render {

enum class GeometryKind : uint8_t { Mesh, Quad, Sphere, LevelSet };
const char* to_string(GeometryKind k);

/// Sizes reported by `pbls render --stats` and the benchmark.
struct SceneStats {
  size_t triangles = 0;
  size_t level_sets = 0;
  size_t level_set_points = 0;
  size_t bricks = 0;
  /// Everything kept per level set: its points, values, fits, grid, bricks
  /// and masks (the brick cache is per thread, not counted here).
  size_t level_set_bytes = 0;
  double level_set_build_seconds = 0.0;  ///< MLS fits and bricks
};

class Scene {
 public:
  /// threads: worker threads Embree may use to build (0: all).
  explicit Scene(int threads = 0);
  ~Scene();
  Scene(const Scene&) = delete;
  Scene& operator=(const Scene&) = delete;

  int add_material(MaterialPtr material);
  int add_light(LightPtr light);

  /// Each add_* returns the geometry id reported in SurfaceHit::geom_id.
  /// material indexes materials(); emitter indexes lights() (or -1).
  /// A two-sided surface is shaded on whichever side a ray arrives (thin
  /// sheets: floors, walls, open meshes); closed surfaces are one-sided so
  /// that refraction knows inside from outside.
  ///
  /// A triangle mesh (pbls/mesh/mesh.h) placed by `object_to_world`: its
  /// vertices are cast to float (exact for coordinates read from a file)
  /// and then transformed in float, which is what Embree stores. `shading`
  /// (per-corner normals, mapped by the inverse transpose and renormalised,
  /// and texture coordinates) is copied; without normals the mesh is
  /// shaded flat. A mirroring transform reverses each triangle's corners so
  /// that counter-clockwise faces stay counter-clockwise.
  uint32_t add_mesh(const TriangleMesh& mesh, const Transform& object_to_world, int material, int emitter = -1,
                    bool two_sided = false, const MeshShading* shading = nullptr);
  /// The parallelogram corner + a u + b v, (a, b) in [0, 1]^2; its front
  /// (normal) side is edge_u x edge_v.
  uint32_t add_quad(const Vec3f& corner, const Vec3f& edge_u, const Vec3f& edge_v, int material, int emitter = -1,
                    bool two_sided = true);
  uint32_t add_sphere(const Vec3f& center, float radius, int material, int emitter = -1);
  /// A level set placed by `object_to_world` (any invertible affine map).
  /// Several instances may share one LevelSetGeometry.
  uint32_t add_level_set(std::shared_ptr<const LevelSetGeometry> geometry, const Transform& object_to_world,
                         int material, int emitter = -1);
  /// Builds the BVH. Must be called after the last add_* and before any query.
  void commit();

  /// Closest hit with tmin < t < tmax. Counters (optional) receive the work
  /// of level-set marching.
  bool intersect(const Ray& ray, SurfaceHit* hit, MarchCounters* counters = nullptr) const;
  /// Any hit with tmin < t < tmax.
  bool occluded(const Ray& ray, MarchCounters* counters = nullptr) const;

  /// A ray from hit in direction w (unit), started off the surface on the
  /// side w points to, far enough that it cannot find the surface it leaves
  /// (Waechter and Binder 2019, "A Fast and Robust Method for Avoiding
  /// Self-Intersection", for meshes and analytic shapes; a multiple of the
  /// secant tolerance for level sets).
  Ray spawn_ray(const SurfaceHit& hit, const Vec3f& w) const;
  /// A shadow ray from hit towards `target`, stopping just short of it.
  Ray spawn_ray_to(const SurfaceHit& hit, const Vec3f& target) const;

  const std::vector<MaterialPtr>& materials() const { return materials_; }
  const std::vector<LightPtr>& lights() const { return lights_; }
  GeometryKind kind(uint32_t geom_id) const;
  bool two_sided(uint32_t geom_id) const;
  /// Bounds of all finite geometry (empty before commit or without any).
  Box<3> bounds() const;
  const SceneStats& stats() const { return stats_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::vector<MaterialPtr> materials_;
  std::vector<LightPtr> lights_;
  SceneStats stats_;
};

}  // namespace pbls::render
