// Scene files, part 1: the document, camera, film, integrator, materials
// and lights, each family of types a table beside its readers (the
// integrators' table also builds them: make_integrator reads it). Shapes
// are in scene_shapes.cpp. Reading happens in two phases: every key is read
// and checked first (cheap), and the expensive work (level-set fits, mesh
// loading, environment maps) is queued and runs only once the whole file
// has been validated, so a typo is reported in milliseconds, not after the
// fits.
#include "scene_file_detail.h"
#include "integrator_kinds.h"
#include "pbls/base/timing.h"

#include "render/shading/lights.h"
#include "render/shading/materials.h"

#include "pbls/base/data_path.h"
#include "pbls/base/error.h"
#include "pbls/base/memory.h"

#include "pbls/evolution/velocity_field.h"

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>

namespace pbls::render::detail {

std::string SceneBuilder::resolve_file(const JsonValue& v) const {
  // The scene file's folder first, then the data search path (data_path.h).
  std::vector<DataFolder> folders = data_search_path();
  folders.insert(folders.begin(), {dir, "the scene file's folder"});
  const std::string name = v.string();
  if (const auto found = find_data_file(name, folders)) return found->string();
  v.fail(data_file_not_found(name, folders));
}

int SceneBuilder::material(const JsonValue& shape) const {
  const JsonValue m = shape.at("material");
  const std::string name = m.string();
  const auto it = materials.find(name);
  if (it != materials.end()) return it->second;
  std::string names;
  for (const auto& [n, i] : materials) names += (names.empty() ? "" : ", ") + n;
  m.fail("unknown material '" + name + "'; " +
         (names.empty() ? std::string("the file defines no materials") : "defined materials: " + names));
}

Mat3f read_rotation(const JsonValue& r) {
  const Vec3f axis = r.at("axis").vec3();
  if (!(axis.norm() > 0.0f)) r.fail_member("axis", "the rotation axis must not be zero");
  return Transform::rotate(axis, r.at("degrees").real(-1e6, 1e6)).linear;
}

Transform read_transform(const JsonValue& v, bool rigid) {
  Transform xf;
  if (!rigid) {
    if (const auto s = v.find("scale")) {
      Vec3f scale;
      if (s->is_number()) {
        scale = Vec3f::Constant(s->real(1e-6, 1e6));
      } else {
        scale = s->vec3();
        for (int k = 0; k < 3; ++k)
          if (!(std::abs(scale[k]) >= 1e-6f && std::abs(scale[k]) <= 1e6f))
            s->fail("scale factors must have magnitudes in [1e-6, 1e6]");
      }
      xf = Transform::scale(scale);
    }
  }
  if (const auto r = v.find("rotate")) xf = Transform{read_rotation(*r), Vec3f::Zero()} * xf;
  if (const auto t = v.find("translate")) xf = Transform::translate(t->vec3()) * xf;
  return xf;
}

namespace {

// --- camera ---------------------------------------------------------------

using CameraReader = void (*)(const JsonValue& v, CameraParams& cam);

const TypeTable<CameraReader>& camera_types() {
  static const TypeTable<CameraReader> table(
      "camera", {{"pinhole", "a pinhole: everything in focus", [](const JsonValue&, CameraParams&) {}},
                 {"thin_lens", "a thin lens of radius aperture focused at focus_distance: depth of field",
                  [](const JsonValue& v, CameraParams& cam) {
                    cam.aperture_radius = v.at("aperture").real(0.0, 1e6);
                    cam.focus_distance = v.real_or("focus_distance", 0.0f, 0.0, 1e9);
                  }}});
  return table;
}

void read_camera(const JsonValue& v, CameraParams& cam, CameraAnimation& anim) {
  const auto& kind = read_type(v, camera_types());
  // A keyframed camera takes eye and target from its keys only.
  if (!v.has("keyframes")) {
    cam.eye = v.at("eye").vec3();
    cam.target = v.at("target").vec3();
  }
  cam.up = v.vec3_or("up", Vec3f(0, 1, 0));
  cam.fov_degrees = v.real_or("fov", 40.0f, 1e-3, 179.0);
  if (const auto sh = v.find("shutter")) {
    // [open, close], seconds relative to the frame's time; a year either
    // way is far past any exposure and keeps float times exact enough.
    const auto e = sh->elements();
    if (e.size() != 2) sh->fail("a shutter is [open, close], two numbers of seconds relative to the frame's time");
    cam.shutter_open = e[0].real(-3e7, 3e7);
    cam.shutter_close = e[1].real(-3e7, 3e7);
    if (!(cam.shutter_close >= cam.shutter_open)) e[1].fail("the shutter closes before it opens");
  }
  kind.read(v, cam);
  read_camera_animation(v, cam, anim);
  if (anim.type == CameraAnimation::Type::Keyframes) {
    cam.eye = anim.keys.front().eye;
    cam.target = anim.keys.front().target;
  }
}

// --- film -----------------------------------------------------------------

// The filter's own keys; the radius (half width, pixels) defaults to the
// filter's natural support.
// (A function of the type, not a float template parameter: clang 14, which
// builds the sanitizer preset, has no floating-point non-type parameters.)
constexpr float default_filter_radius(FilterType type) {
  return type == FilterType::Box ? 0.5f : type == FilterType::Tent ? 1.0f : 1.5f;
}

template <FilterType type>
void read_filter(const JsonValue& v, FilterParams& f) {
  f.type = type;
  f.radius = v.real_or("radius", default_filter_radius(type), 1e-3, 16.0);
  if (type == FilterType::Gaussian) f.sigma = v.real_or("sigma", 0.5f, 1e-3, 16.0);
}

using FilterReader = void (*)(const JsonValue& v, FilterParams& f);

const TypeTable<FilterReader>& filter_types() {
  static const TypeTable<FilterReader> table(
      "filter", {{"box", "the pixel's square (radius 0.5): no blur, most aliasing", read_filter<FilterType::Box>},
                 {"tent", "a triangle of radius 1", read_filter<FilterType::Tent>},
                 {"gaussian", "a Gaussian of sigma 0.5 cut at radius 1.5 (the default filter)",
                  read_filter<FilterType::Gaussian>}});
  return table;
}

void read_film(const JsonValue& v, RenderJob& job) {
  if (const auto r = v.find("resolution")) {
    const auto e = r->elements();
    if (e.size() != 2) r->fail("expected [width, height]");
    job.settings.width = int(e[0].integer(1, 65536));
    job.settings.height = int(e[1].integer(1, 65536));
  }
  if (const auto f = v.find("filter")) read_type(*f, filter_types()).read(*f, job.filter);
  if (const auto layers = v.find("layers")) {
    // The list is the film's layers beside RGB; without one a film has the
    // variance layer (load_scene), which `pbls diff` needs for its Z-test.
    // "layers": [] turns it off.
    job.settings.variance = false;
    for (const JsonValue& l : layers->elements()) {
      const std::string name = l.string();
      if (name == "variance") job.settings.variance = true;
      else if (name == "albedo") job.settings.albedo = true;
      else if (name == "normal") job.settings.normal = true;
      else if (name == "depth") job.settings.depth = true;
      else l.fail("unknown layer '" + name + "'; valid layers: albedo, normal, depth, variance");
    }
  }
  job.display.view = v.string_or("view", job.display.view);
  if (job.display.view != "Standard" && job.display.view != "Filmic")
    v.fail_member("view", "unknown view '" + job.display.view + "'; valid views: Standard, Filmic");
  job.display.display = v.string_or("display", job.display.display);
  job.display.exposure = v.real_or("exposure", 0.0f, -64.0, 64.0);
}

// --- integrator -------------------------------------------------------------

void read_integrator(const JsonValue& v, RenderJob& job) {
  const auto& kind = read_type(v, integrator_table());
  job.integrator.type = kind.name;
  job.settings.spp = int(v.integer_or("spp", job.settings.spp, 1, 1 << 24));
  job.settings.seed = uint64_t(v.integer_or("seed", 0, 0, LLONG_MAX));
  kind.read.read(v, job.integrator);
}

// --- materials --------------------------------------------------------------

// Constructs with the material's own validation, reported at the material.
template <class M, class P>
MaterialPtr make_checked(const JsonValue& v, const P& params) {
  try {
    return std::make_shared<const M>(params);
  } catch (const Error& e) {
    v.fail(e.what());
  }
}

MaterialPtr read_diffuse(const JsonValue& v, bool /*build*/) {
  DiffuseParams p;
  p.albedo = v.color_or("albedo", p.albedo);
  p.two_sided = v.boolean_or("two_sided", p.two_sided);
  return make_checked<Diffuse>(v, p);
}

MaterialPtr read_dielectric(const JsonValue& v, bool /*build*/) {
  DielectricParams p;
  p.ior = v.real_or("ior", p.ior, 1e-3, 100.0);
  p.transmittance = v.color_or("transmittance", p.transmittance);
  p.roughness = v.real_or("roughness", p.roughness, 0.0, 1.0);
  if (const auto rv = v.find("roughness_v")) p.roughness_v = rv->real(0.0, 1.0);
  // sigma_a per channel in 1 / scene unit (color() checks each is >= 0).
  p.absorption = v.color_or("absorption", p.absorption);
  return make_checked<Dielectric>(v, p);
}

MaterialPtr read_conductor(const JsonValue& v, bool /*build*/) {
  ConductorParams p;
  const auto metal = v.find("metal");
  const auto eta = v.find("eta");
  const auto color = v.find("color");
  if (int(bool(metal)) + int(bool(eta)) + int(bool(color)) > 1)
    v.fail("give one of 'metal', 'eta' and 'k', or 'color'");
  if (metal) {
    try {
      p.ior = conductor_preset(metal->string());
    } catch (const Error& e) {
      metal->fail(e.what());
    }
  } else if (eta) {
    p.ior.eta = eta->color();
    p.ior.k = v.at("k").color();
  } else if (color) {
    p.color = color->color();
  }
  p.roughness = v.real_or("roughness", p.roughness, 0.0, 1.0);
  if (const auto rv = v.find("roughness_v")) p.roughness_v = rv->real(0.0, 1.0);
  p.two_sided = v.boolean_or("two_sided", p.two_sided);
  return make_checked<Conductor>(v, p);
}

MaterialPtr read_plastic(const JsonValue& v, bool build) {
  PlasticParams p;
  p.albedo = v.color_or("albedo", p.albedo);
  p.ior = v.real_or("ior", p.ior, 1e-3, 100.0);
  p.roughness = v.real_or("roughness", p.roughness, 0.0, 1.0);
  p.two_sided = v.boolean_or("two_sided", p.two_sided);
  // Read and validated, never rendered (LoadOptions::build): a rough coat
  // stands in as a smooth one (same type and sidedness, which is all the
  // reader asks of a material; the roughness was range-checked above, the
  // rest the constructor checks), skipping the E(mu) table that was 84% of
  // a validation of scenes/default.json under the fuzz build.
  if (!build) p.roughness = 0.0f;
  return make_checked<Plastic>(v, p);
}

/// build false: the scene is read and validated only (LoadOptions::build).
using MaterialReader = MaterialPtr (*)(const JsonValue& v, bool build);

const TypeTable<MaterialReader>& material_types() {
  static const TypeTable<MaterialReader> table(
      "material", {{"diffuse", "Lambertian reflection of an albedo", read_diffuse},
                   {"dielectric", "glass or water: smooth or rough (GGX) refraction at an ior, absorbing inside",
                    read_dielectric},
                   {"conductor", "metal: GGX microfacets with a measured or given complex ior, or a colour",
                    read_conductor},
                   {"plastic", "a diffuse base under a smooth or rough dielectric coat", read_plastic}});
  return table;
}

// --- lights -----------------------------------------------------------------

template <class L, class P>
LightPtr make_light(const JsonValue& v, const P& params) {
  try {
    return std::make_shared<const L>(params);
  } catch (const Error& e) {
    v.fail(e.what());
  }
}

// Area lights are also geometry: the quad or sphere a BSDF-sampled ray can
// hit, which then reports the light as its emitter.
void read_quad_light(const JsonValue& v, SceneBuilder& b) {
  Scene& scene = *b.job.scene;
  QuadLightParams p;
  p.corner = v.at("corner").vec3();
  p.edge_u = v.at("edge_u").vec3();
  p.edge_v = v.at("edge_v").vec3();
  p.radiance = v.at("radiance").color();
  p.two_sided = v.boolean_or("two_sided", false);
  b.heavy.push_back([&scene, v, p] {
    const int id = scene.add_light(make_light<QuadLight>(v, p));
    scene.add_quad(p.corner, p.edge_u, p.edge_v, -1, id, p.two_sided);
  });
}

void read_sphere_light(const JsonValue& v, SceneBuilder& b) {
  Scene& scene = *b.job.scene;
  SphereLightParams p;
  p.centre = v.at("center").vec3();
  p.radius = v.at("radius").real(1e-9, 1e9);
  p.radiance = v.at("radiance").color();
  p.two_sided = v.boolean_or("two_sided", false);
  b.heavy.push_back([&scene, v, p] {
    const int id = scene.add_light(make_light<SphereLight>(v, p));
    scene.add_sphere(p.centre, p.radius, -1, id);
  });
}

void read_sun(const JsonValue& v, SceneBuilder& b) {
  Scene& scene = *b.job.scene;
  SunLightParams p;
  p.direction = v.at("direction").vec3();
  if (!(p.direction.norm() > 0.0f)) v.fail_member("direction", "the direction must not be zero");
  p.irradiance = v.at("irradiance").color();
  p.angular_radius_deg = v.real_or("angular_radius", 0.2665f, 0.0, 89.0);
  b.heavy.push_back([&scene, v, p] { scene.add_light(make_light<SunLight>(v, p)); });
}

void read_environment(const JsonValue& v, SceneBuilder& b) {
  Scene& scene = *b.job.scene;
  const Spectrum radiance = v.at("radiance").color();
  b.heavy.push_back([&scene, radiance] { scene.add_light(std::make_shared<const ConstantEnvironment>(radiance)); });
}

void read_environment_map(const JsonValue& v, SceneBuilder& b) {
  Scene& scene = *b.job.scene;
  EnvironmentMapParams p;
  p.path = b.resolve_file(v.at("file"));
  p.scale = v.real_or("scale", 1.0f, 0.0, 1e9);
  if (const auto r = v.find("rotate")) p.to_world = read_rotation(*r);
  const JsonValue file = v.at("file");
  b.heavy.push_back([&scene, file, p] { scene.add_light(make_light<EnvironmentMap>(file, p)); });
}

using LightReader = void (*)(const JsonValue& v, SceneBuilder& b);

const TypeTable<LightReader>& light_types() {
  static const TypeTable<LightReader> table(
      "light", {{"quad", "a parallelogram emitting from its front (or both sides)", read_quad_light},
                {"sphere", "a sphere emitting outwards (or both ways)", read_sphere_light},
                {"sun", "a distant disc of given angular radius (0: a delta light)", read_sun},
                {"environment", "the same radiance from every direction", read_environment},
                {"environment_map", "radiance from a lat-long image", read_environment_map}});
  return table;
}

}  // namespace

}  // namespace pbls::render::detail

namespace pbls::render {

// The integrators' own keys; spp and seed are every integrator's.
const TypeTable<IntegratorKind>& integrator_table() {
  static const TypeTable<IntegratorKind> table(
      "integrator",
      {{"path", "unidirectional path tracing with next-event estimation and MIS",
        {[](const JsonValue& v, IntegratorParams& p) {
           p.max_depth = int(v.integer_or("max_depth", p.max_depth, 0, 1024));
           p.rr_depth = int(v.integer_or("rr_depth", p.rr_depth, 1, 1024));
         },
         make_path_tracer}},
       {"normals", "the first hit's shading normal as a colour", {[](const JsonValue&, IntegratorParams&) {},
                                                                  make_normals_integrator}},
       {"depth", "the distance to the first hit as grey", {[](const JsonValue&, IntegratorParams&) {},
                                                          make_depth_integrator}}});
  return table;
}

std::string default_cache_dir() {
  if (const char* d = std::getenv("PBLS_CACHE_DIR")) return d;
  if (const char* x = std::getenv("XDG_CACHE_HOME"); x && *x) return (std::filesystem::path(x) / "pbls").string();
  if (const char* h = std::getenv("HOME"); h && *h) return (std::filesystem::path(h) / ".cache" / "pbls").string();
  return "";
}

std::vector<SceneTypeFamily> scene_types() {
  // Scene files are 3D: the velocity fields that have a 3D form.
  std::vector<TypeInfo> fields;
  for (const auto& e : velocity_field_types().entries())
    if (e.read.d3) fields.push_back({e.name, e.summary});
  return {
      {"camera", "/camera/type", "Camera", detail::camera_types().info()},
      {"camera animation", "/camera/animation/type", "Animated cameras", detail::animation_types().info()},
      {"filter", "/film/filter/type", "Film", detail::filter_types().info()},
      {"integrator", "/integrator/type, or --integrator", "Integrator", integrator_table().info()},
      {"material", "/materials/NAME/type", "Materials", detail::material_types().info()},
      {"light", "/lights/N/type", "Lights", detail::light_types().info()},
      {"shape", "/shapes/N/type", "Shapes", detail::shape_types().info()},
      {"analytic shape", "/shapes/N/shape/type, and each shape of a CSG", "Level sets",
       detail::analytic_shape_types().info()},
      {"operation", "/sequence/simulation/operations/N/type", "Simulations", detail::operation_types().info()},
      {"velocity field", "/sequence/simulation/operations/N/field of an advect", "Simulations",
       std::move(fields)},
  };
}

std::string scene_types_text() {
  std::string text;
  for (const SceneTypeFamily& f : scene_types()) {
    if (!text.empty()) text += "\n";
    text += f.family + " (" + f.key + "; scenes/README.md, " + f.section + "):\n";
    size_t width = 0;
    for (const TypeInfo& t : f.types) width = std::max(width, t.name.size());
    for (const TypeInfo& t : f.types)
      text += "  " + t.name + std::string(width + 2 - t.name.size(), ' ') + t.summary + "\n";
  }
  return text;
}

RenderJob load_scene(const std::string& path, const SceneOverrides& overrides, double time) {
  LoadOptions options;
  options.time = time;
  return load_scene(path, overrides, options);
}

namespace {

// The film must fit in memory before anything is built: a render that fails
// to allocate it would end in std::bad_alloc after the (possibly long) level
// set build, naming nothing. The estimate per pixel is the layers in
// floats (RGB 3, variance 3, albedo 3, normal 3, depth 1) twice over (the
// render's layers and the EXR writer's interleaved copy) plus the display
// image (3 floats) and the PNG's bytes (3).
void check_film_memory(const JsonValue& root, const RenderSettings& s, const SceneOverrides& overrides) {
  const uint64_t floats = 3 + 3 * s.variance + 3 * s.albedo + 3 * s.normal + 1 * s.depth;
  const uint64_t per_pixel = 2 * 4 * floats + 4 * 3 + 3;
  const uint64_t bytes = uint64_t(s.width) * uint64_t(s.height) * per_pixel;
  const std::string size = std::to_string(s.width) + "x" + std::to_string(s.height);
  const std::string detail = std::to_string(per_pixel) + " bytes per pixel for " + std::to_string(floats) +
                             " channels of layers, the EXR's copy and the display image";
  if (overrides.width || overrides.height) {
    check_memory("--resolution " + size + ": the film", bytes, detail);
    return;
  }
  try {
    check_memory("the film of " + size + " pixels", bytes, detail);
  } catch (const Error& e) {
    const auto film = root.find("film");
    const auto r = film ? film->find("resolution") : std::nullopt;
    if (r) r->fail(e.what());
    throw;
  }
}

}  // namespace

RenderJob load_scene(const std::string& path, const SceneOverrides& overrides, const LoadOptions& options) {
  const auto t0 = Clock::now();
  // Shared: a simulated sequence keeps the document (its closures hold
  // values of it) for as long as the simulation runs.
  const auto doc_ptr = std::make_shared<const JsonDocument>(path);
  const JsonDocument& doc = *doc_ptr;
  RenderJob job;
  job.path = path;
  job.name = std::filesystem::path(path).stem().string();
  job.scene = std::make_unique<Scene>(overrides.threads);
  job.build.cache_dir = overrides.cache_dir ? *overrides.cache_dir : default_cache_dir();
  detail::SceneBuilder b{doc, std::filesystem::path(path).parent_path(), options.time, job.build.cache_dir, job, {}, {}, {}, {}, {}};

  const JsonValue root = doc.root();
  if (!root.is_object()) root.fail("a scene file holds one JSON object");
  if (const auto version = root.find("version"); version && version->integer(1, 1000) != 1)
    version->fail("this renderer reads scene format version 1");
  CameraAnimation animation;
  detail::read_camera(root.at("camera"), job.camera, animation);
  // Before any geometry: moving shapes are placed over this interval.
  job.scene->set_shutter(job.camera.shutter_open, job.camera.shutter_close);
  // A render carries its variance layer unless the film's "layers" leave it out.
  job.settings.variance = true;
  if (const auto f = root.find("film")) detail::read_film(*f, job);
  if (const auto i = root.find("integrator")) detail::read_integrator(*i, job);
  if (const auto ms = root.find("materials")) {
    for (const auto& [name, m] : ms->members()) {
      b.materials[name] = job.scene->add_material(detail::read_type(m, detail::material_types()).read(m, options.build));
    }
  }
  if (const auto ls = root.find("lights"))
    for (const JsonValue& l : ls->elements()) detail::read_type(l, detail::light_types()).read(l, b);
  // The shape a fluid draws has no source of its own: know it before the
  // shapes are read (a name, or an index as text).
  if (root.raw().contains("sequence") && root.raw()["sequence"].is_object() &&
      root.raw()["sequence"].contains("fluid") && root.raw()["sequence"]["fluid"].is_object()) {
    const auto& f = root.raw()["sequence"]["fluid"];
    if (f.contains("level_set")) {
      const auto& l = f["level_set"];
      if (l.is_string()) b.fluid_shape = l.get<std::string>();
      else if (l.is_number_unsigned()) b.fluid_shape = "#" + std::to_string(l.get<uint64_t>());
    }
  }
  if (const auto ss = root.find("shapes")) {
    const auto shapes = ss->elements();
    for (size_t k = 0; k < shapes.size(); ++k) detail::read_shape(shapes[k], b, k);
  }
  const JsonValue camera_json = root.at("camera");
  if (const auto seq = root.find("sequence")) {
    job.sequence = detail::read_sequence(*seq, b, job.camera, animation, doc_ptr);
  } else if (animation.type != CameraAnimation::Type::None) {
    camera_json.fail_member(animation.type == CameraAnimation::Type::Turntable ? "animation" : "keyframes",
                            "an animated camera needs a 'sequence' (frames and fps) at the top level");
  }
  doc.check_all_known();

  if (overrides.spp) job.settings.spp = *overrides.spp;
  if (overrides.width) job.settings.width = *overrides.width;
  if (overrides.height) job.settings.height = *overrides.height;
  if (overrides.seed) job.settings.seed = *overrides.seed;
  if (overrides.integrator) job.integrator.type = *overrides.integrator;
  check_film_memory(root, job.settings, overrides);
  // The camera validates itself; report its complaints at the camera, for
  // every frame of a sequence (an orbit may pass through a degenerate view).
  auto check_camera = [&](const CameraParams& params, const std::string& when) {
    try {
      const Camera check(params, job.settings.width, job.settings.height);
      (void)check;
    } catch (const Error& e) {
      camera_json.fail(when + e.what());
    }
  };
  if (job.sequence) {
    for (int k = 0; k < job.sequence->frames; ++k) {
      const double t = job.sequence->time_of(k);
      check_camera(job.sequence->camera_at(t), "at frame " + std::to_string(k) + ": ");
    }
    job.camera = job.sequence->camera_at(options.time);
    b.reuse = options.reuse;
    if (options.simulated && job.sequence->simulation) {
      b.simulated = options.simulated;
      b.simulated_shape = job.sequence->simulation->shape;
    }
  }
  check_camera(job.camera, "");

  if (options.build) {
    for (auto& work : b.heavy) work();
    job.scene->commit();
  }
  job.build.seconds = seconds_since(t0);
  job.build.level_set_points = job.scene->stats().level_set_points;
  return job;
}

}  // namespace pbls::render
