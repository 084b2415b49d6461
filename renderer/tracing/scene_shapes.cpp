// Scene files, part 2: shapes. Level sets (sampled from an analytic shape,
// read from a PLY point file, converted from a triangle mesh or imported
// from an OpenVDB grid), triangle meshes, analytic spheres and quads.
#include "scene_file_detail.h"

#include "pbls/error.h"
#include "pbls/mesh_convert.h"
#include "pbls/ply.h"
#include "pbls/sampling.h"
#include "pbls/shapes.h"
#include "pbls/vdb.h"

#include <chrono>
#include <cmath>
#include <optional>

namespace pbls::render::detail {

namespace {

// An analytic signed distance shape (pbls/shapes.h), recursively for CSG.
ShapePtr<3> read_analytic(const JsonValue& v) {
  const std::string type =
      v.type({"sphere", "box", "torus", "capsule", "union", "intersection", "difference"}, "analytic shape");
  auto vec = [&](const char* key, const Vec3f& def) { return Vec3d(v.vec3_or(key, def).cast<double>()); };
  ShapePtr<3> shape;
  if (type == "sphere") {
    shape = std::make_shared<Sphere<3>>(vec("center", Vec3f::Zero()), v.at("radius").number(1e-9, 1e9));
  } else if (type == "box") {
    const Vec3d half = Vec3d(v.at("half_extents").vec3().cast<double>());
    if (!(half.minCoeff() > 0.0)) v.fail_member("half_extents", "half extents must be positive");
    shape = std::make_shared<BoxShape<3>>(vec("center", Vec3f::Zero()), half);
  } else if (type == "torus") {
    const double major = v.at("major").number(1e-9, 1e9);
    const double minor = v.at("minor").number(1e-9, 1e9);
    if (!(minor < major)) v.fail_member("minor", "the tube radius must be smaller than the major radius");
    shape = std::make_shared<Torus>(vec("center", Vec3f::Zero()), major, minor);
  } else if (type == "capsule") {
    shape = std::make_shared<Capsule<3>>(Vec3d(v.at("a").vec3().cast<double>()),
                                         Vec3d(v.at("b").vec3().cast<double>()), v.at("radius").number(1e-9, 1e9));
  } else {
    const auto parts = v.at("shapes").elements();
    if (parts.size() < 2) v.fail_member("shapes", "a " + type + " needs at least two shapes");
    const CsgOp op = type == "union" ? CsgOp::Union : (type == "intersection" ? CsgOp::Intersection : CsgOp::Difference);
    // Difference: the first shape minus the union of the others.
    shape = read_analytic(parts[0]);
    ShapePtr<3> rest;
    for (size_t k = 1; k < parts.size(); ++k) {
      ShapePtr<3> s = read_analytic(parts[k]);
      if (op == CsgOp::Difference) rest = rest ? std::make_shared<Csg<3>>(CsgOp::Union, rest, s) : s;
      else shape = std::make_shared<Csg<3>>(op, shape, s);
    }
    if (op == CsgOp::Difference) shape = std::make_shared<Csg<3>>(CsgOp::Difference, shape, rest);
  }
  if (const auto t = v.find("transform")) {
    // Rigid only: a scaled sdf is no longer a distance.
    const Transform xf = read_transform(*t, true);
    shape = std::make_shared<Transformed<3>>(shape, xf.linear.cast<double>(), Vec3d(xf.translation.cast<double>()));
  }
  return shape;
}

// A level set's heavy work, timed into the build statistics.
template <class F>
void build_timed(BuildStats& stats, F&& f) {
  const auto t0 = std::chrono::steady_clock::now();
  f();
  stats.level_set_build_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

void read_level_set(const JsonValue& v, SceneBuilder& b) {
  const int material = b.material(v);
  const Transform xf = v.has("transform") ? read_transform(v.at("transform"), false) : Transform{};
  LevelSetGeometryParams gp;
  gp.brick_cells = int(v.integer_or("brick_cells", gp.brick_cells, 1, 4));
  gp.min_step = v.real_or("min_step", 0.0f, 0.0, 1e9);
  gp.tolerance = v.real_or("tolerance", 0.0f, 0.0, 1e9);
  // Four sources. "points" is a PLY file (a string) on its own, and a
  // point budget (a number) beside "mesh".
  const auto points = v.find("points");
  const bool has_shape = v.has("shape"), has_mesh = v.has("mesh"), has_vdb = v.has("vdb");
  const bool points_file = points && !(has_mesh && points->is_number());
  if (points && points->is_number() && !has_mesh)
    points->fail("a number of points is a budget for a 'mesh' source; a point cache is given by its file name");
  if (int(has_shape) + int(points_file) + int(has_mesh) + int(has_vdb) != 1)
    v.fail("a level set needs exactly one source: 'shape' (analytic), 'points' (a PLY point cache), "
           "'mesh' (a triangle mesh file) or 'vdb' (an OpenVDB level-set grid)");
  Scene& scene = *b.job.scene;
  BuildStats& stats = b.job.build;
  // Builds the level set and its bricks; their errors (a bad point, a
  // failed fit) are reported at `at`.
  auto add = [&scene, gp, xf, material](const JsonValue& at, auto make_level_set) {
    try {
      auto ls = std::make_shared<const LevelSet<3>>(make_level_set());
      scene.add_level_set(std::make_shared<const LevelSetGeometry>(ls, gp), xf, material);
    } catch (const Error& e) {
      at.fail(e.what());
    }
  };
  if (has_shape) {
    const ShapePtr<3> shape = read_analytic(v.at("shape"));
    SampleParams<3> sp;
    sp.spacing = v.at("spacing").real(1e-6, 1e6);
    LevelSetParams lp;
    lp.radius = v.real_or("kernel_radius", 2.0f * sp.spacing, 1e-6, 1e6);
    sp.band = v.real_or("band", 3.0f * lp.radius, 0.0, 1e9);
    const std::string fill = v.string_or("fill", "band");
    if (fill == "band") sp.fill = SampleFill::Band;
    else if (fill == "inside") sp.fill = SampleFill::Inside;
    else v.fail_member("fill", "unknown fill '" + fill + "'; valid: band, inside");
    sp.jitter = v.real_or("jitter", sp.jitter, 0.0, 1.0);
    sp.seed = uint64_t(v.integer_or("seed", 1, 0, LLONG_MAX));
    b.heavy.push_back([&stats, v, shape, sp, lp, add] {
      build_timed(stats, [&] { add(v, [&] { return LevelSet<3>(sample_shape<3>(*shape, sp), lp); }); });
    });
  } else if (points_file) {
    const JsonValue file = *points;
    const std::string path = b.resolve_file(file);
    const auto kr = v.find("kernel_radius");
    const float radius = kr ? kr->real(1e-6, 1e6) : 0.0f;
    b.heavy.push_back([&stats, v, file, path, radius, add] {
      build_timed(stats, [&] {
        PlyInfo info;
        PointCloud<3> cloud;
        try {
          cloud = read_ply<3>(path, &info);
        } catch (const Error& e) {
          file.fail(e.what());
        }
        LevelSetParams lp;
        lp.radius = radius;
        if (!(lp.radius > 0.0f)) {
          // A point cache may say which radius it was made for.
          const auto it = info.comments.find("kernel_radius");
          if (it == info.comments.end())
            v.fail("no 'kernel_radius' here and no 'comment kernel_radius' in " + path);
          try {
            lp.radius = std::stof(it->second);
          } catch (...) {
            file.fail("its kernel_radius comment is not a number: '" + it->second + "'");
          }
        }
        add(v, [&] { return LevelSet<3>(std::move(cloud), lp); });
      });
    });
  } else if (has_mesh) {
    const JsonValue file = v.at("mesh");
    const std::string path = b.resolve_file(file);
    MeshConvertParams mp;
    const auto spacing = v.find("spacing");
    if (spacing && points) v.fail("give 'spacing' or 'points' (a point budget), not both");
    if (spacing) mp.spacing = spacing->number(1e-9, 1e9);
    if (points) mp.points = size_t(points->integer(1000, 2000000000));
    // In spacings, as `pbls convert --band`: with a point budget the
    // spacing is only known once the converter has chosen it.
    mp.sampling.band = v.real_or("band", float(mp.sampling.band), 0.5, 1e4);
    mp.radius_factor = v.real_or("radius_factor", float(mp.radius_factor), 1.0, 8.0);
    mp.sizing.levels = int(v.integer_or("levels", mp.sizing.levels, 0, 6));
    mp.sampling.seed = uint64_t(v.integer_or("seed", 1, 0, LLONG_MAX));
    const std::string cache = b.cache_dir;
    b.heavy.push_back([&stats, v, file, path, mp, cache, add] {
      build_timed(stats, [&] {
        const auto t0 = std::chrono::steady_clock::now();
        MeshConversion info;
        std::optional<LevelSet<3>> converted;
        try {
          converted.emplace(level_set_from_mesh(path, mp, cache, &info));
        } catch (const Error& e) {
          file.fail(e.what());
        }
        ++(info.cached ? stats.mesh_cache_hits : stats.meshes_converted);
        stats.mesh_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        if (!info.cache_file.empty()) stats.cache_files.push_back(info.cache_file);
        if (!info.cache_error.empty())
          stats.warnings.push_back(file.pointer() + ": the converted level set was not cached: " + info.cache_error);
        add(v, [&] { return std::move(*converted); });
      });
    });
  } else {
    const JsonValue file = v.at("vdb");
    const std::string path = b.resolve_file(file);
    const auto grid_key = v.find("grid");
    const std::string grid = grid_key ? grid_key->string() : "";
    const auto kr = v.find("kernel_radius");
    const float radius = kr ? kr->real(1e-6, 1e6) : 0.0f;
    b.heavy.push_back([&stats, v, file, grid_key, path, grid, radius, add] {
      build_timed(stats, [&] {
        VdbGridInfo info;
        PointCloud<3> cloud;
        try {
          cloud = read_vdb_level_set(path, grid, &info);
        } catch (const Error& e) {
          // A grid the file lacks is the 'grid' key's fault (vdb.h's message
          // lists the grids present); anything else is the file's.
          const std::string m = e.what();
          if (grid_key && m.find("no grid named") != std::string::npos) grid_key->fail(m);
          file.fail(m);
        }
        LevelSetParams lp;
        // The voxels are the point lattice: R = 2 h as for sampled shapes.
        lp.radius = radius > 0.0f ? radius : float(2.0 * info.voxel_size);
        add(v, [&] { return LevelSet<3>(std::move(cloud), lp); });
      });
    });
  }
}

}  // namespace

void read_shape(const JsonValue& v, SceneBuilder& b) {
  const std::string type = v.type({"level_set", "mesh", "sphere", "quad"}, "shape");
  Scene& scene = *b.job.scene;
  if (type == "level_set") {
    read_level_set(v, b);
  } else if (type == "mesh") {
    const int material = b.material(v);
    const JsonValue file = v.at("file");
    const std::string path = b.resolve_file(file);
    const bool smooth = v.boolean_or("smooth", true);
    const bool two_sided = v.boolean_or("two_sided", false);
    const Transform xf = v.has("transform") ? read_transform(v.at("transform"), false) : Transform{};
    b.heavy.push_back([&scene, file, path, smooth, two_sided, xf, material] {
      TriangleMesh mesh;
      try {
        mesh = load_mesh(path, smooth);
      } catch (const Error& e) {
        file.fail(e.what());
      }
      mesh.transform(xf);
      scene.add_mesh(mesh, material, -1, two_sided);
    });
  } else if (type == "sphere") {
    const int material = b.material(v);
    const Vec3f c = v.vec3_or("center", Vec3f::Zero());
    const float r = v.at("radius").real(1e-9, 1e9);
    b.heavy.push_back([&scene, c, r, material] { scene.add_sphere(c, r, material); });
  } else {
    const int material = b.material(v);
    const Vec3f corner = v.at("corner").vec3(), eu = v.at("edge_u").vec3(), ev = v.at("edge_v").vec3();
    if (!(eu.cross(ev).norm() > 0.0f)) v.fail("edge_u and edge_v must span a parallelogram");
    const bool two_sided = v.boolean_or("two_sided", true);
    b.heavy.push_back([&scene, corner, eu, ev, two_sided, material] {
      scene.add_quad(corner, eu, ev, material, -1, two_sided);
    });
  }
}

}  // namespace pbls::render::detail
