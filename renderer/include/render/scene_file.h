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
/// of a sequence to build (seconds). Every key of this version is static,
/// so time changes nothing yet; animated keys (keyframed cameras, point
/// caches per frame, simulations) are meant to take it as their argument.
#pragma once

#include "render/camera.h"
#include "render/film.h"
#include "render/image.h"
#include "render/integrator.h"
#include "render/renderer.h"
#include "render/scene.h"

#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace pbls::render {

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
};

/// Reads, validates and builds the scene at `time`. Throws pbls::Error (see
/// the file comment); nothing is written anywhere.
RenderJob load_scene(const std::string& path, const SceneOverrides& overrides = {}, double time = 0.0);

}  // namespace pbls::render
