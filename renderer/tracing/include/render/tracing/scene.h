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
#include <optional>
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
  /// Everything kept per level set: its points, values, fits, grid, bricks,
  /// masks and Embree's BVH over the bricks (the brick cache is per thread
  /// and shared by all level sets, LevelSetGeometry::brick_cache_bytes).
  size_t level_set_bytes = 0;
  size_t level_set_bvh_bytes = 0;  ///< of those, Embree's (its device memory monitor)
  double level_set_build_seconds = 0.0;  ///< MLS fits and bricks
};

class Scene {
 public:
  /// threads: worker threads Embree may use to build (0: all).
  explicit Scene(int threads = 0);
  ~Scene();
  Scene(const Scene&) = delete;
  Scene& operator=(const Scene&) = delete;

  /// The camera's shutter, seconds relative to the frame's time (camera.h):
  /// a ray's time u in [0, 1] is the instant open + u (close - open).
  /// Must be set before the first add_* that is given a velocity. Moving
  /// geometry (a velocity, or a level set whose points carry velocities)
  /// is placed at p + v tau for that instant: with a shutter of zero length
  /// at open (a still), otherwise by Embree's time-varying geometry (two
  /// time steps, at open and close) or the level set's own motion
  /// (LevelSetGeometry::value_at_time). Throws for a shutter that is not
  /// finite or closes before it opens.
  void set_shutter(float open, float close);
  float shutter_open() const { return shutter_[0]; }
  float shutter_close() const { return shutter_[1]; }
  /// True once geometry that moves over an open shutter was added.
  bool has_motion() const { return has_motion_; }

  int add_material(MaterialPtr material);
  int add_light(LightPtr light);

  /// Each add_* returns the geometry id reported in SurfaceHit::geom_id.
  /// material indexes materials(); emitter indexes lights() (or -1).
  /// A two-sided surface is shaded on whichever side a ray arrives (thin
  /// sheets: floors, walls, open meshes, meshes wound inside out). The
  /// shape's `two_sided`, when given, decides; otherwise its material does
  /// (Material::two_sided(): true for opaque materials, as in Cycles and
  /// pbrt). A material with an interior (a dielectric) is never two-sided,
  /// so that refraction knows inside from outside, and the shape may not
  /// ask for it (add_* throw).
  ///
  /// A triangle mesh (pbls/mesh/mesh.h) placed by `object_to_world`: its
  /// vertices are cast to float (exact for coordinates read from a file)
  /// and then transformed in float, which is what Embree stores. `shading`
  /// (per-corner normals, mapped by the inverse transpose and renormalised,
  /// and texture coordinates) is copied; without normals the mesh is
  /// shaded flat. A mirroring transform reverses each triangle's corners so
  /// that counter-clockwise faces stay counter-clockwise.
  ///
  /// `velocity` (world units per second) moves the whole mesh, sphere or
  /// level-set instance rigidly over the shutter. Emitters may not move
  /// (light sampling has no time).
  uint32_t add_mesh(const TriangleMesh& mesh, const Transform& object_to_world, int material, int emitter = -1,
                    std::optional<bool> two_sided = std::nullopt, const MeshShading* shading = nullptr,
                    const Vec3f& velocity = Vec3f::Zero());
  /// The parallelogram corner + a u + b v, (a, b) in [0, 1]^2; its front
  /// (normal) side is edge_u x edge_v.
  uint32_t add_quad(const Vec3f& corner, const Vec3f& edge_u, const Vec3f& edge_v, int material, int emitter = -1,
                    std::optional<bool> two_sided = std::nullopt);
  uint32_t add_sphere(const Vec3f& center, float radius, int material, int emitter = -1,
                      const Vec3f& velocity = Vec3f::Zero());
  /// A level set placed by `object_to_world` (any invertible affine map).
  /// Several instances may share one LevelSetGeometry. Point velocities
  /// (LevelSetGeometry::has_velocity) are in the level set's own
  /// coordinates and move with the transform; `velocity` is in world units.
  uint32_t add_level_set(std::shared_ptr<const LevelSetGeometry> geometry, const Transform& object_to_world,
                         int material, int emitter = -1, const Vec3f& velocity = Vec3f::Zero());
  /// Builds the BVH. Must be called after the last add_* and before any query.
  void commit();

  /// Closest hit with tmin < t < tmax. Counters (optional) receive the work
  /// of level-set marching. `coherent`: a camera ray, whose neighbours
  /// trace nearby (level sets then use their per-thread brick cache from
  /// the first sample, LevelSetGeometryParams::block_after); the same hit
  /// either way up to float summation order.
  bool intersect(const Ray& ray, SurfaceHit* hit, MarchCounters* counters = nullptr, bool coherent = false) const;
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
  /// Whether the geometry's back is shaded like its front: the shape's
  /// choice if it made one, else its material's (false without a material).
  bool two_sided(uint32_t geom_id) const;
  /// Bounds of all finite geometry (empty before commit or without any).
  Box<3> bounds() const;
  const SceneStats& stats() const { return stats_; }

 private:
  void check_two_sided(int material, std::optional<bool> two_sided) const;

  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::vector<MaterialPtr> materials_;
  std::vector<LightPtr> lights_;
  SceneStats stats_;
  float shutter_[2] = {0.0f, 0.0f};
  bool has_motion_ = false;
  bool geometry_added_ = false;
  /// Checks a velocity for add_*; true when the geometry moves while the
  /// shutter is open.
  bool moves(const Vec3f& velocity, int emitter, const char* what);
};

}  // namespace pbls::render
