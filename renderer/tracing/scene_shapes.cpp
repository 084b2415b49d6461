// Scene files, part 2: shapes. Level sets (sampled from an analytic shape,
// read from a PLY point file, converted from a triangle mesh or imported
// from an OpenVDB grid), triangle meshes, analytic spheres and quads.
#include "scene_file_detail.h"
#include "pbls/base/timing.h"

#include "pbls/base/error.h"
#include "pbls/base/memory.h"
#include "pbls/mesh/convert.h"
#include "pbls/mesh/mesh.h"
#include "pbls/io/ply.h"
#include "pbls/core/sampling.h"
#include "pbls/core/shapes.h"
#include "pbls/io/vdb.h"

#include <chrono>
#include <cmath>
#include <optional>

namespace pbls::render::detail {

namespace {

// Analytic signed distance shapes (pbls/core/shapes.h), recursively for CSG.
ShapePtr<3> read_analytic(const JsonValue& v);

Vec3d vec3d_or(const JsonValue& v, const char* key, const Vec3f& def) {
  return Vec3d(v.vec3_or(key, def).cast<double>());
}

ShapePtr<3> read_sphere(const JsonValue& v) {
  return std::make_shared<Sphere<3>>(vec3d_or(v, "center", Vec3f::Zero()), v.at("radius").number(1e-9, 1e9));
}

ShapePtr<3> read_box(const JsonValue& v) {
  const Vec3d half = Vec3d(v.at("half_extents").vec3().cast<double>());
  if (!(half.minCoeff() > 0.0)) v.fail_member("half_extents", "half extents must be positive");
  return std::make_shared<BoxShape<3>>(vec3d_or(v, "center", Vec3f::Zero()), half);
}

ShapePtr<3> read_torus(const JsonValue& v) {
  const double major = v.at("major").number(1e-9, 1e9);
  const double minor = v.at("minor").number(1e-9, 1e9);
  if (!(minor < major)) v.fail_member("minor", "the tube radius must be smaller than the major radius");
  return std::make_shared<Torus>(vec3d_or(v, "center", Vec3f::Zero()), major, minor);
}

ShapePtr<3> read_capsule(const JsonValue& v) {
  return std::make_shared<Capsule<3>>(Vec3d(v.at("a").vec3().cast<double>()), Vec3d(v.at("b").vec3().cast<double>()),
                                      v.at("radius").number(1e-9, 1e9));
}

template <CsgOp op>
ShapePtr<3> read_csg(const JsonValue& v) {
  const auto parts = v.at("shapes").elements();
  if (parts.size() < 2) v.fail_member("shapes", "a " + v.at("type").string() + " needs at least two shapes");
  // Difference: the first shape minus the union of the others.
  ShapePtr<3> shape = read_analytic(parts[0]);
  ShapePtr<3> rest;
  for (size_t k = 1; k < parts.size(); ++k) {
    ShapePtr<3> s = read_analytic(parts[k]);
    if (op == CsgOp::Difference) rest = rest ? std::make_shared<Csg<3>>(CsgOp::Union, rest, s) : s;
    else shape = std::make_shared<Csg<3>>(op, shape, s);
  }
  if (op == CsgOp::Difference) shape = std::make_shared<Csg<3>>(CsgOp::Difference, shape, rest);
  return shape;
}

ShapePtr<3> read_analytic(const JsonValue& v) {
  ShapePtr<3> shape = read_type(v, analytic_shape_types()).read(v);
  if (const auto t = v.find("transform")) {
    // Rigid only: a scaled sdf is no longer a distance.
    const Transform xf = read_transform(*t, true);
    shape = std::make_shared<Transformed<3>>(shape, xf.linear.cast<double>(), Vec3d(xf.translation.cast<double>()));
  }
  return shape;
}

}  // namespace

const TypeTable<AnalyticShapeReader>& analytic_shape_types() {
  static const TypeTable<AnalyticShapeReader> table(
      "analytic shape", {{"sphere", "a ball of radius about center", read_sphere},
                         {"box", "an axis-aligned box of half_extents about center (sharp edges)", read_box},
                         {"torus", "a ring of tube radius minor about the z axis at major from center", read_torus},
                         {"capsule", "the points within radius of the segment from a to b", read_capsule},
                         {"union", "the union of two or more shapes", read_csg<CsgOp::Union>},
                         {"intersection", "the intersection of two or more shapes", read_csg<CsgOp::Intersection>},
                         {"difference", "the first shape minus the union of the others", read_csg<CsgOp::Difference>}});
  return table;
}

ShapePtr<3> read_analytic_shape(const JsonValue& v) { return read_analytic(v); }

std::function<LevelSet<3>()> read_level_set_source(const JsonValue& v, SceneBuilder& b, nlohmann::json* identity,
                                                   std::shared_ptr<SourceLog>* log) {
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
  if (identity) {
    // The keys that decide the level set's points and fits, for the point
    // cache's sequence key (sequence.cpp). A mesh or grid file is named,
    // not hashed: editing the file under a cached sequence is not detected.
    *identity = nlohmann::json::object();
    for (const char* k : {"shape", "points", "mesh", "vdb", "grid", "spacing", "kernel_radius", "band", "fill",
                          "jitter", "seed", "levels", "radius_factor"})
      if (v.raw().contains(k)) (*identity)[k] = v.raw()[k];
  }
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
    return [v, shape, sp, lp] {
      try {
        return LevelSet<3>(sample_shape<3>(*shape, sp), lp);
      } catch (const Error& e) {
        v.fail(e.what());
      }
    };
  }
  if (points_file) {
    const JsonValue file = *points;
    const std::string path = b.resolve_file(file);
    const auto kr = v.find("kernel_radius");
    const float radius = kr ? kr->real(1e-6, 1e6) : 0.0f;
    return [v, file, path, radius] {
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
        if (it == info.comments.end()) v.fail("no 'kernel_radius' here and no 'comment kernel_radius' in " + path);
        try {
          lp.radius = std::stof(it->second);
        } catch (...) {
          file.fail("its kernel_radius comment is not a number: '" + it->second + "'");
        }
      }
      try {
        return LevelSet<3>(std::move(cloud), lp);
      } catch (const Error& e) {
        v.fail(e.what());
      }
    };
  }
  if (has_mesh) {
    const JsonValue file = v.at("mesh");
    const std::string path = b.resolve_file(file);
    MeshConvertParams mp;
    const auto spacing = v.find("spacing");
    if (spacing && points) v.fail("give 'spacing' or 'points' (a point budget), not both");
    if (spacing) mp.spacing = spacing->number(1e-9, 1e9);
    if (points) {
      mp.points = size_t(points->integer(1000, 2000000000));
      // 128 bytes a point: `pbls convert` measured 57 (max RSS at 2e5 and
      // 1e6 points), the level set's fits add 40 (10 float coefficients)
      // and its grid and the scene's copy of the bricks the rest.
      try {
        check_memory("a point budget of " + std::to_string(mp.points), uint64_t(mp.points) * 128,
                     "128 bytes a point for the conversion, the fits and the grid");
      } catch (const Error& e) {
        points->fail(e.what());
      }
    }
    // In spacings, as `pbls convert --band`: with a point budget the
    // spacing is only known once the converter has chosen it.
    mp.sampling.band = v.real_or("band", float(mp.sampling.band), 0.5, 1e4);
    mp.radius_factor = v.real_or("radius_factor", float(mp.radius_factor), 1.0, 8.0);
    mp.sizing.levels = int(v.integer_or("levels", mp.sizing.levels, 0, 6));
    mp.sampling.seed = uint64_t(v.integer_or("seed", 1, 0, LLONG_MAX));
    const std::string cache = b.cache_dir;
    // The closure may outlive load_scene (a simulation's initial level set),
    // so it reports the conversion into a log it shares, not into the job.
    auto shared_log = std::make_shared<SourceLog>();
    if (log) *log = shared_log;
    return [v, file, path, mp, cache, shared_log] {
      const auto t0 = Clock::now();
      MeshConversion info;
      std::optional<LevelSet<3>> converted;
      try {
        converted.emplace(level_set_from_mesh(path, mp, cache, &info));
      } catch (const Error& e) {
        file.fail(e.what());
      }
      SourceLog& s = *shared_log;
      ++(info.cached ? s.mesh_cache_hits : s.meshes_converted);
      s.mesh_seconds += seconds_since(t0);
      if (!info.cache_file.empty()) s.cache_files.push_back(info.cache_file);
      if (!info.cache_error.empty())
        s.warnings.push_back(file.pointer() + ": the converted level set was not cached: " + info.cache_error);
      return std::move(*converted);
    };
  }
  const JsonValue file = v.at("vdb");
  const std::string path = b.resolve_file(file);
  const auto grid_key = v.find("grid");
  const std::string grid = grid_key ? grid_key->string() : "";
  const auto kr = v.find("kernel_radius");
  const float radius = kr ? kr->real(1e-6, 1e6) : 0.0f;
  return [v, file, grid_key, path, grid, radius] {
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
    try {
      return LevelSet<3>(std::move(cloud), lp);
    } catch (const Error& e) {
      v.fail(e.what());
    }
  };
}

namespace {

// A shape's optional "velocity": world units per second, a rigid motion over
// the camera's shutter (docs/tracing.md sec. 4).
Vec3f read_velocity(const JsonValue& v) {
  const Vec3f u = v.vec3_or("velocity", Vec3f::Zero());
  if (!u.allFinite() || u.cwiseAbs().maxCoeff() > 1e12f) v.at("velocity").fail("a velocity must be finite");
  return u;
}

void read_level_set(const JsonValue& v, SceneBuilder& b, size_t index) {
  const int material = b.material(v);
  const Vec3f velocity = read_velocity(v);
  const Transform xf = v.has("transform") ? read_transform(v.at("transform"), false) : Transform{};
  LevelSetGeometryParams gp;
  gp.brick_cells = int(v.integer_or("brick_cells", gp.brick_cells, 1, 4));
  gp.min_step = v.real_or("min_step", 0.0f, 0.0, 1e9);
  gp.tolerance = v.real_or("tolerance", 0.0f, 0.0, 1e9);
  nlohmann::json identity;
  std::shared_ptr<SourceLog> log;
  std::function<LevelSet<3>()> source;
  if (is_fluid_shape(v, b, index)) {
    // Drawn from the fluid's particles (scene_fluid.cpp): no source here.
    for (const char* k : {"shape", "points", "mesh", "vdb"})
      if (v.has(k))
        v.fail_member(k, "this level set is the surface of /sequence/fluid, built from its particles; remove '" +
                             std::string(k) + "' (the fluid's initial water is its 'regions')");
    identity = {{"fluid", true}};
    source = [slot = b.fluid_surface] { return (*slot)(); };
  } else {
    source = read_level_set_source(v, b, &identity, &log);
  }
  b.level_sets[index] = {source, identity};
  Scene& scene = *b.job.scene;
  BuildStats& stats = b.job.build;
  const SceneBuilder* builder = &b;
  // The heavy work runs inside load_scene, while the builder lives; a
  // simulated sequence hands the frame's level set in place of the source.
  // Tracing parameters are part of what a kept geometry is.
  const std::string reuse_key = identity.dump() + " " + std::to_string(gp.brick_cells) + " " +
                                std::to_string(gp.min_step) + " " + std::to_string(gp.tolerance);
  b.heavy.push_back([&scene, &stats, builder, index, v, source, log, gp, xf, material, reuse_key, velocity] {
    const auto t0 = Clock::now();
    const bool simulated = builder->simulated && builder->simulated_shape == index;
    LevelSetReuse* reuse = simulated ? nullptr : builder->reuse.get();
    std::shared_ptr<const LevelSetGeometry> geometry;
    if (reuse) {
      const auto it = reuse->geometry.find(reuse_key);
      if (it != reuse->geometry.end()) {
        geometry = it->second;
        ++reuse->reused;
      }
    }
    if (!geometry) {
      // A simulated sequence hands the frame's level set in place of the
      // source; otherwise the source builds it (and reports its own errors
      // at its keys).
      // A still frame's level set is only evaluated: release what only
      // refits read (LevelSet::release_refit_data, docs/tracing.md sec. 8).
      std::shared_ptr<const LevelSet<3>> ls = builder->simulated;
      if (!simulated) {
        auto own = std::make_shared<LevelSet<3>>(source());
        own->release_refit_data();
        ls = std::move(own);
      }
      if (log) {
        // A mesh source's conversion and cache use, for --stats.
        stats.meshes_converted += log->meshes_converted;
        stats.mesh_cache_hits += log->mesh_cache_hits;
        stats.mesh_seconds += log->mesh_seconds;
        stats.cache_files.insert(stats.cache_files.end(), log->cache_files.begin(), log->cache_files.end());
        stats.warnings.insert(stats.warnings.end(), log->warnings.begin(), log->warnings.end());
        *log = SourceLog{};
      }
      try {
        geometry = std::make_shared<const LevelSetGeometry>(ls, gp);
      } catch (const Error& e) {
        v.fail(e.what());
      }
      if (reuse) reuse->geometry.emplace(reuse_key, geometry);
    }
    try {
      scene.add_level_set(geometry, xf, material, -1, velocity);
    } catch (const Error& e) {
      v.fail(e.what());
    }
    stats.level_set_build_seconds += seconds_since(t0);
  });
}

// A shape's own "two_sided", if given: it overrides the material's
// (Scene::add_mesh). A dielectric keeps its inside and outside, so asking
// for it there is an error at the key.
std::optional<bool> read_two_sided(const JsonValue& v, const SceneBuilder& b, int material) {
  const auto t = v.find("two_sided");
  if (!t) return std::nullopt;
  const bool two_sided = t->boolean();
  const auto& materials = b.job.scene->materials();
  if (two_sided && material >= 0 && size_t(material) < materials.size() && materials[size_t(material)]->has_interior())
    t->fail("a " + materials[size_t(material)]->type() +
            " has an inside and an outside and cannot be two_sided; model a thin sheet as a closed slab");
  return two_sided;
}

void read_mesh_shape(const JsonValue& v, SceneBuilder& b, size_t) {
  Scene& scene = *b.job.scene;
  const int material = b.material(v);
  const JsonValue file = v.at("file");
  const std::string path = b.resolve_file(file);
  const bool smooth = v.boolean_or("smooth", true);
  const std::optional<bool> two_sided = read_two_sided(v, b, material);
  const Transform xf = v.has("transform") ? read_transform(v.at("transform"), false) : Transform{};
  const Vec3f velocity = read_velocity(v);
  b.heavy.push_back([&scene, file, path, smooth, two_sided, xf, material, velocity] {
    // Drawn as the file has it: no repair_mesh(), whose re-orientation of
    // open patches is a guess the conversion needs and a renderer must
    // not make for a sheet the file orients on purpose.
    TriangleMesh mesh;
    MeshShading shading;
    try {
      mesh = read_mesh(path, nullptr, &shading);
    } catch (const Error& e) {
      file.fail("mesh " + std::string(e.what()));
    }
    if (!smooth) shading.normals.clear();
    scene.add_mesh(mesh, xf, material, -1, two_sided, &shading, velocity);
  });
}

void read_sphere_shape(const JsonValue& v, SceneBuilder& b, size_t) {
  Scene& scene = *b.job.scene;
  const int material = b.material(v);
  const Vec3f c = v.vec3_or("center", Vec3f::Zero());
  const float r = v.at("radius").real(1e-9, 1e9);
  const Vec3f velocity = read_velocity(v);
  b.heavy.push_back([&scene, c, r, material, velocity] { scene.add_sphere(c, r, material, -1, velocity); });
}

void read_quad_shape(const JsonValue& v, SceneBuilder& b, size_t) {
  Scene& scene = *b.job.scene;
  const int material = b.material(v);
  const Vec3f corner = v.at("corner").vec3(), eu = v.at("edge_u").vec3(), ev = v.at("edge_v").vec3();
  if (!(eu.cross(ev).norm() > 0.0f)) v.fail("edge_u and edge_v must span a parallelogram");
  const std::optional<bool> two_sided = read_two_sided(v, b, material);
  b.heavy.push_back([&scene, corner, eu, ev, two_sided, material] {
    scene.add_quad(corner, eu, ev, material, -1, two_sided);
  });
}

}  // namespace

const TypeTable<ShapeReader>& shape_types() {
  static const TypeTable<ShapeReader> table(
      "shape", {{"level_set", "a point-based level set from an analytic shape, a point cache, a mesh or a grid",
                 read_level_set},
                {"mesh", "a triangle mesh file, drawn as it is", read_mesh_shape},
                {"sphere", "an analytic sphere", read_sphere_shape},
                {"quad", "a parallelogram (two-sided by default)", read_quad_shape}});
  return table;
}

void read_shape(const JsonValue& v, SceneBuilder& b, size_t index) {
  const auto& kind = read_type(v, shape_types());
  if (const auto name = v.find("name")) {
    // A label other keys refer to (a sequence's simulation).
    const std::string n = name->string();
    if (n.empty()) name->fail("a shape's name must not be empty");
    if (!b.shape_names.emplace(n, index).second)
      name->fail("another shape (" + std::to_string(b.shape_names[n]) + ") is already named '" + n + "'");
  }
  kind.read(v, b, index);
}

}  // namespace pbls::render::detail
