// Level sets converted from triangle meshes at scene load (the "mesh" key
// of a level_set shape): the conversion, the content-keyed cache (a second
// load reads it; a changed file or parameter converts again), what
// BuildStats and `pbls render --stats` report, and a cache that cannot be
// written.
#include "source_test_util.h"

#include "pbls/mesh/mesh.h"
#include "pbls/mesh/generate.h"
#include "render/tracing/scene_file.h"

#include <nlohmann/json.hpp>

#include <sys/wait.h>

#include <cstdlib>
#include <optional>

using namespace pbls;
using namespace pbls::render;
using namespace sources_test;

namespace {

std::string ball_scene(const std::string& extra = R"("spacing": 0.1)") {
  return scene_json(R"({"type": "level_set", "mesh": "ball.off", )" + extra + R"(, "material": "grey"})");
}

// Where the ray down the z axis from z = 5 meets the scene.
float hit_z(const RenderJob& job) {
  Ray ray;
  ray.o = Vec3f(0, 0, 5);
  ray.d = Vec3f(0, 0, -1);
  SurfaceHit hit;
  REQUIRE(job.scene->intersect(ray, &hit));
  return hit.p.z();
}

}  // namespace

TEST_CASE("mesh sources: converted at load, read from the cache next time, converted again when the file changes") {
  const fs::path dir = scratch_dir("mesh_cache");
  // The sphere mesh's vertices lie on the sphere and the pole (0, 0, 1) is
  // a vertex, so the level set must pass through it to within its own error.
  write_off((dir / "ball.off").string(), make_sphere_mesh(Vec3d::Zero(), 1.0, 12));
  write_text(dir / "scene.json", ball_scene());
  SceneOverrides over;
  over.cache_dir = (dir / "cache").string();

  const RenderJob first = load_scene((dir / "scene.json").string(), over);
  CHECK(first.build.meshes_converted == 1);
  CHECK(first.build.mesh_cache_hits == 0);
  CHECK(first.build.cache_dir == *over.cache_dir);
  REQUIRE(first.build.cache_files.size() == 1);
  CHECK(fs::exists(first.build.cache_files[0]));
  CHECK(fs::path(first.build.cache_files[0]).parent_path() == fs::path(*over.cache_dir));
  CHECK(first.build.warnings.empty());
  CHECK(first.scene->stats().level_sets == 1);
  CHECK(first.build.level_set_points > 1000);
  // The pole (0, 0, 1) is a vertex of the mesh; the fits (R = 2h) round the
  // polyhedron's corner there by a few hundredths of h (0.026 h measured):
  // 5% of the spacing.
  const float z1 = hit_z(first);
  CHECK(std::abs(z1 - 1.0f) < 0.005f);

  const RenderJob second = load_scene((dir / "scene.json").string(), over);
  CHECK(second.build.meshes_converted == 0);
  CHECK(second.build.mesh_cache_hits == 1);
  CHECK(second.build.cache_files == first.build.cache_files);
  // The cached cloud is the converted one, bit for bit (binary floats).
  CHECK(second.build.level_set_points == first.build.level_set_points);
  CHECK(hit_z(second) == z1);

  // A different parameter is a different entry.
  write_text(dir / "scene.json", ball_scene(R"("spacing": 0.09)"));
  const RenderJob finer = load_scene((dir / "scene.json").string(), over);
  CHECK(finer.build.meshes_converted == 1);
  CHECK(finer.build.mesh_cache_hits == 0);
  CHECK(finer.build.cache_files != first.build.cache_files);

  // Same name, same size class, other content: the key is the bytes, not
  // the name or the time stamp, so the stale entry is not used.
  write_text(dir / "scene.json", ball_scene());
  write_off((dir / "ball.off").string(), make_sphere_mesh(Vec3d::Zero(), 1.25, 12));
  const RenderJob changed = load_scene((dir / "scene.json").string(), over);
  CHECK(changed.build.meshes_converted == 1);
  CHECK(changed.build.mesh_cache_hits == 0);
  CHECK(std::abs(hit_z(changed) - 1.25f) < 0.005f);

  // No cache: converted every time, nothing written.
  over.cache_dir = "";
  const RenderJob uncached = load_scene((dir / "scene.json").string(), over);
  CHECK(uncached.build.meshes_converted == 1);
  CHECK(uncached.build.cache_files.empty());
}

TEST_CASE("mesh sources: a point budget, the band and the refinement levels reach the converter") {
  const fs::path dir = scratch_dir("mesh_params");
  // A box: its 90 degree edges are features that one refinement level
  // samples at h / 2.
  write_off((dir / "ball.off").string(), make_box_mesh(Vec3d(-1, -1, -1), Vec3d(1, 1, 1), 8));
  SceneOverrides over;
  over.cache_dir = "";
  auto points_for = [&](const std::string& extra) {
    write_text(dir / "scene.json", ball_scene(extra));
    return load_scene((dir / "scene.json").string(), over).build.level_set_points;
  };
  // The converter chooses H for a budget to within 3% (mesh_convert.h).
  const size_t budget = points_for(R"("points": 20000)");
  CHECK(std::abs(double(budget) / 20000.0 - 1.0) < 0.03);
  // Band: more band points in a wider band; levels 0: a uniform spacing,
  // fewer points than one level of refinement at the edges.
  const size_t base = points_for(R"("spacing": 0.1, "band": 4)");
  CHECK(points_for(R"("spacing": 0.1, "band": 6)") > base);
  CHECK(points_for(R"("spacing": 0.1, "band": 4, "levels": 0)") < base);
}

TEST_CASE("mesh sources: a cache that cannot be written is a warning, not an error") {
  const fs::path dir = scratch_dir("mesh_cache_blocked");
  write_off((dir / "ball.off").string(), make_sphere_mesh(Vec3d::Zero(), 1.0, 8));
  write_text(dir / "scene.json", ball_scene(R"("spacing": 0.15)"));
  // A file where the cache directory should be (permissions do not stop root).
  write_text(dir / "blocker", "");
  SceneOverrides over;
  over.cache_dir = (dir / "blocker" / "cache").string();
  const RenderJob job = load_scene((dir / "scene.json").string(), over);
  CHECK(job.build.meshes_converted == 1);
  REQUIRE(job.build.warnings.size() == 1);
  CHECK(job.build.warnings[0].find("/shapes/0/mesh: the converted level set was not cached") != std::string::npos);
  CHECK(job.scene->stats().level_sets == 1);
}

TEST_CASE("mesh sources: pbls render --stats reports the conversion, then the cache hit") {
  const fs::path dir = scratch_dir("mesh_stats");
  write_off((dir / "ball.off").string(), make_sphere_mesh(Vec3d::Zero(), 1.0, 8));
  write_text(dir / "scene.json", ball_scene(R"("spacing": 0.15)"));
  const std::string pbls = (fs::path(PBLS_BINARY_DIR) / "renderer" / "pbls").string();
  auto run = [&](const std::string& name) {
    const fs::path stats = dir / (name + ".json");
    const std::string cmd = "'" + pbls + "' render '" + (dir / "scene.json").string() + "' --out '" +
                            (dir / "out").string() + "' --resolution 16x12 --spp 1 --quiet --cache-dir '" +
                            (dir / "cache").string() + "' --stats '" + stats.string() + "'";
    const int status = std::system(cmd.c_str());
    REQUIRE(WIFEXITED(status));
    REQUIRE(WEXITSTATUS(status) == 0);
    std::ifstream in(stats);
    return nlohmann::json::parse(in);
  };
  const auto a = run("first"), b = run("second");
  CHECK(a["meshes_converted"] == 1);
  CHECK(a["mesh_cache_hits"] == 0);
  CHECK(b["meshes_converted"] == 0);
  CHECK(b["mesh_cache_hits"] == 1);
  CHECK(b["cache_dir"] == (dir / "cache").string());
  CHECK(b["cache_files"] == a["cache_files"]);
  CHECK(a["level_set_points"] == b["level_set_points"]);
}

TEST_CASE("mesh sources: the default cache directory follows PBLS_CACHE_DIR, then XDG_CACHE_HOME, then HOME") {
  // Saved and restored: other tests in this process read the defaults.
  auto saved = [](const char* name) -> std::optional<std::string> {
    const char* v = std::getenv(name);
    return v ? std::optional<std::string>(v) : std::nullopt;
  };
  const auto pbls_dir = saved("PBLS_CACHE_DIR"), xdg = saved("XDG_CACHE_HOME"), home = saved("HOME");
  ::setenv("HOME", "/home/someone", 1);
  ::setenv("XDG_CACHE_HOME", "/var/cache/someone", 1);
  ::setenv("PBLS_CACHE_DIR", "/scratch/pbls", 1);
  CHECK(default_cache_dir() == "/scratch/pbls");
  ::setenv("PBLS_CACHE_DIR", "", 1);
  CHECK(default_cache_dir() == "");  // set but empty: caching off
  ::unsetenv("PBLS_CACHE_DIR");
  CHECK(default_cache_dir() == "/var/cache/someone/pbls");
  ::unsetenv("XDG_CACHE_HOME");
  CHECK(default_cache_dir() == "/home/someone/.cache/pbls");
  ::unsetenv("HOME");
  CHECK(default_cache_dir() == "");
  auto restore = [](const char* name, const std::optional<std::string>& v) {
    if (v) ::setenv(name, v->c_str(), 1);
    else ::unsetenv(name);
  };
  restore("PBLS_CACHE_DIR", pbls_dir);
  restore("XDG_CACHE_HOME", xdg);
  restore("HOME", home);
}
