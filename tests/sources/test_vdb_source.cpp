// Level sets imported from OpenVDB grids (the "vdb" key of a level_set
// shape). The file is made by OpenVDB's own tools: vdb_tool (Debian's
// libopenvdb-tools) when installed, else OpenVDB's library
// (tools::createLevelSetSphere), so our writer is not what we read. The
// grid is loaded through a scene file and traced; silhouettes and hit
// distances are checked against the exact sphere.
#include "source_test_util.h"

#include "pbls/base/error.h"
#include "render/tracing/scene_file.h"

#include <openvdb/openvdb.h>
#include <openvdb/tools/LevelSetSphere.h>

#include <cmath>
#include <cstdlib>

using namespace pbls;
using namespace pbls::render;
using namespace sources_test;

namespace {

struct Ball {
  Vec3f centre;
  float radius;
};

// Two spheres in one file, "decoy" first and "sphere" (first by creation
// and by name: vdb_tool appears to order grids by name); the scene asks
// for "sphere", so a reader that takes the first grid fails the test.
std::string make_vdb(const fs::path& dir, const Ball& decoy, const Ball& ball, double voxel, std::string* how) {
  const std::string path = (dir / "spheres.vdb").string();
  const std::string tool = PBLS_VDB_TOOL;
  auto arg = [](const Ball& b, const char* name, double vx) {
    char s[256];
    std::snprintf(s, sizeof s, " -sphere radius=%.9g 'center=(%.9g,%.9g,%.9g)' voxel=%.9g width=3 name=%s", b.radius,
                  b.centre.x(), b.centre.y(), b.centre.z(), vx, name);
    return std::string(s);
  };
  if (!tool.empty() && tool.find("NOTFOUND") == std::string::npos) {
    *how = "vdb_tool";
    const std::string cmd = "'" + tool + "'" + arg(decoy, "decoy", voxel) + arg(ball, "sphere", voxel) + " -write '" +
                            path + "' > '" + (dir / "vdb_tool.log").string() + "' 2>&1";
    REQUIRE_MESSAGE(std::system(cmd.c_str()) == 0, "vdb_tool failed: ", cmd);
  } else {
    *how = "OpenVDB's createLevelSetSphere";
    openvdb::initialize();
    openvdb::GridPtrVec grids;
    for (const auto& [b, name] : {std::pair{decoy, "decoy"}, std::pair{ball, "sphere"}}) {
      auto g = openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(
          b.radius, openvdb::Vec3f(b.centre.x(), b.centre.y(), b.centre.z()), float(voxel), 3.0f);
      g->setName(name);
      grids.push_back(g);
    }
    openvdb::io::File f(path);
    f.write(grids);
    f.close();
  }
  // The decoy must come first, or taking the first grid would pass.
  openvdb::initialize();
  openvdb::io::File f(path);
  f.open();
  const auto grids = f.getGrids();
  REQUIRE(grids->size() == 2);
  CHECK(grids->front()->getName() == "decoy");
  f.close();
  return path;
}

// First hit of the ray with the sphere (the ray starts outside), or +inf.
float sphere_hit(const Ray& r, const Ball& b, float* closest_approach) {
  const Vec3f oc = r.o - b.centre;
  const float t_mid = -oc.dot(r.d);
  const float d2 = (oc + t_mid * r.d).squaredNorm();
  *closest_approach = std::sqrt(d2);
  if (d2 > b.radius * b.radius) return kInf;
  return t_mid - std::sqrt(b.radius * b.radius - d2);
}

}  // namespace

TEST_CASE("vdb sources: an OpenVDB sphere renders with the exact silhouette and hit distances") {
  const fs::path dir = scratch_dir("vdb_sphere");
  const double h = 0.04;
  const Ball decoy{Vec3f(-2.0f, 0.0f, 0.0f), 0.5f}, ball{Vec3f(0.3f, -0.2f, 0.1f), 0.8f};
  std::string how;
  const std::string vdb = make_vdb(dir, decoy, ball, h, &how);
  MESSAGE("the .vdb was made by ", how);
  write_text(dir / "scene.json",
             scene_json(R"({"type": "level_set", "vdb": "spheres.vdb", "grid": "sphere", "material": "grey"})"));
  const RenderJob job = load_scene((dir / "scene.json").string());
  REQUIRE(job.scene->stats().level_sets == 1);

  CameraParams cp;
  cp.eye = Vec3f(1.5f, 1.0f, 3.5f);
  cp.target = ball.centre;
  cp.fov_degrees = 35.0f;
  const Camera cam(cp, 96, 96);
  const std::vector<float> t = hit_depths(*job.scene, cam);
  size_t mask_checked = 0, mask_wrong = 0, depth_checked = 0;
  double depth_max = 0.0;
  for (int y = 0; y < cam.height(); ++y) {
    for (int x = 0; x < cam.width(); ++x) {
      const Ray r = cam.generate_ray(Vec2f(float(x) + 0.5f, float(y) + 0.5f), Vec2f::Zero());
      float approach;
      const float exact = sphere_hit(r, ball, &approach);
      const float got = t[size_t(y) * size_t(cam.width()) + size_t(x)];
      // The mask must agree wherever the ray passes more than 1% of a voxel
      // from the silhouette (the decoy is out of view).
      if (std::abs(approach - ball.radius) > 0.01f * float(h)) {
        ++mask_checked;
        mask_wrong += (exact < kInf) != (got < kInf);
      }
      // Depth where the ray meets the surface at cos > 0.3, so that the
      // 1/cos amplification is at most 3.3.
      if (exact < kInf && got < kInf) {
        const Vec3f n = (r.at(exact) - ball.centre).normalized();
        if (-n.dot(r.d) > 0.3f) {
          ++depth_checked;
          depth_max = std::max(depth_max, double(std::abs(got - exact)));
        }
      }
    }
  }
  CHECK(mask_checked > 9000);
  CHECK(mask_wrong == 0);
  CHECK(depth_checked > 2000);
  // OpenVDB stores exact distances at voxel centres, so the quadratic fits
  // are exact to O(h^3) (about 1e-4 here, tests/vdb); 2% of a voxel, times
  // the 1/cos allowance, bounds the depth error.
  CHECK(depth_max < 0.02 * h * 3.3);
  MESSAGE("largest depth error ", depth_max / h, " voxels over ", depth_checked, " pixels");
}

TEST_CASE("vdb sources: the first level-set grid when no name is given, and the kernel radius can be set") {
  const fs::path dir = scratch_dir("vdb_first");
  const Ball decoy{Vec3f(0.0f, 0.0f, 0.0f), 0.5f}, ball{Vec3f(0.0f, 0.0f, -3.0f), 0.8f};
  std::string how;
  make_vdb(dir, decoy, ball, 0.05, &how);
  MESSAGE("the .vdb was made by ", how);
  for (const char* extra : {"", R"(, "kernel_radius": 0.15)"}) {
    write_text(dir / "scene.json",
               scene_json(std::string(R"({"type": "level_set", "vdb": "spheres.vdb", "material": "grey")") + extra + "}"));
    const RenderJob job = load_scene((dir / "scene.json").string());
    // Down the z axis from z = 5: the first grid, the decoy (radius 0.5 at
    // the origin), is in front of the other sphere.
    Ray ray;
    ray.o = Vec3f(0, 0, 5);
    ray.d = Vec3f(0, 0, -1);
    SurfaceHit hit;
    REQUIRE(job.scene->intersect(ray, &hit));
    CHECK(std::abs(hit.p.z() - 0.5f) < 0.002f);
  }
}

TEST_CASE("vdb sources: a grid the file does not hold is an error at the scene's 'grid' key, listing the grids") {
  const fs::path dir = scratch_dir("vdb_missing_grid");
  std::string how;
  make_vdb(dir, Ball{Vec3f(0, 0, 0), 0.5f}, Ball{Vec3f(0, 0, -3), 0.5f}, 0.1, &how);
  write_text(dir / "scene.json",
             scene_json(R"({"type": "level_set", "vdb": "spheres.vdb", "grid": "density", "material": "grey"})"));
  std::string msg;
  try {
    load_scene((dir / "scene.json").string());
  } catch (const Error& e) {
    msg = e.what();
  }
  INFO(msg);
  // file:line:col: /json/pointer: the reader's message naming the file.
  CHECK(msg.find("scene.json:3:") != std::string::npos);
  CHECK(msg.find("/shapes/0/grid: ") != std::string::npos);
  CHECK(msg.find("spheres.vdb") != std::string::npos);
  CHECK(msg.find("density") != std::string::npos);
  CHECK(msg.find("decoy") != std::string::npos);
  CHECK(msg.find("'sphere'") != std::string::npos);
}
