/// @file scene_file.h
/// @brief JSON scene files: everything a render needs, built from one file.
///
/// The format is documented key by key in scenes/README.md. Errors are
/// pbls::Error with "file:line:column: /json/pointer: message" followed by
/// the offending line and a caret; unknown types list the valid ones, and a
/// key that nothing reads (a typo, or a key of another type) is an error,
/// not silently ignored. Relative paths resolve against the scene file's
/// directory.
///
/// Scene construction is a function of (file, time): time is the instant
/// of a sequence to build (seconds). A camera's "animation" or "keyframes"
/// are evaluated at it. A simulated level set is not a closed-form function
/// of time; the sequence driver (render/sequence.h) steps the simulation and
/// hands the level set of the frame's time to load_scene (LoadOptions).
#pragma once

#include "render/tracing/camera.h"
#include "render/tracing/film.h"
#include "render/imaging/image.h"
#include "render/tracing/integrator.h"
#include "render/tracing/renderer.h"
#include "render/tracing/scene.h"

#include "pbls/base/type_table.h"
#include "pbls/core/level_set.h"

#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace pbls::render {

namespace detail {
struct SimulationPlan;
}

/// Command-line options that take precedence over the file's values.
struct SceneOverrides {
  std::optional<int> spp;
  std::optional<int> width, height;
  std::optional<std::string> integrator;  ///< integrator type; the file's other keys still apply
  std::optional<uint64_t> seed;
  int threads = 0;  ///< Embree build threads (0: all)
  /// Where level sets converted from meshes are cached; unset:
  /// default_cache_dir(); empty: no cache.
  std::optional<std::string> cache_dir;
};

/// $PBLS_CACHE_DIR if set (set but empty: no cache), else
/// $XDG_CACHE_HOME/pbls, else $HOME/.cache/pbls, else "" (no cache).
std::string default_cache_dir();

/// Work done while building the scene, for `pbls render --stats`.
struct BuildStats {
  double seconds = 0.0;                  ///< the whole load, meshes and level sets included
  double level_set_build_seconds = 0.0;  ///< every level set: sampling, conversion or import, MLS fits, bricks
  size_t level_set_points = 0;
  /// Level sets from meshes: converted here, or read from the cache (a
  /// cache entry is keyed by the mesh file's bytes and every conversion
  /// parameter, so a hit is the same cloud a conversion would give).
  size_t meshes_converted = 0;
  size_t mesh_cache_hits = 0;
  double mesh_seconds = 0.0;             ///< conversions or cache reads, fits included
  std::string cache_dir;                 ///< "" when caching is off
  std::vector<std::string> cache_files;  ///< the entries read or written
  std::vector<std::string> warnings;     ///< problems that did not stop the build
};

/// A camera position in a keyframed camera path.
struct CameraKeyframe {
  double time = 0.0;  ///< seconds, on the sequence's clock
  Vec3f eye = Vec3f::Zero(), target = Vec3f::Zero();
  float fov_degrees = 40.0f;
};

struct CameraAnimation {
  enum class Type { None, Turntable, Keyframes } type = Type::None;
  /// Turntable: eye, target and up turn about the axis through `center` by
  /// degrees * (t - start) / duration, right-handed; frame k of N is at
  /// degrees * k / N, so 360 degrees loops without a repeated frame.
  Vec3f center = Vec3f::Zero(), axis = Vec3f(0, 1, 0);
  float degrees = 360.0f;
  /// Keyframes: strictly increasing times. Between two keys eye, target and
  /// fov follow a cubic Hermite segment with Catmull-Rom tangents for
  /// uneven times, m_i = (p_{i+1} - p_{i-1}) / (t_{i+1} - t_{i-1}) (one-sided
  /// at the ends): C1, and exactly the key at each key's time. Before the
  /// first key and after the last the camera holds still.
  std::vector<CameraKeyframe> keys;
};

/// The camera at time t: `base` (type, up, lens) moved by the animation.
/// `start` and `duration` are the sequence's (turntable only).
CameraParams animate_camera(const CameraParams& base, const CameraAnimation& anim, double start, double duration,
                            double t);

/// The "sequence" key of a scene: frame k is at time start + k / fps.
struct Sequence {
  int frames = 1;
  double fps = 24.0;
  double start = 0.0;
  int steps_per_frame = 1;  ///< simulation steps between consecutive frames
  CameraParams base_camera;
  CameraAnimation camera;
  /// Null when nothing but the camera moves (geometry is built once).
  std::shared_ptr<const detail::SimulationPlan> simulation;

  double time_of(int frame) const { return start + double(frame) / fps; }
  double duration() const { return double(frames) / fps; }
  CameraParams camera_at(double t) const { return animate_camera(base_camera, camera, start, duration(), t); }
};

struct RenderJob {
  std::string name;  ///< the scene file's stem, used for output names
  std::string path;
  std::unique_ptr<Scene> scene;
  CameraParams camera;
  FilterParams filter;
  IntegratorParams integrator;
  RenderSettings settings;
  DisplaySettings display;
  BuildStats build;
  /// Set when the file has a "sequence" key.
  std::shared_ptr<const Sequence> sequence;
};

class LevelSetGeometry;

/// Level-set geometry a sequence keeps from frame to frame: a level set
/// whose source is not simulated is the same at every time (its keys are
/// static), so it is built once, at the first frame, and reused.
struct LevelSetReuse {
  /// By the source's identity (its keys as JSON) and the tracing parameters.
  std::map<std::string, std::shared_ptr<const LevelSetGeometry>> geometry;
  size_t reused = 0;  ///< builds avoided
};

struct LoadOptions {
  double time = 0.0;  ///< the instant to build (seconds)
  /// Where static level sets are kept between loads (sequences); null: none.
  std::shared_ptr<LevelSetReuse> reuse;
  /// A simulated sequence's level set at `time`, drawn in place of the
  /// simulated shape's own source (render/sequence.h).
  std::shared_ptr<const LevelSet<3>> simulated;
  /// false: read and validate only; the scene is left empty (no level-set
  /// fits, meshes or maps are loaded).
  bool build = true;
};

/// Reads, validates and builds the scene at `time`. Throws pbls::Error (see
/// the file comment); nothing is written anywhere.
RenderJob load_scene(const std::string& path, const SceneOverrides& overrides = {}, double time = 0.0);
RenderJob load_scene(const std::string& path, const SceneOverrides& overrides, const LoadOptions& options);

/// One family of kinds that scene files name: by a "type" key (cameras,
/// lights, shapes, ...), or by the `field` of an advect operation.
struct SceneTypeFamily {
  std::string family;           ///< as error messages name it: "light"
  std::string key;              ///< where a scene file names a kind: "/lights/N/type"
  std::string section;          ///< the heading of scenes/README.md that documents the kinds
  std::vector<TypeInfo> types;  ///< every kind the reader accepts, in its table's (the documentation's) order
};

/// Every family, from the tables the reader itself uses (type_table.h).
std::vector<SceneTypeFamily> scene_types();

/// scene_types() as text for `pbls render --list-types`: per family a
/// heading line (family, key, README section), then one line per kind.
std::string scene_types_text();

}  // namespace pbls::render
