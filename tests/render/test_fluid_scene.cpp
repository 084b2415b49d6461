// Fluid sequences (/sequence/fluid, renderer/tracing/scene_fluid.cpp): the
// keys and their located errors, the point caches (particles with their
// velocities first, then the free surface's points, all with values),
// resuming bit for bit, --frames, and bad input refused before anything is
// written. Nothing here depends on the solver's dynamics: the scenes hold
// 64 particles and run a few frames.
#include "render/tracing/sequence.h"

#include "pbls/base/error.h"
#include "pbls/fluids/particles.h"
#include "pbls/evolution/fluid_surface.h"
#include "pbls/evolution/topology.h"
#include "pbls/evolution/volume.h"
#include "pbls/io/ply.h"

#include "render_test_util.h"

#include <doctest/doctest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

using namespace pbls;
using namespace pbls::render;
namespace fs = std::filesystem;
using pbls::render::test::error_of;
using pbls::render::test::read_bytes;
using pbls::render::test::scratch_dir;
using pbls::render::test::write_text;

namespace {

// A 0.2 m cube of water (spacing 0.05: 4 x 4 x 4 = 64 particles) in a
// 0.4 m box; `fluid` replaces keys of the fluid object (a JSON fragment
// that starts with a comma, or is empty).
std::string fluid_scene(const std::string& fluid, const std::string& shape_extra = "") {
  return std::string(R"({
    "film": {"resolution": [6, 4]}, "integrator": {"type": "normals", "spp": 1},
    "camera": {"type": "pinhole", "eye": [0.2, 0.3, 1.5], "target": [0.2, 0.1, 0.2]},
    "materials": {"water": {"type": "dielectric", "ior": 1.33}},
    "shapes": [{"type": "level_set", "name": "water", "material": "water")") + shape_extra + R"(}],
    "sequence": {"frames": 4, "fps": 20, "fluid": {
      "level_set": "water",
      "domain": {"min": [0, 0, 0], "max": [0.4, 0.4, 0.4]},
      "regions": [{"shape": {"type": "box", "center": [0.1, 0.1, 0.1], "half_extents": [0.1, 0.1, 0.1]}}],
      "spacing": 0.05)" + fluid + R"(}}})";
}

}  // namespace

TEST_CASE("fluid scene: the caches hold the particles with velocities and the surface's values, Open3D's PLY") {
  const fs::path dir = scratch_dir("fluid_caches");
  write_text(dir / "tank.json", fluid_scene(R"(, "obstacles": [{"shape": {"type": "sphere", "center": [0.3, 0.05, 0.3], "radius": 0.08}}],
      "inflows": [{"min": [0.3, 0.3, 0.3], "max": [0.4, 0.4, 0.4], "velocity": [0, -1, 0], "end": 0.1}],
      "gravity": [0, -9.81, 0], "density": 1000, "viscosity": 1e-6, "cfl": 0.5, "max_dt": 0.005)"));
  SequenceOptions opt;
  opt.out = dir / "out";
  opt.simulate_only = true;
  const SequenceReport r = render_sequence((dir / "tank.json").string(), opt);
  CHECK(r.simulated_steps == 3);
  for (int k = 0; k < 4; ++k) {
    const fs::path ply = frame_file(opt.out, "tank", k, "ply");
    REQUIRE(fs::exists(ply));
    const PointCache c = read_point_cache(ply.string());
    CHECK(c.frame == k);
    CHECK(c.time == doctest::Approx(k / 20.0));
    // Frame 0: the 64 particles of the box region, on the lattice.
    if (k == 0) CHECK(c.particles == 64);
    CHECK(c.particles >= 64);  // the inflow adds
    CHECK(size_t(c.level_set.size()) > size_t(c.particles));  // the surface's own points follow
    CHECK(c.level_set.points().has_velocity());
    // The level set is a signed distance: negative at some particle,
    // positive at some surface point, a zero crossing in between.
    float lo = 1e9f, hi = -1e9f;
    for (const float v : c.level_set.points().value) lo = std::min(lo, v), hi = std::max(hi, v);
    CHECK(lo < 0.0f);
    CHECK(hi > 0.0f);
    // Binary little-endian PLY with one vertex element of floats, the
    // layout Open3D's and CloudCompare's readers take.
    const std::string bytes = read_bytes(ply);
    const std::string header = bytes.substr(0, bytes.find("end_header"));
    for (const char* line : {"format binary_little_endian 1.0", "element vertex", "property float x",
                             "property float value", "property float vx", "property float vz",
                             "property float density", "comment pbls_particles"})
      CHECK_MESSAGE(header.find(line) != std::string::npos, line);
    // The density, state the solver continues from (sequence.h): one a
    // particle, rho0 = 1000 at frame 0 (the lattice at rest), within 10%
    // of it after (a 64-particle block has no interior: its summation
    // density is far from a pool's, but the continuity equation moves it
    // by a few per cent only at these speeds).
    REQUIRE(c.density.size() == size_t(c.particles));
    for (size_t j = 0; j < c.density.size(); ++j) {
      if (k == 0) CHECK(c.density[j] == 1000.0);
      CHECK(std::abs(c.density[j] / 1000.0 - 1.0) < 0.1);
    }
  }
  // Frame 0's particle velocities are zero (the water starts at rest) and
  // its first particle is the lattice cell centre (0.025, 0.025, 0.025).
  const PointCache c0 = read_point_cache(frame_file(opt.out, "tank", 0, "ply").string());
  const PointCloud<3>& pts = c0.level_set.points();
  bool found = false;
  for (size_t i = 0; i < pts.size(); ++i)
    if (c0.level_set.input_index()[i] == 0) {
      found = true;
      CHECK((pts.position(i) - Vec3f(0.025f, 0.025f, 0.025f)).norm() < 1e-6f);
      CHECK(pts.velocity_of(i).norm() == 0.0f);
    }
  CHECK(found);
}

TEST_CASE("fluid scene: the frames move: a block of water in free fall drops by g t^2 / 2") {
  // A 64-particle block high in a 4 m box, falling for 3 frames of 1/20 s:
  // it meets nothing, so its pressure forces are internal and its centre of
  // mass falls as a body does, by g t^2 / 2 = 0.110 m at t = 0.15 s. The
  // time stepping (semi-implicit Euler at dt <= max_dt) is first order:
  // its error is about g t dt / 2 = 0.0037 m (3%) at dt = 0.005, so the tolerance
  // is 10% of the drop.
  const fs::path dir = scratch_dir("fluid_fall");
  std::string scene = fluid_scene(R"(, "gravity": [0, -9.81, 0], "cfl": 0.5, "max_dt": 0.005)");
  const auto replace = [&](const std::string& from, const std::string& to) {
    const size_t at = scene.find(from);
    REQUIRE(at != std::string::npos);
    scene.replace(at, from.size(), to);
  };
  replace(R"("max": [0.4, 0.4, 0.4])", R"("max": [4, 4, 4])");
  replace(R"("center": [0.1, 0.1, 0.1])", R"("center": [2, 3, 2])");
  write_text(dir / "fall.json", scene);
  SequenceOptions opt;
  opt.out = dir / "out";
  opt.simulate_only = true;
  render_sequence((dir / "fall.json").string(), opt);
  const auto mean_height = [&](int k) {
    const PointCache c = read_point_cache(frame_file(opt.out, "fall", k, "ply").string());
    REQUIRE(c.particles == 64);
    double y = 0.0;
    for (size_t i = 0; i < c.level_set.size(); ++i)
      if (c.level_set.input_index()[i] < 64) y += c.level_set.points().position(i).y();
    return y / 64.0;
  };
  const double drop = mean_height(0) - mean_height(3);
  const double t = 3.0 / 20.0, expected = 0.5 * 9.81 * t * t;
  INFO("drop " << drop << " m, g t^2 / 2 = " << expected << " m");
  CHECK(std::abs(drop - expected) < 0.1 * expected);
}

TEST_CASE("fluid scene: a run resumed from a point cache is bit-identical to the uninterrupted run, --frames") {
  const fs::path dir = scratch_dir("fluid_resume");
  write_text(dir / "drop.json", fluid_scene(R"(, "inflows": [{"min": [0.3, 0.3, 0.3], "max": [0.4, 0.4, 0.4],
      "velocity": [0, -1, 0], "start": 0.04, "end": 0.12}], "max_dt": 0.004)"));
  SequenceOptions opt;
  opt.out = dir / "full";
  opt.simulate_only = true;
  const SequenceReport full = render_sequence((dir / "drop.json").string(), opt);
  CHECK(full.resumed_from == -1);
  // Interrupted after frame 1: frames 2 and 3 come from frame 1's cache.
  const fs::path part = dir / "part";
  fs::create_directories(part);
  for (int k = 0; k <= 1; ++k) fs::copy_file(frame_file(opt.out, "drop", k, "ply"), frame_file(part, "drop", k, "ply"));
  opt.out = part;
  const SequenceReport resumed = render_sequence((dir / "drop.json").string(), opt);
  CHECK(resumed.resumed_from == 1);
  CHECK(resumed.simulated_steps == 2);
  for (int k = 2; k < 4; ++k)
    CHECK_MESSAGE(read_bytes(frame_file(part, "drop", k, "ply")) == read_bytes(frame_file(dir / "full", "drop", k, "ply")),
                  "frame ", k);

  // A cache of the same scene without the density (as a hand-edited or
  // foreign file would be) cannot be continued: the run falls back to the
  // frame before it, and still ends bit-identical.
  const fs::path strip = dir / "strip";
  fs::create_directories(strip);
  for (int k = 0; k <= 1; ++k) fs::copy_file(frame_file(dir / "full", "drop", k, "ply"), frame_file(strip, "drop", k, "ply"));
  {
    PlyInfo info;
    const std::string f1 = frame_file(strip, "drop", 1, "ply").string();
    const PointCloud<3> cloud = read_ply<3>(f1, &info);
    REQUIRE(info.extra.count("density") == 1);
    info.extra.clear();
    write_ply<3>(f1, cloud, info);
    CHECK(read_point_cache(f1).density.empty());
  }
  opt.out = strip;
  const SequenceReport fell_back = render_sequence((dir / "drop.json").string(), opt);
  CHECK(fell_back.resumed_from == 0);
  for (int k = 2; k < 4; ++k)
    CHECK_MESSAGE(read_bytes(frame_file(strip, "drop", k, "ply")) == read_bytes(frame_file(dir / "full", "drop", k, "ply")),
                  "frame ", k);

  // --frames 2 renders frame 2 alone (from frame 1's cache) and only it.
  SequenceOptions one;
  one.out = part;
  one.frames = "2";
  const SequenceReport r2 = render_sequence((dir / "drop.json").string(), one);
  CHECK(r2.resumed_from == 2);  // its own cache exists: nothing to simulate
  CHECK(r2.simulated_steps == 0);
  CHECK(fs::exists(frame_file(part, "drop", 2, "exr")));
  CHECK(fs::exists(frame_file(part, "drop", 2, "png")));
  CHECK_FALSE(fs::exists(frame_file(part, "drop", 3, "exr")));
  CHECK_FALSE(fs::exists(frame_file(part, "drop", 1, "exr")));
  // --from-caches renders frame 3 from its cache, as the farm does.
  one.frames = "3";
  one.from_caches = true;
  const SequenceReport r3 = render_sequence((dir / "drop.json").string(), one);
  CHECK(r3.frames.at(0).rendered);
  CHECK(fs::exists(frame_file(part, "drop", 3, "png")));
}

TEST_CASE("fluid scene: bad input is refused at its key, and nothing is written") {
  const fs::path dir = scratch_dir("fluid_bad");
  struct Case {
    std::string name, fluid, shape_extra, message;
  };
  const std::vector<Case> cases = {
      {"outside", R"(, "obstacles": [])", "", "/sequence/fluid/regions/0: the region holds fluid outside the domain"},
      {"enclosed", R"(, "obstacles": [{"shape": {"type": "box", "center": [0.1, 0.1, 0.1], "half_extents": [0.15, 0.15, 0.15]}}])",
       "", "/sequence/fluid/obstacles/0: the obstacle encloses all the fluid of region 0"},
      {"cfl", R"(, "cfl": 1.5)", "", "/sequence/fluid/cfl: cfl 1.5 is above the solver's stability bound"},
      {"inflow_cfl", R"(, "inflows": [{"min": [0.3, 0.3, 0.3], "max": [0.4, 0.4, 0.4], "velocity": [0, -20, 0]}])", "",
       "/sequence/fluid/inflows/0/velocity: the inflow speed 20 times max_dt 0.01 moves 4 spacings a step, above the CFL bound"},
      {"density", R"(, "density": -1)", "", "/sequence/fluid/density: the density must be positive, got -1"},
      {"density0", R"(, "density": 0)", "", "/sequence/fluid/density: the density must be positive, got 0"},
      {"viscosity", R"(, "viscosity": -0.1)", "", "/sequence/fluid/viscosity: the kinematic viscosity must be >= 0"},
      {"unknown", R"(, "viscocity": 0.1)", "", "/sequence/fluid/viscocity: unknown key 'viscocity'"},
      {"type", R"(, "cfl": "fast")", "", "/sequence/fluid/cfl: "},
      {"source", "", R"(, "shape": {"type": "sphere", "radius": 1}, "spacing": 0.1)",
       "/shapes/0/shape: this level set is the surface of /sequence/fluid"},
  };
  for (const Case& c : cases) {
    const fs::path scene = dir / (c.name + ".json");
    std::string text = fluid_scene(c.fluid, c.shape_extra);
    if (c.name == "outside")  // the box region moved to stick out of the domain's -x face
      text.replace(text.find("\"center\": [0.1, 0.1, 0.1]"), 25, "\"center\": [0.05, 0.1, 0.1]");
    write_text(scene, text);
    const std::string e = error_of([&] { load_scene(scene.string()); });
    CHECK_MESSAGE(e.find(c.message) != std::string::npos, c.name, ": ", e);
    // render_sequence validates before writing: the output folder stays empty.
    SequenceOptions opt;
    opt.out = dir / ("out_" + c.name);
    CHECK_THROWS_AS(render_sequence(scene.string(), opt), Error);
    CHECK_FALSE(fs::exists(opt.out));
  }
  // Spacing zero and negative: the fluid object holds "spacing" once, so
  // these replace it.
  for (const char* s : {"0", "-0.05"}) {
    std::string text = fluid_scene("");
    text.replace(text.find("\"spacing\": 0.05"), 15, std::string("\"spacing\": ") + s);
    write_text(dir / "spacing.json", text);
    const std::string e = error_of([&] { load_scene((dir / "spacing.json").string()); });
    CHECK_MESSAGE(e.find("/sequence/fluid/spacing: the particle spacing must be positive, got " + std::string(s)) !=
                      std::string::npos,
                  e);
  }
  // An unknown face of the domain.
  {
    std::string text = fluid_scene("");
    text.replace(text.find("\"max\": [0.4, 0.4, 0.4]}"), 23, "\"max\": [0.4, 0.4, 0.4], \"open\": [\"+w\"]}");
    write_text(dir / "face.json", text);
    CHECK(error_of([&] { load_scene((dir / "face.json").string()); }).find("/sequence/fluid/domain/open/0: unknown face '+w'") !=
          std::string::npos);
  }
}

TEST_CASE("fluid scene: a bad point cache and a NaN during the run name the frame or the particle") {
  const fs::path dir = scratch_dir("fluid_bad_cache");
  // A cache that claims more particles than it has vertices.
  PointCloud<3> c;
  c.enable_velocity();
  for (int i = 0; i < 30; ++i) c.push_back(Vec3f(0.01f * float(i), 0, 0), 0.0f);
  PlyInfo info;
  info.comments["kernel_radius"] = "0.1";
  info.comments["pbls_particles"] = "31";
  write_ply<3>((dir / "c.ply").string(), c, info);
  CHECK(error_of([&] { read_point_cache((dir / "c.ply").string()); }).find("pbls_particles 31 is not in 1..30") !=
        std::string::npos);
  // A cache whose particle 3 has a negative density: named by particle.
  {
    PointCloud<3> d;
    d.enable_velocity();
    for (int i = 0; i < 6; ++i) d.push_back(Vec3f(0.01f * float(i), 0, 0), 0.0f);
    PlyInfo di;
    di.comments["kernel_radius"] = "0.1";
    di.comments["pbls_particles"] = "5";
    di.extra["density"] = {1000, 1000, 1000, -2, 1000, 0};
    write_ply<3>((dir / "d.ply").string(), d, di);
    const std::string e = error_of([&] { read_point_cache((dir / "d.ply").string()); });
    CHECK_MESSAGE(e.find("the density of particle 3 (vertex 3) is -2, not positive and finite") != std::string::npos, e);
    // The extra property must have one value a point: nothing is written.
    di.extra["density"].pop_back();
    CHECK(error_of([&] { write_ply<3>((dir / "e.ply").string(), d, di); }).find("has 5 values for 6 points") !=
          std::string::npos);
    CHECK_FALSE(fs::exists(dir / "e.ply"));
  }
  // A NaN particle: the check the sequence runs after every step names it.
  FluidParticles<3> p = make_fluid_particles<3>({Vec3d(0, 0, 0), Vec3d(0.1, 0, 0)}, 1000.0, 0.1);
  p.velocity[1][1] = std::nan("");
  CHECK(error_of([&] { validate(p, "fluid"); }).find("particle 1") != std::string::npos);
}

TEST_CASE("fluid scene: a NaN during the run names the file, /sequence/fluid, the frame and the particle, and nothing "
          "of that frame is left") {
  // No scene input makes the solver go NaN (docs/fluids.md sec. 7), so the
  // test seam SequenceOptions::fluid_state_hook (sequence.h) hands the
  // run's own check a state with one NaN velocity at the end of frame 2,
  // the place a blown-up step would show. Frames 0 and 1 are complete:
  // their caches and images stay (a later run resumes from frame 1's cache).
  const fs::path dir = scratch_dir("fluid_nan");
  write_text(dir / "tank.json", fluid_scene(R"(, "max_dt": 0.005)"));
  for (const bool simulate_only : {false, true}) {
    SequenceOptions opt;
    opt.out = dir / (simulate_only ? "sim" : "render");
    opt.simulate_only = simulate_only;
    opt.claim = false;
    std::vector<int> hooked;  // the frames the seam was called at
    opt.fluid_state_hook = [&](int frame, FluidParticles<3>& state) {
      hooked.push_back(frame);
      if (frame == 2 && state.size() > 0) state.velocity[1][state.size() / 2] = std::nan("");
    };
    const std::string e = error_of([&] { render_sequence((dir / "tank.json").string(), opt); });
    opt.fluid_state_hook = nullptr;
    INFO(e);
    CHECK(hooked == std::vector<int>{1, 2});
    // file:line:col of the fluid's key, its JSON path, the frame and its
    // time, the particle (64 particles: the seam poisons particle 32).
    CHECK(e.find("tank.json:6:") != std::string::npos);
    CHECK(e.find("/sequence/fluid: frame 2 (t = 0.1 s): fluid: velocity of particle 32 is not finite") !=
          std::string::npos);
    for (int k = 0; k < 2; ++k) {
      CHECK(fs::exists(frame_file(opt.out, "tank", k, "ply")));
      CHECK(fs::exists(frame_file(opt.out, "tank", k, "png")) == !simulate_only);
      CHECK(fs::exists(frame_file(opt.out, "tank", k, "exr")) == !simulate_only);
    }
    // Nothing of frame 2 or later: no cache, no image, no temporary.
    for (const auto& f : fs::directory_iterator(opt.out)) {
      const std::string name = f.path().filename().string();
      CHECK_MESSAGE((name.rfind("tank.0000.", 0) == 0 || name.rfind("tank.0001.", 0) == 0 || name == ".pbls-farm"),
                    name);
    }
    // Without the seam the run resumes from frame 1's cache and completes.
    const SequenceReport r = render_sequence((dir / "tank.json").string(), opt);
    CHECK(r.resumed_from == 1);
    CHECK(fs::exists(frame_file(opt.out, "tank", 3, "ply")));
  }
}

// Particles of a fluid cache (its first `particles` points in file
// order) where the cached level set is positive: outside their own surface.
static size_t particles_outside(const PointCache& c) {
  const PointCloud<3> in = input_order_points(c.level_set);
  size_t n = 0;
  for (long long i = 0; i < c.particles; ++i) n += c.level_set.value(in.position(size_t(i))) > 0.0f;
  return n;
}

// The volume enclosed by the fluid's level set (phi < 0 of each frame's
// cache, measured by measure_volume at cells of h / 2, what no point
// reaches outside: its own error on a sphere of 5 h is under 2e-5, `pbls
// bench fluid-volume`), through the real plumbing: a drop of radius 5 h
// falling 1.5 h onto a pool 5 h deep (1,661 particles, h = 1 cm), merging
// with it. docs/fluids.md sec. 7.
//  - Every frame within 1% of N h^3 and of frame 0 (the issue's bound):
//    the builder's volume correction offsets the surface to N h^3 within
//    1e-4 (fluid_surface.h). Measured within 4e-5. Before the offset the
//    neck and crown (frames 3 to 5) hold up to +5% (the ring of air under
//    the drop, thinner than the indicator's support, filled in; `pbls bench
//    fluid-volume` reports it as uncorrected_volume_ratio).
//  - Every particle inside its own surface (phi < 0 at it) up to 1% of
//    them (measured at most 6, with the offset; without the balls 62 at
//    frame 5).
//  - The particles' own volume h^3 sum rho0 / rho (the fluid's
//    compression) within 0.5% of frame 0 throughout (measured 0.14%).
//  - Two bodies at frame 0, one at the end: the merge is seen.
TEST_CASE("fluid scene: the level set's volume through a drop merging into a pool") {
  const fs::path dir = scratch_dir("fluid_volume");
  write_text(dir / "merge.json", R"({
    "film": {"resolution": [6, 4]}, "integrator": {"type": "normals", "spp": 1},
    "camera": {"type": "pinhole", "eye": [0.2, 0.3, 1.5], "target": [0.08, 0.05, 0.08]},
    "materials": {"water": {"type": "dielectric", "ior": 1.33}},
    "shapes": [{"type": "level_set", "name": "water", "material": "water"}],
    "sequence": {"frames": 6, "fps": 40, "fluid": {
      "level_set": "water",
      "domain": {"min": [0, 0, 0], "max": [0.16, 0.17, 0.16], "open": ["+y"]},
      "regions": [{"shape": {"type": "box", "center": [0.08, 0.025, 0.08], "half_extents": [0.08, 0.025, 0.08]}},
                  {"shape": {"type": "sphere", "center": [0.08, 0.115, 0.08], "radius": 0.05}}],
      "spacing": 0.01, "cfl": 0.5, "max_dt": 0.004}}})");
  SequenceOptions opt;
  opt.out = dir / "out";
  opt.simulate_only = true;
  opt.claim = false;
  render_sequence((dir / "merge.json").string(), opt);
  const double h = 0.01, h3 = h * h * h;
  double v0 = 0.0, p0 = 0.0;
  size_t first_bodies = 0, last_bodies = 0;
  for (int k = 0; k < 6; ++k) {
    const PointCache c = read_point_cache(frame_file(opt.out, "merge", k, "ply").string());
    REQUIRE(c.particles == 1661);
    VolumeParams vp;
    vp.coarse = false;
    vp.unsupported_outside = true;  // the particles sample all of the water (volume.h)
    const double v = measure_volume(c.level_set, vp).volume;
    double p = 0.0;
    for (const double d : c.density) p += h3 * 1000.0 / d;
    if (k == 0) v0 = v, p0 = p;
    CHECK(std::abs(v / (double(c.particles) * h3) - 1.0) < 0.01);
    size_t bodies = 0;
    for (const size_t b : count_components(c.level_set).bodies) bodies += b > 8;  // not specks
    if (k == 0) first_bodies = bodies;
    last_bodies = bodies;
    const size_t outside = particles_outside(c);
    std::printf("merge frame %d: V/V0 %.5f, particle volume / P0 %.5f, bodies %zu, particles outside %zu\n", k,
                v / v0, p / p0, bodies, outside);
    CHECK(std::abs(v / v0 - 1.0) < 0.01);
    CHECK(double(outside) <= 0.01 * double(c.particles));
    CHECK(std::abs(p / p0 - 1.0) < 0.005);
  }
  CHECK(first_bodies == 2);
  CHECK(last_bodies == 1);
}

// A split: a drop of radius 5 h falls onto a horizontal capsule (radius 4
// h) spanning the tank and runs off both sides as two sheets, which break
// into separate bodies (552 particles, h = 1 cm). Asserted: one body at the
// start, at least two later (count_components; 10 at frame 8, 2 at frame
// 9), no particle lost, at most 2% of the particles outside their own
// surface (measured at most 8, 1.4%; the indicator alone: 8%, 18% and 56%
// at frames 4, 6 and 8), and every frame's volume within 1% of frame 0
// (the issue's bound, met through the builder's offset; before it +9.3%
// and +6.6% at frames 6 and 7: sheets one or two particles thick, which a
// kernel radius of 2 h rounds up). Frame 8 is the case that made the
// builder keep the indicator's signs through its marches
// (fluid_surface.cpp, redistance_keeping_signs): with the march's own
// signs the film left on the capsule made the air above it and the
// capsule's inside water, twice the fluid's volume. docs/fluids.md sec. 7.
TEST_CASE("fluid scene: a drop split by a capsule is seen as separate bodies") {
  const fs::path dir = scratch_dir("fluid_split");
  write_text(dir / "wedge.json", R"({
    "film": {"resolution": [6, 4]}, "integrator": {"type": "normals", "spp": 1},
    "camera": {"type": "pinhole", "eye": [0.2, 0.3, 1.5], "target": [0.15, 0.1, 0.06]},
    "materials": {"water": {"type": "dielectric", "ior": 1.33}},
    "shapes": [{"type": "level_set", "name": "water", "material": "water"}],
    "sequence": {"frames": 10, "fps": 40, "fluid": {
      "level_set": "water",
      "domain": {"min": [0, 0, 0], "max": [0.3, 0.22, 0.12], "open": ["+y"]},
      "regions": [{"shape": {"type": "sphere", "center": [0.15, 0.15, 0.06], "radius": 0.05}}],
      "obstacles": [{"shape": {"type": "capsule", "a": [0.15, 0.05, -0.05], "b": [0.15, 0.05, 0.17], "radius": 0.04}}],
      "spacing": 0.01, "cfl": 0.5, "max_dt": 0.004}}})");
  SequenceOptions opt;
  opt.out = dir / "out";
  opt.simulate_only = true;
  opt.claim = false;
  render_sequence((dir / "wedge.json").string(), opt);
  size_t most = 0, first = 0;
  double v0 = 0.0;
  for (int k = 0; k < 10; ++k) {
    const PointCache c = read_point_cache(frame_file(opt.out, "wedge", k, "ply").string());
    CHECK(c.particles == 552);
    VolumeParams vp;
    vp.coarse = false;
    vp.unsupported_outside = true;  // the particles sample all of the water (volume.h)
    size_t bodies = 0;
    for (const size_t b : count_components(c.level_set).bodies) bodies += b > 8;  // not specks
    if (k == 0) first = bodies;
    most = std::max(most, bodies);
    const double v = measure_volume(c.level_set, vp).volume;
    if (k == 0) v0 = v;
    const size_t outside = particles_outside(c);
    std::printf("split frame %d: volume %.4g m^3 (V/V0 %.4f), bodies %zu, particles outside %zu\n", k, v, v / v0,
                bodies, outside);
    CHECK(double(outside) <= 0.02 * double(c.particles));
    CHECK(std::abs(v / v0 - 1.0) < 0.01);
  }
  CHECK(first == 1);
  CHECK(most >= 2);
}
