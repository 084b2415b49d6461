// pbls bench frame: whole path-traced frames, not only primary rays.
//
// A diffuse sphere of radius 0.5 resting on a diffuse floor (albedo 0.5
// both) under a uniform white environment of radiance 1, 320x240, 256 spp,
// at most 8 bounces with no Russian roulette before the 8th, rendered by
//   - `pbls render` with the sphere as a triangle mesh (a UV sphere written
//     to an OBJ with its exact vertex normals),
//   - `pbls render` with the sphere as a level set sampled from the exact
//     sphere at spacing 0.01,
//   - Cycles (Blender, when `blender` is on PATH or given by --blender) on
//     the very same OBJ, floor and camera, built by
//     renderer/bench/cycles_frame.py.
// Each pbls render is a child process (`pbls render SCENE --threads N
// --no-cache --quiet`), so its wall time is what a user waits for, scene
// loading and level-set build included; Cycles reports its own render
// time (the render call, Blender's start-up and scene building excluded)
// and the wall time of the whole `blender` process is reported beside it.
// The JSON gives the three times, their ratios, and each image's mean
// linear colour, which must agree for the comparison to be of the same
// work.
#include "render/cli/args.h"
#include "pbls/base/error.h"
#include "pbls/base/timing.h"
#include "render/bench/benchmarks.h"
#include "render/imaging/image.h"
#include "bench_process.h"

#include <nlohmann/json.hpp>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#ifndef PBLS_CYCLES_SCRIPT
#define PBLS_CYCLES_SCRIPT ""
#endif

namespace pbls::app {

namespace {

namespace fs = std::filesystem;

constexpr double kPi = 3.14159265358979323846;

std::string tail_of(const fs::path& log) {
  std::ifstream in(log);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string s = ss.str();
  return s.size() > 2000 ? s.substr(s.size() - 2000) : s;
}

// UV sphere about the origin: nu segments around y, nv from pole to pole,
// with the exact normals at the vertices; 2 nu (nv - 1) triangles.
void write_sphere_obj(const fs::path& path, const double center[3], double radius, int nu, int nv, size_t* triangles) {
  std::ofstream out(path);
  if (!out) throw Error("bench frame: cannot write " + path.string());
  out.precision(9);
  std::vector<std::array<double, 3>> n;
  n.push_back({0.0, 1.0, 0.0});
  for (int j = 1; j < nv; ++j) {
    const double th = kPi * double(j) / double(nv);
    for (int i = 0; i < nu; ++i) {
      const double ph = 2.0 * kPi * double(i) / double(nu);
      n.push_back({std::sin(th) * std::cos(ph), std::cos(th), -std::sin(th) * std::sin(ph)});
    }
  }
  n.push_back({0.0, -1.0, 0.0});
  for (const auto& v : n)
    out << "v " << center[0] + radius * v[0] << " " << center[1] + radius * v[1] << " " << center[2] + radius * v[2]
        << "\n";
  for (const auto& v : n) out << "vn " << v[0] << " " << v[1] << " " << v[2] << "\n";
  // 1-based; ring j (1..nv-1) vertex i at 2 + (j - 1) nu + i.
  auto idx = [&](int j, int i) { return 2 + (j - 1) * nu + (i % nu); };
  const int bottom = 2 + (nv - 1) * nu;
  size_t count = 0;
  auto tri = [&](int a, int b, int c) {
    out << "f " << a << "//" << a << " " << b << "//" << b << " " << c << "//" << c << "\n";
    ++count;
  };
  // Counter-clockwise seen from outside.
  for (int i = 0; i < nu; ++i) tri(1, idx(1, i), idx(1, i + 1));
  for (int j = 1; j + 1 < nv; ++j)
    for (int i = 0; i < nu; ++i) {
      tri(idx(j, i), idx(j + 1, i), idx(j + 1, i + 1));
      tri(idx(j, i), idx(j + 1, i + 1), idx(j, i + 1));
    }
  for (int i = 0; i < nu; ++i) tri(idx(nv - 1, i), bottom, idx(nv - 1, i + 1));
  if (!out) throw Error("bench frame: cannot write " + path.string());
  *triangles = count;
}

std::array<double, 3> mean_color(const fs::path& exr) {
  const render::RenderLayers l = render::read_layers(exr.string());
  const render::Image& im = l.color;
  std::array<double, 3> m{0.0, 0.0, 0.0};
  const size_t px = size_t(im.width()) * size_t(im.height());
  for (size_t i = 0; i < px; ++i)
    for (int c = 0; c < 3; ++c) m[size_t(c)] += double(im.data()[i * size_t(im.channels()) + size_t(c)]);
  for (double& v : m) v /= double(px ? px : 1);
  return m;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : (v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]));
}

}  // namespace

int bench_frame(int argc, char** argv) {
  Args args("pbls bench frame",
            "Whole path-traced frames of a diffuse sphere on a floor under a white sky: pbls with a triangle "
            "sphere, pbls with a level-set sphere, and Cycles on the same mesh when Blender is installed. "
            "Prints the wall times and their ratios.");
  args.add_option("--resolution", "WxH", "image size").resolution(16384).default_value("320x240");
  args.add_option("--spp", "N", "samples per pixel").integer(1, 1 << 20).default_value(256);
  args.add_option("--max-depth", "N", "bounces; Russian roulette only from the last").integer(1, 64).default_value(8);
  args.add_option("--spacing", "H", "the level set's point spacing").number(1e-3, 0.1).default_value(0.01);
  args.add_option("--segments", "N", "UV sphere: segments around (half as many pole to pole)")
      .integer(8, 4096)
      .default_value(256);
  args.add_option("--threads", "N", "threads of every renderer").integer(1, 1024).default_value(2);
  args.add_option("--reps", "N", "repetitions, interleaved; medians are reported").integer(1, 20).default_value(1);
  args.add_option("--blender", "PATH", "the Blender executable").default_value("blender");
  args.add_option("--cycles-script", "FILE", "the scene-building script").default_text(
      "renderer/bench/cycles_frame.py of the source tree");
  args.add_option("--dir", "DIR", "working folder (kept)").default_text("a temporary folder, removed");
  args.add_flag("--no-cycles", "skip Cycles even when Blender is installed");
  args.add_option("--compare-block-after", "N",
                  "also render the level-set scene with PBLS_BLOCK_AFTER=N in its environment, interleaved "
                  "(level_set_geometry.h: incoherent rays take N samples in a brick from the core before its "
                  "block; 0 is the marcher before that switch)")
      .integer(0, 1 << 20)
      .default_text("not compared");
  args.add_flag("--json", "print the whole result as JSON (else a summary)");
  args.parse(argc, argv);
  const Resolution res = args.resolution("resolution");
  const int spp = int(args.integer("spp")), depth = int(args.integer("max-depth"));
  const int threads = int(args.integer("threads")), reps = int(args.integer("reps"));
  const int segments = int(args.integer("segments"));
  const double spacing = args.number("spacing");

  const bool keep = args.get("dir").has_value();
  fs::path dir = keep ? fs::path(*args.get("dir"))
                      : fs::temp_directory_path() / ("pbls-bench-frame-" + std::to_string(getpid()));
  fs::create_directories(dir);

  // The scene, y up: the sphere rests on the floor y = 0.
  const double center[3] = {0.0, 0.5, 0.0}, radius = 0.5, albedo = 0.5, floor_half = 8.0, fov = 40.0;
  const double eye[3] = {0.0, 1.3, 2.8}, target[3] = {0.0, 0.4, 0.0};
  size_t triangles = 0;
  write_sphere_obj(dir / "sphere.obj", center, radius, segments, segments / 2, &triangles);
  auto scene_json = [&](bool level_set) {
    nlohmann::json sphere;
    if (level_set) {
      sphere = {{"type", "level_set"},
                {"material", "white"},
                {"spacing", spacing},
                {"shape", {{"type", "sphere"}, {"radius", radius}, {"center", {center[0], center[1], center[2]}}}}};
    } else {
      sphere = {{"type", "mesh"}, {"material", "white"}, {"file", "sphere.obj"}};
    }
    return nlohmann::json{
        {"version", 1},
        {"camera",
         {{"type", "pinhole"}, {"eye", {eye[0], eye[1], eye[2]}}, {"target", {target[0], target[1], target[2]}}, {"fov", fov}}},
        {"film", {{"resolution", {res.width, res.height}}, {"view", "Standard"}}},
        {"integrator", {{"type", "path"}, {"spp", spp}, {"max_depth", depth}, {"rr_depth", depth}, {"seed", 1}}},
        {"materials", {{"white", {{"type", "diffuse"}, {"albedo", {albedo, albedo, albedo}}}}}},
        {"lights", {{{"type", "environment"}, {"radiance", {1.0, 1.0, 1.0}}}}},
        {"shapes",
         {{{"type", "quad"},
           {"corner", {-floor_half, 0.0, -floor_half}},
           {"edge_u", {0.0, 0.0, 2.0 * floor_half}},
           {"edge_v", {2.0 * floor_half, 0.0, 0.0}},
           {"material", "white"}},
          sphere}}};
  };
  for (const bool ls : {false, true}) {
    std::ofstream out(dir / (ls ? "level_set.json" : "triangles.json"));
    out << scene_json(ls).dump(2) << "\n";
    if (!out) throw Error("bench frame: cannot write the scene files in " + dir.string());
  }

  char self[4096];
  const ssize_t sn = readlink("/proc/self/exe", self, sizeof self - 1);
  if (sn <= 0) throw Error("bench frame: cannot find the pbls executable (/proc/self/exe)");
  self[sn] = 0;

  std::string blender = args.flag("no-cycles") ? "" : find_on_path(args.value("blender"));
  std::string script = args.get("cycles-script").value_or(PBLS_CYCLES_SCRIPT);
  std::string cycles_skip;
  if (args.flag("no-cycles")) cycles_skip = "--no-cycles";
  else if (blender.empty()) cycles_skip = "Blender not found (" + args.value("blender") + ")";
  else if (script.empty() || !fs::exists(script)) cycles_skip = "the Cycles script is missing: " + script;

  const auto cmp_after = args.get_int("compare-block-after");
  if (cmp_after) fs::create_directories(dir / "compare");
  std::vector<double> t_tri, t_ls, t_cmp, t_cyc, t_cyc_wall;
  // The render loop's own seconds of each run (its --stats), build and start-up excluded.
  std::vector<double> r_tri, r_ls, r_cmp;
  auto render_seconds = [](const fs::path& stats) {
    std::ifstream in(stats);
    return nlohmann::json::parse(in).value("seconds", 0.0);
  };
  nlohmann::json cycles_info;
  for (int r = 0; r < reps; ++r) {
    for (const bool ls : {false, true}) {
      const std::string name = ls ? "level_set" : "triangles";
      const fs::path log = dir / (name + ".log");
      const auto t0 = Clock::now();
      const int rc = run_logged({self, "render", (dir / (name + ".json")).string(), "--out", dir.string(), "--threads",
                          std::to_string(threads), "--no-cache", "--quiet", "--stats",
                          (dir / (name + ".stats.json")).string()},
                                log, "bench frame");
      const double s = seconds_since(t0);
      if (rc != 0) throw Error("bench frame: pbls render of " + name + " failed (exit " + std::to_string(rc) + "):\n" + tail_of(log));
      (ls ? t_ls : t_tri).push_back(s);
      (ls ? r_ls : r_tri).push_back(render_seconds(dir / (name + ".stats.json")));
    }
    if (cmp_after) {
      // The same level-set scene, the child's level sets reading
      // PBLS_BLOCK_AFTER (LevelSetGeometryParams::block_after).
      const fs::path log = dir / "compare" / "level_set.log";
      ::setenv("PBLS_BLOCK_AFTER", std::to_string(*cmp_after).c_str(), 1);
      const auto t0 = Clock::now();
      const int rc = run_logged({self, "render", (dir / "level_set.json").string(), "--out", (dir / "compare").string(),
                          "--threads", std::to_string(threads), "--no-cache", "--quiet", "--stats",
                          (dir / "compare" / "level_set.stats.json").string()},
                                log, "bench frame");
      const double s = seconds_since(t0);
      ::unsetenv("PBLS_BLOCK_AFTER");
      if (rc != 0) throw Error("bench frame: pbls render of the compared level set failed (exit " + std::to_string(rc) + "):\n" + tail_of(log));
      t_cmp.push_back(s);
      r_cmp.push_back(render_seconds(dir / "compare" / "level_set.stats.json"));
    }
    if (cycles_skip.empty()) {
      const fs::path log = dir / "cycles.log";
      const auto t0 = Clock::now();
      auto v3 = [](const double* v) { return std::vector<std::string>{std::to_string(v[0]), std::to_string(v[1]), std::to_string(v[2])}; };
      std::vector<std::string> cmd = {blender, "-b", "--factory-startup", "-noaudio", "-t", std::to_string(threads),
                                      "--python", script, "--",
                                      "--obj", (dir / "sphere.obj").string(), "--out", (dir / "cycles.exr").string(),
                                      "--result", (dir / "cycles.json").string(), "--width", std::to_string(res.width),
                                      "--height", std::to_string(res.height), "--spp", std::to_string(spp),
                                      "--max-depth", std::to_string(depth), "--threads", std::to_string(threads),
                                      "--fov", std::to_string(fov), "--floor-half", std::to_string(floor_half),
                                      "--albedo", std::to_string(albedo), "--eye"};
      for (const auto& s : v3(eye)) cmd.push_back(s);
      cmd.push_back("--target");
      for (const auto& s : v3(target)) cmd.push_back(s);
      fs::remove(dir / "cycles.json");
      const int rc = run_logged(cmd, log, "bench frame");
      const double wall = seconds_since(t0);
      if (rc != 0 || !fs::exists(dir / "cycles.json"))
        throw Error("bench frame: Blender failed (exit " + std::to_string(rc) + "):\n" + tail_of(log));
      std::ifstream in(dir / "cycles.json");
      cycles_info = nlohmann::json::parse(in);
      t_cyc.push_back(cycles_info.at("render_seconds").get<double>());
      t_cyc_wall.push_back(wall);
    }
  }

  auto stats_of = [&](const char* name) {
    std::ifstream in(dir / (std::string(name) + ".stats.json"));
    return nlohmann::json::parse(in);
  };
  const nlohmann::json st_tri = stats_of("triangles"), st_ls = stats_of("level_set");
  auto mean_json = [&](const fs::path& p) {
    const auto m = mean_color(p);
    return nlohmann::json{m[0], m[1], m[2]};
  };
  const double tri = median(t_tri), lsm = median(t_ls);
  nlohmann::json j = {
      {"benchmark", "frame"},
      {"scene",
       "diffuse sphere r = 0.5 (albedo 0.5) on a diffuse floor (albedo 0.5), uniform white environment, "
       "pinhole camera"},
      {"resolution", {res.width, res.height}},
      {"spp", spp},
      {"max_depth", depth},
      {"russian_roulette_from", depth},
      {"threads", threads},
      {"reps", reps},
      {"triangles",
       {{"wall_seconds", tri},
        {"sphere_triangles", triangles},
        {"render_seconds", median(r_tri)},
        {"rays_per_second", st_tri.value("rays", 0.0) / median(r_tri)},
        {"mean_color", mean_json(dir / "triangles.exr")}}},
      {"level_set",
       {{"wall_seconds", lsm},
        {"spacing", spacing},
        {"points", st_ls.value("level_set_points", size_t(0))},
        {"bytes_per_point", st_ls.value("level_set_bytes_per_point", 0.0)},
        {"build_seconds", st_ls.value("build_seconds", 0.0)},
        {"render_seconds", median(r_ls)},
        {"rays_per_second", st_ls.value("rays", 0.0) / median(r_ls)},
        {"block_builds", st_ls.value("level_set_block_builds", uint64_t(0))},
        {"core_samples", st_ls.value("level_set_core_samples", uint64_t(0))},
        {"mean_color", mean_json(dir / "level_set.exr")}}},
      {"level_set_over_triangles", lsm / tri},
      {"timing", "pbls: wall time of the `pbls render` process (wall_seconds) and its render loop (render_seconds, "
                 "build and start-up excluded); Cycles: its render call (render_seconds) and the blender process "
                 "(wall_seconds); medians over the repetitions"},
  };
  if (cmp_after) {
    std::ifstream in(dir / "compare" / "level_set.stats.json");
    const nlohmann::json st = nlohmann::json::parse(in);
    const double c = median(t_cmp);
    j["level_set_block_after_" + std::to_string(*cmp_after)] = {
        {"wall_seconds", c},
        {"render_seconds", median(r_cmp)},
        {"rays_per_second", st.value("rays", 0.0) / median(r_cmp)},
        {"block_builds", st.value("level_set_block_builds", uint64_t(0))},
        {"core_samples", st.value("level_set_core_samples", uint64_t(0))},
        {"mean_color", mean_json(dir / "compare" / "level_set.exr")}};
    j["level_set_over_block_after_" + std::to_string(*cmp_after)] = lsm / c;
    j["level_set_render_over_block_after_" + std::to_string(*cmp_after)] = median(r_ls) / median(r_cmp);
  }
  if (cycles_skip.empty()) {
    const double cyc = median(t_cyc);
    j["cycles"] = {{"render_seconds", cyc},
                   {"wall_seconds", median(t_cyc_wall)},
                   {"blender", cycles_info.value("blender_version", "")},
                   {"sphere_triangles", cycles_info.value("triangles", 0)},
                   {"mean_color", mean_json(dir / "cycles.exr")}};
    j["triangles_over_cycles"] = tri / cyc;
    j["level_set_over_cycles"] = lsm / cyc;
  } else {
    j["cycles"] = {{"skipped", cycles_skip}};
  }
  if (!keep) fs::remove_all(dir);
  if (args.flag("json")) {
    std::cout << j.dump(2) << "\n";
  } else {
    std::printf("triangles %.2f s, level set %.2f s (%.2fx)", tri, lsm, lsm / tri);
    if (cycles_skip.empty())
      std::printf(", Cycles %.2f s: triangles %.2fx, level set %.2fx Cycles\n", median(t_cyc), tri / median(t_cyc),
                  lsm / median(t_cyc));
    else
      std::printf(", Cycles skipped: %s\n", cycles_skip.c_str());
  }
  return 0;
}

}  // namespace pbls::app
