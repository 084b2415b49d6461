// The shipped mesh scene and `pbls bench vs-openvdb`, run small: the
// armadillo scene loads with every key known (skipped when the CGAL mesh
// could not be fetched), and the benchmark's two sides both find the
// surfaces that Embree's triangles show, with the table written from its
// JSON.
#include "source_test_util.h"

#include "pbls/base/data_path.h"
#include "render/tracing/scene_file.h"
#include "test_skip.h"

#include <nlohmann/json.hpp>

#include <sys/wait.h>

#include <cstdlib>
#include <fstream>
#include <sstream>

using namespace pbls;
using namespace pbls::render;
using namespace sources_test;

TEST_CASE("shipped scenes: armadillo.json loads with every key known when the mesh is there") {
  const fs::path scene = fs::path(PBLS_SOURCE_DIR) / "scenes" / "armadillo.json";
  // The mesh the scene names, looked up as the scene reader does: beside
  // the scene, then on the data search path, where the build fetches it.
  std::string name;
  {
    std::ifstream in(scene);
    const nlohmann::json doc = nlohmann::json::parse(in);
    for (const auto& shape : doc.at("shapes"))
      if (shape.contains("mesh")) name = shape["mesh"].get<std::string>();
  }
  REQUIRE(name == "cgal/armadillo.off");
  std::vector<DataFolder> folders = data_search_path();
  folders.insert(folders.begin(), {scene.parent_path(), "the scene file's folder"});
  PBLS_REQUIRE_INPUT(find_data_file(name, folders), missing_cgal_mesh("armadillo.off"));
#ifndef NDEBUG
  // Measured: pbls convert of this mesh at 4x the scene's spacing took 2.4 s
  // in the release build and 424 s in the debug-asan one.
  PBLS_SKIP_TEST("an unoptimised build (the debug-asan preset) converts the armadillo at the scene's spacing about "
                 "175 times slower than the release build, past ctest's 30-minute timeout; the release preset "
                 "runs this test, and test_render validates the scene under every preset");
#endif
  SceneOverrides over;
  over.width = 8;
  over.height = 8;
  over.cache_dir = (scratch_dir("armadillo_cache")).string();
  const RenderJob job = load_scene(scene.string(), over);
  CHECK(job.build.meshes_converted == 1);
  CHECK(job.scene->stats().level_sets == 1);
  // Standing on the floor (y = 0), 1.5 units tall.
  const Box<3> b = job.scene->bounds();
  CHECK(b.hi.y() > 1.4f);
}

TEST_CASE("bench vs-openvdb: both sides match Embree's silhouettes, and the table is written from the JSON") {
  const fs::path dir = scratch_dir("vs_openvdb");
  const std::string pbls = (fs::path(PBLS_BINARY_DIR) / "renderer" / "pbls").string();
  const fs::path json = dir / "vs.json", md = dir / "vs.md", md2 = dir / "vs2.md";
  const std::string cmd = "'" + pbls + "' bench vs-openvdb --quick --no-enright --resolution 96x72 --reps 1 --json " +
                          "--markdown '" + md.string() + "' > '" + json.string() + "'";
  int status = std::system(cmd.c_str());
  REQUIRE(WIFEXITED(status));
  REQUIRE(WEXITSTATUS(status) == 0);
  std::ifstream in(json);
  const nlohmann::json j = nlohmann::json::parse(in);
  REQUIRE(j["surfaces"].size() == 2);
  for (const auto& s : j["surfaces"]) {
    INFO(s["surface"].get<std::string>());
    // Both representations at the same h show the surface Embree shows:
    // at h = 1/100 of the diagonal (the mesh) and h = 0.04 (the torus)
    // both measure above 0.98; a grid built in the wrong space, or a
    // level set that misses bricks, is far below.
    CHECK(s["openvdb"]["silhouette_iou_vs_triangles"].get<double>() > 0.97);
    CHECK(s["pbls"]["silhouette_iou_vs_triangles"].get<double>() > 0.97);
    CHECK(s["openvdb"]["samples"].get<size_t>() > 1000);
    CHECK(s["pbls"]["samples"].get<size_t>() > 1000);
    CHECK(s["openvdb"]["rays_per_second"].get<double>() > 0.0);
    CHECK(s["pbls"]["rays_per_second"].get<double>() > 0.0);
  }
  // The torus at matched resolution keeps about as many samples each side
  // (the same band; ours jittered).
  const double ratio = j["surfaces"][0]["pbls"]["samples"].get<double>() / j["surfaces"][0]["openvdb"]["samples"].get<double>();
  CHECK(ratio > 0.9);
  CHECK(ratio < 1.1);
  // The table, and the same table again from the saved JSON.
  status = std::system(("'" + pbls + "' bench vs-openvdb --from-json '" + json.string() + "' --markdown '" +
                        md2.string() + "'").c_str());
  REQUIRE(WEXITSTATUS(status) == 0);
  auto text = [](const fs::path& p) {
    std::ifstream f(p);
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
  };
  const std::string a = text(md), b = text(md2);
  CHECK(a == b);
  CHECK(a.find("| samples (active voxels / points) | " +
               std::to_string(j["surfaces"][0]["openvdb"]["samples"].get<size_t>()) + " | " +
               std::to_string(j["surfaces"][0]["pbls"]["samples"].get<size_t>()) + " |") != std::string::npos);
}
