// Image regressions and determinism.
//
// Each scene of tests/render/scenes is rendered at its own seed and sample
// count and compared with images/regression/<scene>.exr, a reference
// rendered with 8 times the samples and another seed, by two noise-aware
// tests: the imaging library's per-pixel Z-test (Sidak over all pixels,
// Student's t), and a Z-test of 8x8 block means, which sees changes too
// small per pixel to show at 32 samples (tests/render/README.md). On a
// failure the render and a difference heat map are written under
// <build>/tests/render/failures/. To regenerate the references on purpose:
//   tests/render/regenerate_references.sh [BUILD_DIR]
// (with PBLS_REGENERATE_REFERENCES set, every case writes its reference and
// fails, so a regeneration can never pass as a test run).
#include "render_test_util.h"

#include "render/imaging/image_diff.h"

#include <doctest/doctest.h>

#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

using namespace pbls;
using namespace pbls::render;
namespace fs = std::filesystem;

namespace {

const fs::path kScenes = fs::path(PBLS_SOURCE_DIR) / "tests" / "render" / "scenes";
const fs::path kReferences = fs::path(PBLS_SOURCE_DIR) / "images" / "regression";
const fs::path kFailures = fs::path(PBLS_BINARY_DIR) / "tests" / "render" / "failures";
constexpr int kReferenceSppFactor = 8;
constexpr uint64_t kReferenceSeed = 1000;
constexpr int kBlock = 8;

bool regenerating() {
  const char* e = std::getenv("PBLS_REGENERATE_REFERENCES");
  return e && std::strcmp(e, "0") != 0 && *e;
}

struct Verdict {
  bool pass = false;
  std::string text;
};

// Compares with the reference; on failure writes the render and the
// difference images for a person to look at.
Verdict compare(const std::string& name, const RenderLayers& render, const RenderLayers& reference) {
  const DiffResult d = compare_images(render, reference);
  const test::BlockMeanResult blocks = test::block_mean_test(render, reference, kBlock);
  const double z_limit = test::sidak_z(3 * blocks.blocks);
  Verdict v;
  v.pass = d.pass && blocks.max_abs_z < z_limit;
  std::ostringstream os;
  os << name << ": " << diff_verdict(d) << "; block means: max |z| " << blocks.max_abs_z << " (limit " << z_limit
     << " over " << blocks.blocks << " blocks)";
  v.text = os.str();
  if (!v.pass) {
    fs::create_directories(kFailures);
    write_exr((kFailures / (name + ".exr")).string(), render);
    write_diff_image((kFailures / (name + "_diff.png")).string(), d);
    write_diff_image((kFailures / (name + "_diff.exr")).string(), d);
    v.text += "\n  wrote " + (kFailures / name).string() + ".exr and " + name + "_diff.png/.exr";
  }
  return v;
}

void regression_case(const std::string& name) {
  const std::string scene = (kScenes / (name + ".json")).string();
  const std::string ref_path = (kReferences / (name + ".exr")).string();
  if (regenerating()) {
    const RenderJob job = load_scene(scene);
    SceneOverrides over;
    over.spp = job.settings.spp * kReferenceSppFactor;
    over.seed = kReferenceSeed;
    fs::create_directories(kReferences);
    RenderLayers reference = test::render_file(scene, over);
    // The scene's path on this machine stays out of the repository.
    reference.metadata.erase("pbls:scene");
    write_exr(ref_path, reference);
    // A regeneration run compares nothing, so it must not count as a pass:
    // every case fails, naming the file it wrote
    // (tests/render/regenerate_references.sh expects that).
    FAIL_CHECK("regenerated " << ref_path << " (PBLS_REGENERATE_REFERENCES is set: nothing was tested)");
    return;
  }
  REQUIRE_MESSAGE(fs::exists(ref_path), "no reference ", ref_path, "; see tests/render/README.md");
  const RenderLayers reference = read_layers(ref_path);
  const Verdict v = compare(name, test::render_file(scene), reference);
  MESSAGE(v.text);
  CHECK_MESSAGE(v.pass, v.text);
}

}  // namespace

TEST_CASE("regression: cornell box (level-set sphere, rough copper, area light)") { regression_case("cornell"); }
TEST_CASE("regression: materials (plastic and glass level sets, gold, sun, thin lens)") {
  regression_case("materials");
}
TEST_CASE("regression: mesh (assimp OFF file, sphere light, box filter)") { regression_case("mesh"); }

TEST_CASE("regression: a light 5% brighter fails the comparison") {
  // The cornell scene with its only light's radiance scaled by 1.05.
  std::ifstream in(kScenes / "cornell.json");
  std::stringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  const std::string from = "\"radiance\": 5.0", to = "\"radiance\": 5.25";
  const size_t at = text.find(from);
  REQUIRE(at != std::string::npos);
  text.replace(at, from.size(), to);
  const fs::path dir = fs::path(PBLS_BINARY_DIR) / "tests" / "render" / "scratch";
  fs::create_directories(dir);
  const fs::path brighter = dir / "cornell_brighter.json";
  std::ofstream(brighter) << text;
  const fs::path ref = kReferences / "cornell.exr";
  REQUIRE(fs::exists(ref));
  const RenderLayers reference = read_layers(ref.string());
  const RenderLayers render = test::render_file(brighter.string());
  CHECK(test::image_mean(render.color) > 1.03 * test::image_mean(reference.color));
  const Verdict v = compare("cornell_brighter", render, reference);
  MESSAGE(v.text);
  CHECK_FALSE(v.pass);
}

TEST_CASE("determinism: 1 and 2 threads give bit-identical images") {
  const std::string scene = (kScenes / "cornell.json").string();
  // Many tiles, few samples: both workers take part.
  SceneOverrides fewer;
  fewer.spp = 4;
  fewer.width = 128;
  fewer.height = 96;
  const RenderLayers a = test::render_file(scene, fewer, 1);
  const RenderLayers b = test::render_file(scene, fewer, 2);
  REQUIRE(a.color.data().size() == b.color.data().size());
  CHECK(std::memcmp(a.color.data().data(), b.color.data().data(), a.color.data().size() * sizeof(float)) == 0);
  CHECK(std::memcmp(a.variance.data().data(), b.variance.data().data(),
                    a.variance.data().size() * sizeof(float)) == 0);
  CHECK(std::memcmp(a.albedo.data().data(), b.albedo.data().data(), a.albedo.data().size() * sizeof(float)) == 0);
  CHECK(std::memcmp(a.depth.data().data(), b.depth.data().data(), a.depth.data().size() * sizeof(float)) == 0);
  // And a different seed gives a different image (the seed reaches the sampler).
  SceneOverrides other_seed = fewer;
  other_seed.seed = 12345;
  const RenderLayers c = test::render_file(scene, other_seed, 2);
  CHECK(std::memcmp(a.color.data().data(), c.color.data().data(), a.color.data().size() * sizeof(float)) != 0);
}

// The variance layer must be the variance of each pixel's mean: compare it
// with the spread of the means over renders with independent seeds. The
// sampler is stratified, so the true variance is below the sample variance
// over n that the layer holds; the layer may overestimate by a few times,
// not underestimate, and not be off by the factor n = 16 of a missing
// division.
TEST_CASE("regression: the variance layer estimates the variance of the pixel means") {
  const std::string scene = (kScenes / "mesh.json").string();
  SceneOverrides over;
  over.spp = 16;
  over.width = over.height = 24;
  const int renders = 8;
  std::vector<RenderLayers> r;
  for (int k = 0; k < renders; ++k) {
    over.seed = uint64_t(100 + k);
    r.push_back(test::render_file(scene, over));
  }
  double spread = 0.0, layer = 0.0;
  for (size_t i = 0; i < r[0].color.data().size(); ++i) {
    double m = 0.0, q = 0.0, v = 0.0;
    for (const auto& x : r) m += x.color.data()[i];
    m /= renders;
    for (const auto& x : r) {
      q += (x.color.data()[i] - m) * (x.color.data()[i] - m);
      v += x.variance.data()[i];
    }
    spread += q / (renders - 1);
    layer += v / renders;
  }
  const double ratio = layer / spread;
  MESSAGE("variance layer / observed variance of the means: ", ratio);
  CHECK(ratio > 0.5);
  CHECK(ratio < 8.0);
}
