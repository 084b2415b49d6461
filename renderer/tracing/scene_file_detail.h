// Shared between the parts of the scene-file reader: scene_file.cpp (the
// document, camera, film, integrator, materials, lights), scene_shapes.cpp
// and scene_sequence.cpp. Each family of kinds that a "type" key names is
// one TypeTable (pbls/base/type_table.h) beside its readers; scene_types()
// (scene_file.h) lists them all.
#pragma once

#include "json_document.h"
#include "render/tracing/scene_file.h"
#include "render/tracing/transform.h"

#include "pbls/base/type_table.h"
#include "pbls/evolution/simulation.h"
#include "pbls/core/shapes.h"
#include "pbls/evolution/fluid_surface.h"
#include "pbls/fluids/fluid_solver.h"

#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace pbls::render::detail {

struct SceneBuilder {
  const JsonDocument& doc;
  std::filesystem::path dir;  ///< the scene file's folder: relative paths are looked up there first
  double time;                ///< the instant being built (sequences)
  std::string cache_dir;      ///< for level sets converted from meshes; "" for none
  RenderJob& job;
  std::map<std::string, int> materials;      ///< name -> index in job.scene
  std::vector<std::function<void()>> heavy;  ///< work run after validation, in order

  /// A level set shape's source: builds its points and fits (errors located
  /// at its keys), and the JSON of the keys that decide them.
  struct LevelSetSource {
    std::function<LevelSet<3>()> build;
    nlohmann::json identity;
  };
  std::map<size_t, LevelSetSource> level_sets;  ///< by index in /shapes
  std::map<std::string, size_t> shape_names;    ///< a shape's optional "name" -> its index
  /// A simulated sequence's level set at `time`, drawn in place of the
  /// source of shape `simulated_shape` (the shape keeps its material,
  /// transform and tracing parameters).
  std::shared_ptr<const LevelSet<3>> simulated;
  size_t simulated_shape = size_t(-1);
  std::shared_ptr<LevelSetReuse> reuse;  ///< LoadOptions::reuse
  /// The shape /sequence/fluid/level_set names (a name, or an index as
  /// text; empty: no fluid), found before the shapes are read: that shape
  /// has no source of its own (scene_fluid.cpp).
  std::string fluid_shape;
  /// Frame 0's free surface, for the fluid's shape when no simulated level
  /// set is handed in; filled by read_fluid.
  std::shared_ptr<std::function<LevelSet<3>()>> fluid_surface = std::make_shared<std::function<LevelSet<3>()>>();

  /// The file named by v (a string), found in `dir` or on the data search
  /// path (pbls/base/data_path.h); an error at v listing every place
  /// looked in if missing.
  std::string resolve_file(const JsonValue& v) const;
  /// The index of the material the shape's "material" key names.
  int material(const JsonValue& shape) const;
};

/// The entry of `table` that v's "type" names; an unknown name is an error
/// at v/type listing the table's names in table order.
template <class Reader>
const typename TypeTable<Reader>::Entry& read_type(const JsonValue& v, const TypeTable<Reader>& table) {
  return *table.find(v.type(table.names(), table.family().c_str()));
}

/// The families, each defined beside its readers.
using ShapeReader = void (*)(const JsonValue& v, SceneBuilder& b, size_t index);
const TypeTable<ShapeReader>& shape_types();  // scene_shapes.cpp
using AnalyticShapeReader = ShapePtr<3> (*)(const JsonValue& v);
const TypeTable<AnalyticShapeReader>& analytic_shape_types();  // scene_shapes.cpp
struct SimulationPlan;
/// Reads one operation of a simulation into the plan; a continuous one is
/// also appended to `continuous`, for validation at its place.
using OperationReader = void (*)(const JsonValue& op, SceneBuilder& b, SimulationPlan& plan,
                                 std::vector<JsonValue>& continuous);
const TypeTable<OperationReader>& operation_types();  // scene_sequence.cpp
using AnimationReader = void (*)(const JsonValue& v, const CameraParams& cam, CameraAnimation& a);
const TypeTable<AnimationReader>& animation_types();  // scene_sequence.cpp

/// An analytic shape (/shapes/N/shape and the like): pbls/core/shapes.h.
ShapePtr<3> read_analytic_shape(const JsonValue& v);

/// {"axis": [x, y, z], "degrees": d}, right-handed.
Mat3f read_rotation(const JsonValue& r);

/// {"scale": s | [sx, sy, sz], "rotate": {"axis": [..], "degrees": d},
/// "translate": [..]} as translate * rotate * scale; rigid forbids scale.
Transform read_transform(const JsonValue& v, bool rigid);

void read_shape(const JsonValue& v, SceneBuilder& b, size_t index);

/// The keys of a level set that say what it is (shape or points, spacing,
/// kernel_radius, band, fill, jitter, seed), not where or how it is drawn.
/// Returns the (deferred) build; `identity`, if given, gets those keys.
/// What building a level set from a mesh did (conversions, cache use), for
/// BuildStats; shared with the build, which may run after load_scene.
struct SourceLog {
  size_t meshes_converted = 0, mesh_cache_hits = 0;
  double mesh_seconds = 0.0;
  std::vector<std::string> cache_files, warnings;
};

/// The keys of a level set that say what it is (its source: shape, points,
/// mesh or vdb, and the sampling keys), not where or how it is drawn.
/// Returns the (deferred) build; `identity`, if given, gets those keys;
/// `log`, if given, the log a mesh source writes to (else stays null).
std::function<LevelSet<3>()> read_level_set_source(const JsonValue& v, SceneBuilder& b,
                                                   nlohmann::json* identity = nullptr,
                                                   std::shared_ptr<SourceLog>* log = nullptr);

/// A /sequence/fluid: the solver's parameters (obstacles as signed
/// distances), the surface builder's, and the initial particles.
struct FluidPlan {
  FluidParams<3> params;
  FluidSurfaceParams surface;
  /// The particles of every region at the start (sample_fluid_region), in
  /// region order; errors are located at the region's or obstacle's key.
  std::function<std::vector<Vec3d>()> initial;
};

/// FNV-1a, 64 bits, as hex: the point caches' sequence fingerprint.
std::string fingerprint(const std::string& text);

/// What a simulated sequence runs (sequence.cpp reads it from "simulation").
struct SimulationPlan {
  /// Set for a /sequence/fluid: then `operations`, `events` and `initial`
  /// are empty, and the sequence steps the fluid (scene_fluid.cpp).
  std::shared_ptr<const FluidPlan> fluid;
  std::shared_ptr<const JsonDocument> doc;  ///< keeps the closures' JsonValues valid
  size_t shape = 0;                         ///< index in /shapes of the simulated level set
  std::function<LevelSet<3>()> initial;     ///< that shape's level set at the sequence's start
  std::vector<OperationSpec> operations;    ///< the continuous operations (pbls::Simulation)
  /// An instantaneous CSG with another level set, applied at the first
  /// simulation step boundary at or after `at`.
  struct CsgEvent {
    double at = 0.0;
    CsgOp op = CsgOp::Union;
    std::function<LevelSet<3>()> operand;
  };
  std::vector<CsgEvent> events;  ///< in time order (list order for equal times)
  /// Hex hash of everything that decides the simulated level sets; point
  /// caches carry it so a cache of an edited scene is not resumed from.
  std::string key;
};

/// Whether shape v (at `index` in /shapes) is the one /sequence/fluid draws.
bool is_fluid_shape(const JsonValue& v, const SceneBuilder& b, size_t index);
/// Reads /sequence/fluid into a plan whose `fluid` is set.
std::shared_ptr<const SimulationPlan> read_fluid(const JsonValue& v, SceneBuilder& b, const Sequence& seq,
                                                 std::shared_ptr<const JsonDocument> doc);

/// Reads /sequence (after the camera and shapes): frames, timing, the
/// camera's animation and the simulation.
std::shared_ptr<const Sequence> read_sequence(const JsonValue& v, SceneBuilder& b, const CameraParams& base_camera,
                                              const CameraAnimation& animation,
                                              std::shared_ptr<const JsonDocument> doc);
/// Reads a camera's "animation" (turntable) or "keyframes", if either, into
/// `a`; `cam` holds the camera's other keys (the turntable's default centre
/// is its target, a key's default fov its fov).
void read_camera_animation(const JsonValue& camera, const CameraParams& cam, CameraAnimation& a);

}  // namespace pbls::render::detail
