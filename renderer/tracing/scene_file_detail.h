// Shared between the two halves of the scene-file reader.
#pragma once

#include "json_document.h"
#include "render/scene_file.h"
#include "render/transform.h"

#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <vector>

namespace pbls::render::detail {

struct SceneBuilder {
  const JsonDocument& doc;
  std::filesystem::path dir;  ///< relative paths resolve against it
  double time;                ///< the instant being built (sequences)
  std::string cache_dir;      ///< for level sets converted from meshes; "" for none
  RenderJob& job;
  std::map<std::string, int> materials;      ///< name -> index in job.scene
  std::vector<std::function<void()>> heavy;  ///< work run after validation, in order

  /// The file named by v (a string), resolved; an error at v if missing.
  std::string resolve_file(const JsonValue& v) const;
  /// The index of the material the shape's "material" key names.
  int material(const JsonValue& shape) const;
};

/// {"axis": [x, y, z], "degrees": d}, right-handed.
Mat3f read_rotation(const JsonValue& r);

/// {"scale": s | [sx, sy, sz], "rotate": {"axis": [..], "degrees": d},
/// "translate": [..]} as translate * rotate * scale; rigid forbids scale.
Transform read_transform(const JsonValue& v, bool rigid);

void read_shape(const JsonValue& v, SceneBuilder& b);

}  // namespace pbls::render::detail
