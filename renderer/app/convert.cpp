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
  Args args("pbls convert",
            "Converts a triangle mesh to a point-based level set (thesis ch. 5): samples on the surface and in a "
            "band about it, each with its signed distance to the mesh, written as a PLY point cache that scene "
            "files and pbls export read. Open and non-manifold meshes are repaired as far as they can be; the "
            "summary says what was done.");
  args.add_positional("MESH", "the triangle mesh, in any format assimp reads: OBJ, PLY, OFF, STL, ...");
  args.add_option("-o,--output", "OUT.ply", "the point cache to write").required();
  args.add_option("--spacing", "H", "coarse sample spacing, in the mesh's units")
      .number(1e-9, 1e9)
      .default_text("the bounding box's diagonal / 100")
      .excludes("points");
  args.add_option("--points", "N", "choose the spacing for about N points instead")
      .integer(1000, 2000000000)
      .default_text("none");
  args.add_option("--band", "W", "half-width of the band, in spacings H")
      .number(0.5, 1e4)
      .default_value(4)
      .excludes("volume");
  args.add_flag("--volume", "fill the whole bounding box (grown by the band) instead of a band");
  args.add_option("--radius-factor", "F", "kernel radius / local spacing").number(1.0, 8.0).default_value(2);
  args.add_option("--levels", "L", "adaptive refinement levels: the finest spacing is H / 2^L, near sharp edges "
                  "and strong curvature (0: uniform)")
      .integer(0, 6)
      .default_value(1);
  args.add_option("--sharp-angle", "DEG",
                  "an edge is a feature where its faces' normals differ by more than DEG degrees")
      .number(1.0, 179.0)
      .default_value(30);
  args.add_option("--sign", "METHOD", "inside or outside by the generalised winding number (any mesh) or by "
                  "angle-weighted pseudo-normals (closed manifold meshes only)")
      .choices({"winding", "pseudonormal"})
      .default_value("winding");
  args.add_option("--seed", "S", "seed of the band samples' jitter").integer(0, 1ll << 62).default_value(1);
  args.add_flag("--check", "build the level set and measure its zero set against the mesh (in spacings H)");
  args.add_flag("--json", "print the summary as JSON");
  args.parse(argc, argv);
  const std::string input = args.positional()[0];
  const auto output = args.get("output");

  MeshConvertParams params;
  params.spacing = args.get_double("spacing").value_or(0.0);
  params.points = size_t(args.get_int("points").value_or(0));
  params.sampling.band = args.number("band");
  params.sampling.volume = args.flag("volume");
  params.radius_factor = args.number("radius-factor");
  params.sizing.levels = int(args.integer("levels"));
  params.sizing.sharp_angle_deg = args.number("sharp-angle");
  params.sampling.seed = uint64_t(args.integer("seed"));
  params.sign = args.value("sign") == "pseudonormal" ? SignMethod::PseudoNormal : SignMethod::Winding;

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
