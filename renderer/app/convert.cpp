// pbls convert MESH -o OUT.ply: a triangle mesh to a point-based level set
// cache (thesis ch. 5; pbls/mesh_convert.h), with a summary of what was done.
#include "render/cli/args.h"
#include "pbls/base/timing.h"
#include "commands.h"

#include "pbls/mesh/accuracy.h"
#include "pbls/mesh/convert.h"

#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdio>
#include <iostream>

namespace pbls::app {

namespace {

constexpr const char* kUsage =
    "usage: pbls convert MESH -o OUT.ply [--spacing H | --points N] [--band W | --volume]\n"
    "                    [--radius-factor F] [--levels L] [--sharp-angle DEG] [--sign winding|pseudonormal]\n"
    "                    [--seed S] [--check] [--json]\n"
    "  MESH               any format assimp reads (OBJ, PLY, OFF, STL, ...)\n"
    "  --spacing H        coarse sample spacing (world units)\n"
    "  --points N         choose the spacing for about N points instead (default: box diagonal / 100)\n"
    "  --band W           band half-width in spacings (default 4)\n"
    "  --volume           fill the whole box instead of a band\n"
    "  --radius-factor F  kernel radius / local spacing (default 2)\n"
    "  --levels L         adaptive refinement levels: finest spacing H / 2^L (default 1; 0: uniform)\n"
    "  --sharp-angle DEG  dihedral angle of a feature edge (default 30)\n"
    "  --sign METHOD      winding (default; any mesh) or pseudonormal (closed meshes only)\n"
    "  --check            build the level set and measure its zero set against the mesh\n"
    "  --json             print the summary as JSON\n";


nlohmann::json report_json(const MeshReport& r) {
  return {{"source", r.source},
          {"input_vertices", r.input_vertices},
          {"input_faces", r.input_faces},
          {"triangles", r.triangles},
          {"polygons_split", r.polygons_split},
          {"non_triangles_dropped", r.non_triangles_dropped},
          {"vertices_merged", r.vertices_merged},
          {"unreferenced_vertices", r.unreferenced_vertices},
          {"degenerate_faces", r.degenerate_faces},
          {"duplicate_faces", r.duplicate_faces},
          {"patches", r.patches},
          {"faces_reoriented", r.faces_reoriented},
          {"patches_inverted", r.patches_inverted},
          {"cavities", r.cavities},
          {"non_orientable_patches", r.non_orientable_patches},
          {"boundary_edges", r.boundary_edges},
          {"non_manifold_edges", r.non_manifold_edges},
          {"closed", r.closed()},
          {"notes", r.notes()}};
}

}  // namespace

int convert(int argc, char** argv) {
  // "-o" is the one short option; the parser knows long ones only.
  std::vector<std::string> words(argv, argv + argc);
  for (auto& w : words)
    if (w == "-o") w = "--output";
  std::vector<char*> ptrs;
  for (auto& w : words) ptrs.push_back(w.data());
  Args args("pbls convert", int(ptrs.size()), ptrs.data(),
            {"output", "spacing", "points", "band", "radius-factor", "levels", "sharp-angle", "sign", "seed"},
            {"volume", "check", "json", "help"});
  if (args.flag("help")) {
    std::fputs(kUsage, stdout);
    return 0;
  }
  if (args.positional().size() != 1) throw Error(std::string("pbls convert: expected one mesh file\n") + kUsage);
  const std::string input = args.positional()[0];
  const auto output = args.get("output");
  if (!output) throw Error(std::string("pbls convert: missing -o OUT.ply\n") + kUsage);
  if (args.get("spacing") && args.get("points")) throw Error("pbls convert: give --spacing or --points, not both");
  if (args.get("band") && args.flag("volume")) throw Error("pbls convert: give --band or --volume, not both");

  MeshConvertParams params;
  params.spacing = args.get_double("spacing", 1e-9, 1e9).value_or(0.0);
  params.points = size_t(args.get_int("points", 1000, 2000000000).value_or(0));
  params.sampling.band = args.get_double("band", 0.5, 1e4).value_or(4.0);
  params.sampling.volume = args.flag("volume");
  params.radius_factor = args.get_double("radius-factor", 1.0, 8.0).value_or(2.0);
  params.sizing.levels = int(args.get_int("levels", 0, 6).value_or(1));
  params.sizing.sharp_angle_deg = args.get_double("sharp-angle", 1.0, 179.0).value_or(30.0);
  params.sampling.seed = uint64_t(args.get_int("seed", 0, (1ll << 62)).value_or(1));
  const std::string sign = args.get_or("sign", "winding");
  if (sign == "winding") params.sign = SignMethod::Winding;
  else if (sign == "pseudonormal") params.sign = SignMethod::PseudoNormal;
  else throw Error("pbls convert: --sign must be winding or pseudonormal, got '" + sign + "'");

  TriangleMesh mesh;
  MeshConversion conv = convert_mesh_file(input, params, &mesh);
  if (params.sign == SignMethod::PseudoNormal && !conv.report.closed())
    throw Error(input + ": --sign pseudonormal needs a closed manifold mesh; this one has " +
                std::to_string(conv.report.boundary_edges) + " boundary and " +
                std::to_string(conv.report.non_manifold_edges) + " non-manifold edges (use --sign winding)");
  PlyInfo info = conv.ply_info();
  info.comments["mesh_key"] = mesh_conversion_key(input, params);
  info.comments["sign"] = to_string(params.sign);
  auto t0 = Clock::now();
  write_ply(*output, conv.cloud, info);
  const double t_write = seconds_since(t0);

  ZeroSetReport acc;
  const bool check = args.flag("check");
  if (check) {
    t0 = Clock::now();
    const LevelSet<3> ls(conv.cloud, conv.level_set_params);
    conv.times.level_set = seconds_since(t0);
    const MeshDistance md(mesh, params.winding);
    acc = measure_zero_set(ls, md, conv.stats.spacing);
  }

  const ConversionStats& st = conv.stats;
  const ConversionTimes& tm = conv.times;
  if (args.flag("json")) {
    nlohmann::json j = {
        {"input", input},
        {"output", *output},
        {"mesh", report_json(conv.report)},
        {"spacing", st.spacing},
        {"finest_spacing", st.finest_spacing},
        {"kernel_radius", st.kernel_radius},
        {"band", params.sampling.volume ? nlohmann::json("volume") : nlohmann::json(params.sampling.band)},
        {"points", st.points},
        {"points_by_kind",
         {{"vertex", st.count(SampleKind::Vertex)},
          {"edge", st.count(SampleKind::Edge)},
          {"face", st.count(SampleKind::FaceInterior)},
          {"offset", st.count(SampleKind::Offset)},
          {"band", st.count(SampleKind::Band)}}},
        {"points_by_level", std::vector<size_t>(st.by_level, st.by_level + params.sizing.levels + 1)},
        {"inside_points", st.inside},
        {"feature_edges", st.sizing.feature_edges},
        {"curved_vertices", st.sizing.curved_vertices},
        {"budget_iterations", st.budget_iterations},
        {"encloses_volume", st.inside > 0},
        {"sign", to_string(params.sign)},
        {"seconds",
         {{"load", tm.load},
          {"validate", tm.validate},
          {"bvh", tm.bvh},
          {"sizing", tm.sizing},
          {"surface", tm.surface},
          {"band", tm.band},
          {"distance_sign", tm.distance},
          {"level_set", tm.level_set},
          {"write", t_write},
          {"total", tm.total() + t_write}}},
    };
    if (check)
      j["accuracy"] = {{"zero_set_to_mesh_max", acc.max},   {"zero_set_to_mesh_mean", acc.mean},
                       {"zero_set_to_mesh_p99", acc.p99},   {"seeds", acc.seeds},
                       {"converged", acc.converged},        {"at_holes", acc.at_holes},
                       {"mesh_to_zero_set_max", acc.mesh_max}, {"mesh_to_zero_set_mean", acc.mesh_mean},
                       {"mesh_at_holes", acc.mesh_at_holes}, {"unsupported", acc.unsupported}, {"units", "spacing"}};
    std::cout << j.dump(2) << "\n";
    return 0;
  }
  const MeshReport& r = conv.report;
  std::printf("pbls convert: %s -> %s\n", input.c_str(), output->c_str());
  std::printf("  mesh       %zu vertices, %zu triangles, %s\n", mesh.num_vertices(), r.triangles,
              r.closed() ? "closed" : "open or non-manifold");
  const auto notes = r.notes();
  if (notes.empty()) std::printf("  repairs    none needed\n");
  for (const auto& n : notes) std::printf("  repair     %s\n", n.c_str());
  std::printf("  spacing    %.6g (finest %.6g), kernel radius %.6g, ", st.spacing, st.finest_spacing, st.kernel_radius);
  if (params.sampling.volume) std::printf("whole volume\n");
  else std::printf("band %.3g spacings\n", params.sampling.band);
  std::printf("  points     %zu: %zu vertex, %zu edge, %zu face, %zu offset, %zu band; %zu inside\n", st.points,
              st.count(SampleKind::Vertex), st.count(SampleKind::Edge), st.count(SampleKind::FaceInterior),
              st.count(SampleKind::Offset), st.count(SampleKind::Band), st.inside);
  std::printf("  levels    ");
  for (int l = 0; l <= params.sizing.levels; ++l) std::printf(" %zu at H/%d", st.by_level[l], 1 << l);
  std::printf(" (%zu feature edges, %zu curved vertices)\n", st.sizing.feature_edges, st.sizing.curved_vertices);
  std::printf("  seconds    load %.3f, validate %.3f, bvh %.3f, sizing %.3f, surface %.3f, band %.3f, "
              "distance+sign %.3f, write %.3f",
              tm.load, tm.validate, tm.bvh, tm.sizing, tm.surface, tm.band, tm.distance, t_write);
  if (check) std::printf(", level set %.3f", tm.level_set);
  std::printf("\n");
  if (st.inside == 0)
    std::printf("  warning    no point is inside: the mesh encloses no volume (an open sheet?)\n");
  if (check)
    std::printf("  accuracy   zero set to mesh: max %.3f H, p99 %.3f H, mean %.4f H (%zu of %zu seeds, %zu near holes);"
                " mesh to zero set: max %.3f H, mean %.4f H\n",
                acc.max, acc.p99, acc.mean, acc.converged, acc.seeds, acc.at_holes, acc.mesh_max, acc.mesh_mean);
  return 0;
}

}  // namespace pbls::app
