// Silhouettes of meshes converted to level sets through scene files
// against Embree's own triangles of the same file: a closed mesh and one
// with holes (CGAL's elephant and elephant-with-holes, skipped when absent,
// a failure under CI; and generated ones, a torus and a box with a hole,
// always), converted at a spacing h of 1/100 of the
// bounding box diagonal, seen from eight directions at 128 x 128 pixels
// (a pixel is about 0.9 h). The primary-hit masks of the closed mesh must
// agree to an intersection over union of at least 0.995 in every view.
//
// Why 0.995: the elephant covers about 1600 to 2200 pixels with an outline
// of about 400; a level set within a few hundredths of h of the mesh moves
// the outline by a small fraction of a pixel and flips about ten outline
// pixels (worst IoU 0.9962, measured). A level set that loses a thin part
// (a tusk, the tail tip) or bulges by a tenth of h flips tens more.
#include "source_test_util.h"
#include "test_skip.h"

#include "pbls/mesh/mesh.h"
#include "pbls/mesh/generate.h"
#include "render/tracing/scene_file.h"

#include <cmath>

using namespace pbls;
using namespace pbls::render;
using namespace sources_test;

namespace {

struct Case {
  std::string name, path;
  bool open;
  std::string closed_original;  // for an open mesh cut from a closed one, that one
};

// CGAL's elephant and elephant-with-holes (both fetched, else nothing).
std::vector<Case> cgal_cases() {
  const auto closed = cgal_mesh("elephant.off"), open = cgal_mesh("elephant-with-holes.off");
  if (!closed || !open) return {};
  // Every vertex of elephant-with-holes is one of elephant's: its holes
  // are faces taken out of the closed elephant.
  return {{"elephant", *closed, false, ""}, {"elephant-with-holes", *open, true, *closed}};
}

std::vector<Case> generated_cases(const fs::path& dir) {
  const std::string torus = (dir / "torus.off").string(), holed = (dir / "box_with_hole.off").string();
  write_off(torus, make_torus_mesh(Vec3d(0.1, 0.2, 0.0), 1.0, 0.3, 96, 48));
  write_off(holed, make_box_with_hole(Vec3d(-1, -0.6, -0.4), Vec3d(1, 0.6, 0.4), 24, 0.3));
  return {{"torus", torus, false, ""}, {"box-with-hole", holed, true, ""}};
}

// Cameras on eight directions around the box (the six axes and two
// diagonals), far enough that the bounding sphere fits the 30 degree view.
std::vector<Camera> cameras_around(const Box<3>& box, int res) {
  const Vec3f c = 0.5f * (box.lo + box.hi);
  const float radius = 0.5f * (box.hi - box.lo).norm();
  const float dist = 1.05f * radius / std::sin(15.0f * float(M_PI) / 180.0f);
  const Vec3f dirs[] = {Vec3f(1, 0, 0),  Vec3f(-1, 0, 0), Vec3f(0, 1, 0),   Vec3f(0, -1, 0),
                        Vec3f(0, 0, 1),  Vec3f(0, 0, -1), Vec3f(1, 1, 1),   Vec3f(-1, 0.5f, -0.7f)};
  std::vector<Camera> cams;
  for (Vec3f d : dirs) {
    d.normalize();
    CameraParams cp;
    cp.eye = c + dist * d;
    cp.target = c;
    cp.up = std::abs(d.y()) > 0.9f ? Vec3f(0, 0, 1) : Vec3f(0, 1, 0);
    cp.fov_degrees = 30.0f;
    cams.emplace_back(cp, res, res);
  }
  return cams;
}

RenderJob load_shape(const fs::path& dir, const std::string& name, const std::string& shape) {
  write_text(dir / (name + ".json"), scene_json(shape));
  SceneOverrides over;
  over.cache_dir = "";  // no conversion is cached outside the build tree
  return load_scene((dir / (name + ".json")).string(), over);
}

RenderJob load_triangles(const fs::path& dir, const std::string& name, const std::string& path) {
  return load_shape(dir, name, R"({"type": "mesh", "file": ")" + path + R"(", "two_sided": true, "material": "grey"})");
}

// IoU of a against b in every view, each at least `least`; returns the worst.
double check_views(const std::string& what, const Scene& a, const Scene& b, const std::vector<Camera>& cams,
                   bool outlines, double least) {
  double worst = 1.0;
  for (size_t view = 0; view < cams.size(); ++view) {
    const Camera& cam = cams[view];
    std::vector<float> ta = hit_depths(a, cam), tb = hit_depths(b, cam);
    if (outlines) {
      ta = outline(std::move(ta), cam.width(), cam.height());
      tb = outline(std::move(tb), cam.width(), cam.height());
    }
    size_t covered = 0, only_a = 0, only_b = 0;
    const double iou = silhouette_iou(ta, tb, &covered);
    for (size_t i = 0; i < ta.size(); ++i) {
      only_a += ta[i] < kInf && !(tb[i] < kInf);
      only_b += tb[i] < kInf && !(ta[i] < kInf);
    }
    CHECK_MESSAGE(iou >= least, what, ", view ", view, ": IoU ", iou, " over ", covered, " pixels; ", only_a,
                  " hit by the level set only, ", only_b, " by the triangles only");
    CHECK(covered > 1500);
    worst = std::min(worst, iou);
  }
  MESSAGE(what, ": worst IoU ", worst);
  return worst;
}

void check_silhouettes(const fs::path& dir, const std::vector<Case>& cases) {
  for (const Case& c : cases) {
    const pbls::TriangleMesh mesh = read_mesh(c.path);
    const BoxD b = mesh.bounds();
    const double spacing = b.sizes().norm() / 100.0;
    char shape[1024];
    std::snprintf(shape, sizeof shape, R"({"type": "level_set", "mesh": "%s", "spacing": %.9g, "material": "grey"})",
                  c.path.c_str(), spacing);
    const RenderJob ls = load_shape(dir, c.name + "-level-set", shape);
    const RenderJob tri = load_triangles(dir, c.name + "-triangles", c.path);
    REQUIRE(ls.scene->stats().level_sets == 1);
    REQUIRE(tri.scene->stats().triangles == mesh.num_faces());
    MESSAGE(c.name, ": ", mesh.num_faces(), " triangles, ", ls.build.level_set_points, " points at spacing ",
            spacing);
    Box<3> box;
    box.lo = b.min().cast<float>();
    box.hi = b.max().cast<float>();
    const std::vector<Camera> cams = cameras_around(box, 128);
    if (!c.open) {
      check_views(c.name, *ls.scene, *tri.scene, cams, false, 0.995);
      continue;
    }
    // An open mesh: its holes can be seen through (front and back), where
    // the level set, a closed surface by construction (signs by generalised
    // winding number), is hit; so the masks are compared as outlines. The
    // level set spans each hole with a membrane near the winding number's
    // 1/2 surface, flatter than the surface that was cut away, and closes
    // notches that holes make in the outline: about a dozen outline pixels
    // per view that no conversion of an open mesh into a closed surface
    // can match (measured: worst IoU 0.9905 over the eight views against
    // the open mesh's outline, 0.9899 against the closed original; 0.9862
    // for mech-holes-shark). Hence 0.985 for open meshes, against 0.995 for
    // closed ones. Losing a part or a membrane in the wrong place costs
    // hundreds of pixels.
    check_views(c.name + " (outlines)", *ls.scene, *tri.scene, cams, true, 0.985);
    if (!c.closed_original.empty()) {
      // The closed elephant, every pixel: the holes closed where it was.
      const RenderJob orig = load_triangles(dir, c.name + "-original", c.closed_original);
      check_views(c.name + " against the closed original", *ls.scene, *orig.scene, cams, false, 0.985);
    }
  }
}

}  // namespace

TEST_CASE("silhouettes: CGAL's elephants converted at 1/100 of the diagonal match Embree's triangles from eight directions") {
  const auto cases = cgal_cases();
  PBLS_REQUIRE_INPUT(!cases.empty(), (cgal_mesh("elephant.off") ? sources_test::missing_cgal_mesh("elephant-with-holes.off")
                                                                 : sources_test::missing_cgal_mesh("elephant.off")));
  check_silhouettes(scratch_dir("silhouette_cgal"), cases);
}

TEST_CASE("silhouettes: generated meshes converted at 1/100 of the diagonal match Embree's triangles from eight directions") {
  const fs::path dir = scratch_dir("silhouette_generated");
  check_silhouettes(dir, generated_cases(dir));
}
