// The render pipeline (render/tracing/pipeline.h): what render_job writes is
// what it returns, stamped as the file comment says; the camera option
// reaches the render; and a job that fails, at the display transform before
// the render or at the last file after it, leaves nothing of itself behind.
#include "render/tracing/pipeline.h"

#include "pbls/base/error.h"
#include "render/imaging/image.h"
#include "render/imaging/image_diff.h"
#include "render/tracing/sequence.h"
#include "render_test_util.h"

#include <doctest/doctest.h>

#include <sys/wait.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

using namespace pbls;
using namespace pbls::render;
namespace fs = std::filesystem;
using pbls::render::test::scratch_dir;
using pbls::render::test::write_text;

namespace {

// A diffuse sphere on the path tracer, every optional layer, a handful of
// pixels: small enough to render in milliseconds, with every layer non-trivial.
std::string tiny_scene(const std::string& film_extra = "") {
  return R"({
    "camera": {"type": "pinhole", "eye": [0, 0, 4], "target": [0, 0, 0], "fov": 30},
    "film": {"resolution": [12, 8], "layers": ["variance", "albedo", "normal", "depth"])" +
         film_extra + R"(},
    "integrator": {"type": "path", "spp": 4, "max_depth": 3, "seed": 7},
    "materials": {"grey": {"type": "diffuse", "albedo": 0.5}},
    "lights": [{"type": "environment", "radiance": 1.0}],
    "shapes": [{"type": "sphere", "center": [0, 0, 0], "radius": 1, "material": "grey"}]})";
}

std::string read_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

std::vector<std::string> entries(const fs::path& dir) {
  std::vector<std::string> v;
  for (const auto& e : fs::directory_iterator(dir)) v.push_back(e.path().filename().string());
  std::sort(v.begin(), v.end());
  return v;
}

bool same_pixels(const Image& a, const Image& b) {
  return a.width() == b.width() && a.height() == b.height() && a.channels() == b.channels() &&
         std::memcmp(a.data().data(), b.data().data(), a.data().size() * sizeof(float)) == 0;
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}

}  // namespace

TEST_CASE("pipeline: the EXR holds the returned layers and stamps, the PNG is their display view") {
  const fs::path dir = scratch_dir("pipeline_outputs");
  write_text(dir / "tiny.json", tiny_scene(R"(, "view": "Filmic", "exposure": 0.5)"));
  const RenderJob job = load_scene((dir / "tiny.json").string());
  RenderOptions o;
  o.exr = (dir / "out" / "tiny.exr").string();  // out/ does not exist yet
  o.png = (dir / "out" / "tiny.png").string();
  o.frame = FrameStamp{3, 0.1};
  o.threads = 2;
  // Called from the workers.
  std::atomic<int> progress_calls{0};
  std::atomic<bool> finished{false};
  o.progress = [&](double f) {
    ++progress_calls;
    if (f == 1.0) finished = true;
  };
  const auto wall0 = std::chrono::steady_clock::now();
  const RenderOutputs r = render_job(job, o);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  CHECK(r.exr == o.exr);
  CHECK(r.png == o.png);
  CHECK(entries(dir / "out") == std::vector<std::string>{"tiny.exr", "tiny.png"});

  const RenderLayers back = read_layers(o.exr);
  CHECK(same_pixels(back.color, r.layers.color));
  CHECK(same_pixels(back.variance, r.layers.variance));
  CHECK(same_pixels(back.albedo, r.layers.albedo));
  CHECK(same_pixels(back.normal, r.layers.normal));
  CHECK(same_pixels(back.depth, r.layers.depth));
  CHECK(back.metadata == r.layers.metadata);
  CHECK(back.metadata.at("pbls:scene") == job.path);
  CHECK(back.metadata.at("pbls:resolution") == "12x8");
  CHECK(back.metadata.at("pbls:frame") == "3");
  CHECK(back.metadata.at("pbls:time") == "0.10000000000000001");  // 17 digits: reads back as the double 0.1
  CHECK(std::stod(back.metadata.at("pbls:time")) == 0.1);
  CHECK(back.metadata.at("pbls:spp") == "4");
  CHECK(back.metadata.at("pbls:seed") == "7");
  // `pbls diff` finds the sample count where the renderer put it and uses
  // Student's t with it (a key read by one side and written by the other
  // under another name would leave it on the normal distribution).
  const DiffResult self = compare_images(back, back);
  CHECK(self.student_t);
  CHECK(self.render_spp == 4);
  CHECK(self.reference_spp == 4);

  // The PNG is the display path's file, byte for byte: the film's view and
  // exposure reached it.
  const fs::path display = dir / "display.png";
  write_display_png(display.string(), r.layers.color, job.display);
  CHECK(read_bytes(o.png) == read_bytes(display));
  DisplaySettings standard = job.display;
  standard.view = "Standard";
  write_display_png((dir / "standard.png").string(), r.layers.color, standard);
  CHECK(read_bytes(o.png) != read_bytes(dir / "standard.png"));

  CHECK(r.integrator == "path");
  CHECK(r.stats.samples == 12u * 8u * 4u);
  CHECK(r.stats.trace.rays >= r.stats.samples);
  CHECK(r.stats.nan_samples == 0);
  // The render's own clock runs inside render_job's: its seconds are
  // positive and at most the wall time around the call, and the rate is
  // the traced rays over them (a zero, NaN or stale timer fails).
  CHECK(r.stats.seconds > 0.0);
  CHECK(r.stats.seconds <= wall);
  CHECK(r.rays_per_second() == doctest::Approx(double(r.stats.trace.rays) / r.stats.seconds));
  CHECK(r.rays_per_second() >= double(r.stats.trace.rays) / wall);
  CHECK(progress_calls > 0);
  CHECK(finished);

  // Without a frame there is no frame stamp; without paths nothing is
  // written, and the image is the same.
  const RenderOutputs still = render_job(job);
  CHECK(still.exr.empty());
  CHECK(still.layers.metadata.count("pbls:frame") == 0);
  CHECK(still.layers.metadata.count("pbls:time") == 0);
  CHECK(same_pixels(still.layers.color, r.layers.color));
  CHECK(entries(dir / "out") == std::vector<std::string>{"tiny.exr", "tiny.png"});
}

TEST_CASE("pipeline: the camera option replaces the job's camera") {
  const fs::path dir = scratch_dir("pipeline_camera");
  write_text(dir / "tiny.json", tiny_scene());
  const RenderJob job = load_scene((dir / "tiny.json").string());
  const RenderOutputs own = render_job(job);
  RenderOptions same;
  same.camera = job.camera;
  CHECK(same_pixels(render_job(job, same).layers.color, own.layers.color));
  // Half a unit to the side: the sphere moves in the frame.
  RenderOptions moved;
  moved.camera = job.camera;
  moved.camera->eye += Vec3f(0.5f, 0, 0);
  moved.camera->target += Vec3f(0.5f, 0, 0);
  const RenderOutputs r = render_job(job, moved);
  CHECK_FALSE(same_pixels(r.layers.depth, own.layers.depth));
}

TEST_CASE("pipeline: a display the OCIO config lacks fails before the render and writes nothing") {
  const fs::path dir = scratch_dir("pipeline_bad_display");
  write_text(dir / "bad.json", tiny_scene(R"(, "display": "Nope")"));
  const std::string scene = (dir / "bad.json").string();
  const RenderJob job = load_scene(scene);
  RenderOptions o;
  o.exr = (dir / "out" / "bad.exr").string();
  o.png = (dir / "out" / "bad.png").string();
  bool rendered = false;
  o.progress = [&](double) { rendered = true; };
  const std::string e = error_of([&] { render_job(job, o); });
  CHECK(e.rfind(scene + ": ", 0) == 0);
  CHECK(e.find("unknown display 'Nope'") != std::string::npos);
  CHECK_FALSE(rendered);
  CHECK_FALSE(fs::exists(dir / "out"));
  CHECK_THROWS_AS(check_outputs(job), Error);

  // The program: exit 1, the message on stderr, no output directory.
  const std::string pbls = (fs::path(PBLS_BINARY_DIR) / "renderer" / "pbls").string();
  const std::string cmd = "'" + pbls + "' render '" + scene + "' --out '" + (dir / "cli").string() + "' 2> '" +
                          (dir / "stderr.txt").string() + "'";
  const int status = std::system(cmd.c_str());
  REQUIRE(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 1);
  CHECK(read_bytes(dir / "stderr.txt").find("unknown display 'Nope'") != std::string::npos);
  CHECK_FALSE(fs::exists(dir / "cli"));

  // A simulated sequence fails before its first point cache.
  write_text(dir / "seq.json", R"({
    "camera": {"type": "pinhole", "eye": [0, 0, 4], "target": [0, 0, 0]},
    "film": {"resolution": [6, 4], "display": "Nope"}, "integrator": {"type": "normals", "spp": 1},
    "materials": {"grey": {"type": "diffuse"}},
    "shapes": [{"type": "level_set", "material": "grey", "shape": {"type": "sphere", "radius": 1}, "spacing": 0.2}],
    "sequence": {"frames": 2, "fps": 20, "simulation": {"level_set": 0, "operations": [{"type": "mean_curvature"}]}}})");
  SequenceOptions so;
  so.out = dir / "frames";
  CHECK(error_of([&] { render_sequence((dir / "seq.json").string(), so); }).find("unknown display 'Nope'") !=
        std::string::npos);
  CHECK_FALSE(fs::exists(dir / "frames"));
}

TEST_CASE("pipeline: when the PNG cannot be written the EXR does not appear either, and old outputs stay") {
  const fs::path dir = scratch_dir("pipeline_half");
  write_text(dir / "tiny.json", tiny_scene());
  const RenderJob job = load_scene((dir / "tiny.json").string());
  // The PNG's name is taken by a directory: the render succeeds and only the
  // last file's commit can fail.
  fs::create_directories(dir / "out" / "tiny.png");
  write_text(dir / "out" / "tiny.png" / "keep", "x");
  RenderOptions o;
  o.exr = (dir / "out" / "tiny.exr").string();
  o.png = (dir / "out" / "tiny.png").string();
  const std::string e = error_of([&] { render_job(job, o); });
  CHECK(e.find(o.png) != std::string::npos);
  CHECK(e.find("rename") != std::string::npos);
  CHECK(entries(dir / "out") == std::vector<std::string>{"tiny.png"});  // no EXR, no temporaries

  // An EXR of an earlier render keeps its content.
  write_text(o.exr, "earlier render");
  CHECK_THROWS_AS(render_job(job, o), Error);
  CHECK(read_bytes(o.exr) == "earlier render");
  CHECK(entries(dir / "out") == std::vector<std::string>{"tiny.exr", "tiny.png"});
}
