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
/// not possible; callers then skip (PBLS_REQUIRE_INPUT, test_skip.h: a
/// failure under CI) with missing_cgal_mesh(name) as the reason. A case
/// named after a CGAL mesh never tests a generated stand-in instead.
inline std::optional<std::string> cgal_mesh(const std::string& name) {
  if (const auto p = pbls::find_data_file("cgal/" + name, pbls::data_search_path())) return p->string();
  return std::nullopt;
}

/// Why a CGAL mesh is absent: where it was looked for and what the build's
/// fetch said (its stamp, tests/mesh/CMakeLists.txt).
inline std::string missing_cgal_mesh(const std::string& name) {
  std::ifstream stamp(std::filesystem::path(PBLS_BINARY_DIR) / "test-data" / "cgal-meshes.stamp");
  std::string fetch;
  std::getline(stamp, fetch);
  return pbls::data_file_not_found("cgal/" + name, pbls::data_search_path()) +
         "; the build's fetch of CGAL's meshes: " + (fetch.empty() ? "not run" : fetch);
}

}  // namespace mesh_test
