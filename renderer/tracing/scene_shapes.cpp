// Scene files, part 2: shapes. Level sets (sampled from an analytic shape
// or read from a PLY point file), triangle meshes, analytic spheres and
// quads.
#include "scene_file_detail.h"

#include "pbls/error.h"
#include "pbls/ply.h"
#include "pbls/sampling.h"
#include "pbls/shapes.h"

#include <chrono>
#include <cmath>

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

}  // namespace

std::function<LevelSet<3>()> read_level_set_source(const JsonValue& v, SceneBuilder& b, nlohmann::json* identity) {
  const bool has_shape = v.has("shape"), has_points = v.has("points");
  if (has_shape == has_points) v.fail("a level set needs exactly one of 'shape' (analytic) and 'points' (a PLY file)");
  if (identity) {
    // The keys that decide the level set's points and fits, for the point
    // cache's sequence key (sequence.cpp).
    *identity = nlohmann::json::object();
    for (const char* k : {"shape", "points", "spacing", "kernel_radius", "band", "fill", "jitter", "seed"})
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
  const JsonValue file = v.at("points");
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

namespace {

void read_level_set(const JsonValue& v, SceneBuilder& b, size_t index) {
  const int material = b.material(v);
  const Transform xf = v.has("transform") ? read_transform(v.at("transform"), false) : Transform{};
  LevelSetGeometryParams gp;
  gp.brick_cells = int(v.integer_or("brick_cells", gp.brick_cells, 1, 4));
  gp.min_step = v.real_or("min_step", 0.0f, 0.0, 1e9);
  gp.tolerance = v.real_or("tolerance", 0.0f, 0.0, 1e9);
  nlohmann::json identity;
  auto source = read_level_set_source(v, b, &identity);
  b.level_sets[index] = {source, identity};
  Scene& scene = *b.job.scene;
  BuildStats& stats = b.job.build;
  const SceneBuilder* builder = &b;
  // The heavy work runs inside load_scene, while the builder lives; a
  // simulated sequence hands the frame's level set in place of the source.
  b.heavy.push_back([&scene, &stats, builder, index, v, source, gp, xf, material] {
    const auto t0 = std::chrono::steady_clock::now();
    // The source reports its own errors at its keys.
    const std::shared_ptr<const LevelSet<3>> ls = builder->simulated && builder->simulated_shape == index
                                                      ? builder->simulated
                                                      : std::make_shared<const LevelSet<3>>(source());
    try {
      scene.add_level_set(std::make_shared<const LevelSetGeometry>(ls, gp), xf, material);
    } catch (const Error& e) {
      v.fail(e.what());
    }
    stats.level_set_build_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  });
}

}  // namespace

void read_shape(const JsonValue& v, SceneBuilder& b, size_t index) {
  const std::string type = v.type({"level_set", "mesh", "sphere", "quad"}, "shape");
  if (const auto name = v.find("name")) {
    // A label other keys refer to (a sequence's simulation).
    const std::string n = name->string();
    if (n.empty()) name->fail("a shape's name must not be empty");
    if (!b.shape_names.emplace(n, index).second)
      name->fail("another shape (" + std::to_string(b.shape_names[n]) + ") is already named '" + n + "'");
  }
  Scene& scene = *b.job.scene;
  if (type == "level_set") {
    read_level_set(v, b, index);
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
