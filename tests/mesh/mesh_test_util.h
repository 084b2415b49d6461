// Shared helpers of the mesh tests: scratch files, the fetched CGAL meshes.
#pragma once

#include "pbls/base/data_path.h"
#include "pbls/mesh/mesh.h"

#include <filesystem>
#include <fstream>
#include <optional>
#include <string>

namespace mesh_test {

inline std::string temp_path(const std::string& name) {
  const std::filesystem::path dir = std::filesystem::path(PBLS_BINARY_DIR) / "test-output" / "mesh";
  std::filesystem::create_directories(dir);
  return (dir / name).string();
}

inline std::string write_text(const std::string& name, const std::string& text) {
  const std::string path = temp_path(name);
  std::ofstream f(path, std::ios::binary);
  f << text;
  return path;
}

/// A CGAL demo mesh, "cgal/<name>" on the data search path, where the build
/// fetches them (tests/mesh/CMakeLists.txt), or nothing when the fetch was
/// not possible; callers then fall back to a generated mesh and say so.
inline std::optional<std::string> cgal_mesh(const std::string& name) {
  if (const auto p = pbls::find_data_file("cgal/" + name, pbls::data_search_path())) return p->string();
  return std::nullopt;
}

}  // namespace mesh_test
