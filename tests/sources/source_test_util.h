// Helpers of the source tests: scratch directories, scene files written on
// the fly, the fetched CGAL meshes, and primary-hit masks of a scene.
#pragma once

#include "pbls/base/data_path.h"
#include "render/tracing/camera.h"
#include "render/tracing/scene.h"

#include <tbb/parallel_for.h>

#include <doctest/doctest.h>

#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

namespace sources_test {

namespace fs = std::filesystem;

inline fs::path scratch_dir(const std::string& name) {
  const fs::path d = fs::path(PBLS_BINARY_DIR) / "test-output" / "sources" / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

inline void write_text(const fs::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary);
  out << text;
  REQUIRE(out.good());
}

/// A CGAL demo mesh, "cgal/<name>" on the data search path, where the build
/// fetches them (tests/mesh/CMakeLists.txt), or nothing when the fetch was
/// not possible.
inline std::optional<std::string> cgal_mesh(const std::string& name) {
  if (const auto p = pbls::find_data_file("cgal/" + name, pbls::data_search_path())) return p->string();
  return std::nullopt;
}

/// Why a CGAL mesh is absent: where it was looked for and what the build's
/// fetch said (its stamp). For PBLS_REQUIRE_INPUT (test_skip.h).
inline std::string missing_cgal_mesh(const std::string& name) {
  std::ifstream stamp(fs::path(PBLS_BINARY_DIR) / "test-data" / "cgal-meshes.stamp");
  std::string fetch;
  std::getline(stamp, fetch);
  return pbls::data_file_not_found("cgal/" + name, pbls::data_search_path()) +
         "; the build's fetch of CGAL's meshes: " + (fetch.empty() ? "not run" : fetch);
}

/// The scene file around one shape: a pinhole camera (replaced by the
/// tests, which shoot their own rays), one material.
inline std::string scene_json(const std::string& shape) {
  return R"({"camera": {"type": "pinhole", "eye": [0, 0, 5], "target": [0, 0, 0]},
  "materials": {"grey": {"type": "diffuse"}},
  "shapes": [)" + shape + "]}";
}

/// Hit distance per pixel (through its centre), +inf where nothing is hit.
inline std::vector<float> hit_depths(const pbls::render::Scene& scene, const pbls::render::Camera& cam) {
  using namespace pbls::render;
  const int w = cam.width(), h = cam.height();
  std::vector<float> t(size_t(w) * size_t(h), kInf);
  tbb::parallel_for(0, h, [&](int y) {
    for (int x = 0; x < w; ++x) {
      SurfaceHit hit;
      if (scene.intersect(cam.generate_ray(Vec2f(float(x) + 0.5f, float(y) + 0.5f), Vec2f::Zero()), &hit))
        t[size_t(y) * size_t(w) + size_t(x)] = hit.t;
    }
  });
  return t;
}

/// The outline of a depth image: background pixels that the image border
/// cannot reach through background (seen through holes of an open mesh)
/// are marked as hit (depth 0).
inline std::vector<float> outline(std::vector<float> t, int w, int h) {
  std::vector<uint8_t> outside(t.size(), 0);
  std::vector<size_t> stack;
  auto push = [&](int x, int y) {
    const size_t i = size_t(y) * size_t(w) + size_t(x);
    if (!outside[i] && !(t[i] < pbls::render::kInf)) {
      outside[i] = 1;
      stack.push_back(i);
    }
  };
  for (int x = 0; x < w; ++x) push(x, 0), push(x, h - 1);
  for (int y = 0; y < h; ++y) push(0, y), push(w - 1, y);
  while (!stack.empty()) {
    const size_t i = stack.back();
    stack.pop_back();
    const int x = int(i % size_t(w)), y = int(i / size_t(w));
    if (x > 0) push(x - 1, y);
    if (x + 1 < w) push(x + 1, y);
    if (y > 0) push(x, y - 1);
    if (y + 1 < h) push(x, y + 1);
  }
  for (size_t i = 0; i < t.size(); ++i)
    if (!outside[i] && !(t[i] < pbls::render::kInf)) t[i] = 0.0f;
  return t;
}

/// Intersection over union of the pixels two depth images hit.
inline double silhouette_iou(const std::vector<float>& a, const std::vector<float>& b, size_t* covered = nullptr) {
  size_t inter = 0, uni = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    const bool ha = a[i] < pbls::render::kInf, hb = b[i] < pbls::render::kInf;
    inter += ha && hb;
    uni += ha || hb;
  }
  if (covered) *covered = uni;
  return uni ? double(inter) / double(uni) : 1.0;
}

}  // namespace sources_test
