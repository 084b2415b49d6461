// pbls import / pbls export: OpenVDB level-set grids and polygon meshes in
// and out of point-based level sets.
#include "render/cli/args.h"
#include "pbls/base/timing.h"
#include "commands.h"

#include "pbls/io/ply.h"
#include "pbls/io/vdb.h"

#include <chrono>
#include <cstdio>
#include <filesystem>

namespace pbls::app {

namespace {

std::string lower_ext(const std::string& path) {
  std::string e = std::filesystem::path(path).extension().string();
  for (auto& c : e) c = char(std::tolower(static_cast<unsigned char>(c)));
  return e;
}

// A point cloud and its kernel radius from a PLY point cache or a .vdb grid.
struct LoadedCloud {
  PointCloud<3> cloud;
  float radius = 0.0f;
  double spacing = 0.0;  // lattice spacing when known (a .vdb's voxel size)
};

// The options load_cloud reads, shared by import and export.
void add_input_options(Args& args) {
  args.add_option("--grid", "NAME", "the grid to read from a .vdb input")
      .default_text("the first float level-set grid");
  args.add_option("--radius", "R", "MLS kernel radius of the input's points, in its units")
      .number(1e-9, 1e9)
      .default_text("a .vdb: 2 voxel sizes; a .ply: the kernel_radius comment of its header");
}

LoadedCloud load_cloud(const std::string& in, const Args& args) {
  LoadedCloud out;
  const auto r = args.get_double("radius");
  const std::string ext = lower_ext(in);
  if (ext == ".vdb") {
    VdbGridInfo info;
    out.cloud = read_vdb_level_set(in, args.get_or("grid", ""), &info);
    out.spacing = info.voxel_size;
    // Two voxels: every point then has about 33 neighbours in the band
    // (4/3 pi 2^3), well above the 20 a quadratic fit needs.
    out.radius = r ? float(*r) : float(2.0 * info.voxel_size);
  } else if (ext == ".ply") {
    PlyInfo info;
    out.cloud = read_ply<3>(in, &info);
    if (r) {
      out.radius = float(*r);
    } else if (auto it = info.comments.find("kernel_radius"); it != info.comments.end()) {
      out.radius = std::stof(it->second);
    } else {
      throw Error(in + ": the header has no 'comment kernel_radius R'; give the kernel radius with --radius");
    }
  } else {
    throw Error(in + ": unknown input type '" + ext + "'; expected a .ply point cache or a .vdb level set");
  }
  return out;
}

}  // namespace

int import_command(int argc, char** argv) {
  Args args("pbls import",
            "Reads a level-set grid of an OpenVDB file into a point cache: one point per active voxel, at its "
            "centre, with the stored distance, and the kernel radius in the PLY header.");
  args.add_positional("IN.vdb", "the OpenVDB file; a .ply point cache is read too");
  args.add_option("-o,--out", "OUT.ply", "the point cache to write").required();
  add_input_options(args);
  args.add_flag("--quiet", "no summary line");
  args.parse(argc, argv);
  const std::string in = args.positional()[0];
  const auto out = args.get("out");
  if (lower_ext(*out) != ".ply") throw Error("pbls import: the output must be a .ply point cache, got " + *out);
  const auto t0 = Clock::now();
  const LoadedCloud c = load_cloud(in, args);
  PlyInfo info;
  info.comments["kernel_radius"] = std::to_string(c.radius);
  info.comments["source"] = std::filesystem::path(in).filename().string();
  write_ply(*out, c.cloud, info);
  if (!args.flag("quiet"))
    std::printf("pbls import: %zu points from %s (voxel %g, kernel radius %g) -> %s in %.2f s\n", c.cloud.size(),
                in.c_str(), c.spacing, double(c.radius), out->c_str(), seconds_since(t0));
  return 0;
}

int export_command(int argc, char** argv) {
  Args args("pbls export",
            "Writes the level set of a point cache or .vdb file as an OpenVDB level-set grid (a narrow band of "
            "signed distances) or as a polygon mesh of its zero set (OpenVDB's volumeToMesh).");
  args.add_positional("IN", "a point cache (.ply) or OpenVDB level set (.vdb)");
  args.add_option("-o,--out", "OUT", "the file to write: .vdb a level-set grid; .obj, .ply or .stl a mesh").required();
  args.add_option("--voxel", "H", "voxel size of the grid written or meshed, in the input's units")
      .number(1e-9, 1e9)
      .default_text("a .vdb input's voxel size, else half the kernel radius");
  args.add_option("--half-width", "N", "narrow-band half-width of the grid, in voxels").integer(1, 64).default_value(3);
  args.add_option("--adaptivity", "A", "meshes: 0 gives quads of voxel size; up to 1, fewer and larger polygons "
                  "where the surface is flat")
      .number(0.0, 1.0)
      .default_value(0);
  args.add_option("--name", "NAME", "name of the grid written to a .vdb").default_value("level_set");
  add_input_options(args);
  args.add_flag("--quiet", "no summary line");
  args.parse(argc, argv);
  const std::string in = args.positional()[0];
  const auto out = args.get("out");
  const std::string oext = lower_ext(*out);
  if (oext != ".vdb" && oext != ".obj" && oext != ".ply" && oext != ".stl")
    throw Error("pbls export: unknown output type '" + oext + "'; use .vdb (level-set grid) or .obj, .ply, .stl (mesh)");
  if (*out == in) throw Error("pbls export: the output would overwrite the input " + in);

  const auto t0 = Clock::now();
  LoadedCloud c = load_cloud(in, args);
  LevelSetParams lp;
  lp.radius = c.radius;
  const LevelSet<3> ls(std::move(c.cloud), lp);
  VdbExportParams vp;
  // Default voxel: half the kernel radius, the spacing our samplers use
  // for R = 2h, so the grid has about one voxel per point.
  vp.voxel_size = args.get_double("voxel").value_or(c.spacing > 0 ? c.spacing : 0.5 * c.radius);
  vp.half_width = int(args.integer("half-width"));
  vp.grid_name = args.value("name");
  if (oext == ".vdb") {
    const size_t n = write_vdb_level_set(*out, ls, vp);
    if (!args.flag("quiet"))
      std::printf("pbls export: %zu points -> %zu active voxels (voxel %g, half-width %d) -> %s in %.2f s\n", ls.size(),
                  n, vp.voxel_size, vp.half_width, out->c_str(), seconds_since(t0));
  } else {
    const double adaptivity = args.number("adaptivity");
    const PolygonMesh m = zero_set_mesh(ls, vp, adaptivity);
    write_mesh(*out, m);
    if (!args.flag("quiet"))
      std::printf("pbls export: %zu points -> mesh of %zu vertices, %zu faces (voxel %g) -> %s in %.2f s\n", ls.size(),
                  m.vertices.size(), m.faces.size(), vp.voxel_size, out->c_str(), seconds_since(t0));
  }
  return 0;
}

}  // namespace pbls::app
