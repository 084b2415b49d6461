// Embree 3 glue: device, geometry, the user-geometry callbacks of spheres
// and level sets, and ray queries. The only translation unit of pbls_render
// that includes Embree's headers. docs/tracing.md sec. 3 lists the pitfalls of
// Embree 3.13.5 that this file works around; each is marked "Embree:".
#include "render/tracing/scene.h"

#include "pbls/base/error.h"

#include <atomic>
#include <embree3/rtcore.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <mutex>

namespace pbls::render {

const char* to_string(GeometryKind k) {
  switch (k) {
    case GeometryKind::Mesh: return "mesh";
    case GeometryKind::Quad: return "quad";
    case GeometryKind::Sphere: return "sphere";
    case GeometryKind::LevelSet: return "level_set";
  }
  return "?";
}

namespace {

// The context handed to rtcIntersect1/rtcOccluded1. Embree passes the same
// pointer to user-geometry callbacks, also inside instances, so extra
// per-query data may follow the RTCIntersectContext it starts with.
struct QueryContext {
  RTCIntersectContext rtc;
  MarchCounters* counters;
  MarchCache cache;  // the last level-set sample along this ray
};

// Motion over the shutter (Scene::set_shutter): ray time u in [0, 1] is the
// instant tau = open + u (close - open), seconds relative to the frame, and
// Embree's time step k of a two-step geometry is u = k (its default time
// range [0, 1]), i.e. tau = open at step 0 and close at step 1.
struct Shutter {
  float open = 0.0f, close = 0.0f;
  float at(float u) const { return open + u * (close - open); }
  float step(unsigned k) const { return k == 0 ? open : close; }
};

struct SphereData {
  Vec3f center = Vec3f::Zero();  // at the frame's time (tau = 0)
  float radius = 1.0f;
  Vec3f velocity = Vec3f::Zero();
  Shutter shutter;
  Vec3f center_at(float tau) const { return center + tau * velocity; }
};

// A level set's user geometry: the bricks, and the instants its points move
// over (LevelSetGeometry::value_at_time).
struct LevelSetUser {
  const LevelSetGeometry* geometry = nullptr;
  Shutter shutter;
  bool moving = false;  // the points carry velocities and some instant is not tau = 0
  bool steps = false;   // two time steps (the shutter is open), else one at open
};

struct Geom {
  GeometryKind kind = GeometryKind::Mesh;
  int material = -1, emitter = -1;
  std::optional<bool> two_sided;  // the shape's own choice; else the material's
  std::shared_ptr<const MeshShading> shading;       // Mesh: per-corner normals and uvs, in world space
  Vec3f normal = Vec3f(0, 0, 1);                    // Quad: front normal
  SphereData sphere;                                // Sphere (its motion too)
  std::shared_ptr<const LevelSetGeometry> level_set;  // LevelSet
  Mat3f normal_matrix = Mat3f::Identity();          // LevelSet: object-to-world normals
  float offset = 0.0f;                              // LevelSet: spawn offset, world units
};

void fill_ray(const Ray& r, RTCRay& out) {
  out.org_x = r.o.x();
  out.org_y = r.o.y();
  out.org_z = r.o.z();
  out.dir_x = r.d.x();
  out.dir_y = r.d.y();
  out.dir_z = r.d.z();
  out.tnear = r.tmin;
  out.tfar = r.tmax;
  out.time = r.time;
  out.mask = 0xFFFFFFFFu;  // Embree: masks are enabled; mask 0 hits nothing
  out.id = 0;
  out.flags = 0;
}

// --- spheres -------------------------------------------------------------

void sphere_bounds(const RTCBoundsFunctionArguments* args) {
  const auto* s = static_cast<const SphereData*>(args->geometryUserPtr);
  // Embree interpolates the bounds of the two time steps linearly, which
  // encloses a sphere whose centre moves linearly exactly.
  const Vec3f c = s->center_at(s->shutter.step(args->timeStep));
  const float pad = 1e-6f * (c.cwiseAbs().maxCoeff() + s->radius);
  RTCBounds* b = args->bounds_o;
  b->lower_x = c.x() - s->radius - pad;
  b->lower_y = c.y() - s->radius - pad;
  b->lower_z = c.z() - s->radius - pad;
  b->upper_x = c.x() + s->radius + pad;
  b->upper_y = c.y() + s->radius + pad;
  b->upper_z = c.z() + s->radius + pad;
}

// Roots of |o + t d - c| = r. The discriminant is formed from the distance
// of the centre to the ray's line, which loses no digits when the sphere is
// small and far away (Haines et al. 2019, "Precision Improvements for
// Ray/Sphere Intersection", Ray Tracing Gems ch. 7); the roots use the
// cancellation-free pair q / a and c / q.
bool sphere_roots(const SphereData& s, const Vec3f& o, const Vec3f& d, float* t0, float* t1) {
  const Vec3f f = o - s.center;
  const float a = d.squaredNorm();
  if (!(a > 0.0f)) return false;
  const float b = f.dot(d);  // half of the usual b
  const Vec3f l = f - (b / a) * d;
  const float disc = a * (s.radius * s.radius - l.squaredNorm());
  if (disc < 0.0f) return false;
  const float c = f.squaredNorm() - s.radius * s.radius;
  const float q = -b - std::copysign(std::sqrt(disc), b);
  float r0 = q / a, r1 = q != 0.0f ? c / q : -r0;
  if (r0 > r1) std::swap(r0, r1);
  *t0 = r0;
  *t1 = r1;
  return true;
}

template <bool Occlusion, class Args>
void sphere_query(const Args* args) {
  const auto* moving = static_cast<const SphereData*>(args->geometryUserPtr);
  SphereData at_time = *moving;
  const SphereData* s = moving;
  RTCRayN* ray;
  RTCHitN* hit = nullptr;
  if constexpr (Occlusion) {
    ray = args->ray;
  } else {
    ray = RTCRayHitN_RayN(args->rayhit, args->N);
    hit = RTCRayHitN_HitN(args->rayhit, args->N);
  }
  const unsigned N = args->N;
  for (unsigned i = 0; i < N; ++i) {
    if (args->valid[i] != -1) continue;
    const Vec3f o(RTCRayN_org_x(ray, N, i), RTCRayN_org_y(ray, N, i), RTCRayN_org_z(ray, N, i));
    const Vec3f d(RTCRayN_dir_x(ray, N, i), RTCRayN_dir_y(ray, N, i), RTCRayN_dir_z(ray, N, i));
    const float tnear = RTCRayN_tnear(ray, N, i);
    float& tfar = RTCRayN_tfar(ray, N, i);
    if (moving->velocity != Vec3f::Zero()) {
      at_time.center = moving->center_at(moving->shutter.at(RTCRayN_time(ray, N, i)));
      s = &at_time;
    }
    float t0, t1;
    if (!sphere_roots(*s, o, d, &t0, &t1)) continue;
    const float t = (t0 > tnear && t0 < tfar) ? t0 : ((t1 > tnear && t1 < tfar) ? t1 : kInf);
    if (!(t < kInf)) continue;
    if constexpr (Occlusion) {
      tfar = -kInf;  // Embree: the occlusion callback reports a hit this way
    } else {
      tfar = t;
      const Vec3f n = (o + t * d - s->center) / s->radius;
      RTCHitN_Ng_x(hit, N, i) = n.x();
      RTCHitN_Ng_y(hit, N, i) = n.y();
      RTCHitN_Ng_z(hit, N, i) = n.z();
      RTCHitN_u(hit, N, i) = 0.0f;
      RTCHitN_v(hit, N, i) = 0.0f;
      RTCHitN_primID(hit, N, i) = args->primID;
      RTCHitN_geomID(hit, N, i) = args->geomID;
      RTCHitN_instID(hit, N, i, 0) = args->context->instID[0];  // Embree: not filled in for us
    }
  }
}

void sphere_intersect(const RTCIntersectFunctionNArguments* args) { sphere_query<false>(args); }
void sphere_occluded(const RTCOccludedFunctionNArguments* args) { sphere_query<true>(args); }

// --- level sets ------------------------------------------------------------

void level_set_bounds(const RTCBoundsFunctionArguments* args) {
  // Embree: the userPtr of rtcSetGeometryBoundsFunction is not passed here;
  // geometryUserPtr (rtcSetGeometryUserData) is.
  const auto* u = static_cast<const LevelSetUser*>(args->geometryUserPtr);
  // Moving points: the brick moved by the velocities' range at the time
  // step's instant; Embree's linear interpolation of the two steps' boxes
  // holds the instants between (LevelSetGeometry::brick_box_at).
  const Box<3> b = !u->moving ? u->geometry->brick_bounds(args->primID)
                              : u->geometry->brick_bounds_at(args->primID, u->steps ? u->shutter.step(args->timeStep)
                                                                                    : u->shutter.open);
  RTCBounds* o = args->bounds_o;
  o->lower_x = b.lo.x();
  o->lower_y = b.lo.y();
  o->lower_z = b.lo.z();
  o->upper_x = b.hi.x();
  o->upper_y = b.hi.y();
  o->upper_z = b.hi.z();
}

template <bool Occlusion, class Args>
void level_set_query(const Args* args) {
  const auto* user = static_cast<const LevelSetUser*>(args->geometryUserPtr);
  const LevelSetGeometry* g = user->geometry;
  // Embree hands back the context we passed in, so it may be written.
  QueryContext* ctx = reinterpret_cast<QueryContext*>(args->context);
  MarchCounters* counters = ctx->counters;
  RTCRayN* ray;
  RTCHitN* hit = nullptr;
  if constexpr (Occlusion) {
    ray = args->ray;
  } else {
    ray = RTCRayHitN_RayN(args->rayhit, args->N);
    hit = RTCRayHitN_HitN(args->rayhit, args->N);
  }
  const unsigned N = args->N;
  for (unsigned i = 0; i < N; ++i) {
    if (args->valid[i] != -1) continue;
    // Embree: the ray arrives whole, with the current tfar, and bricks come
    // in no particular order; intersect_brick clips to the brick and
    // accepts only tnear < t < tfar, so the closest hit wins in the end.
    const Vec3f o(RTCRayN_org_x(ray, N, i), RTCRayN_org_y(ray, N, i), RTCRayN_org_z(ray, N, i));
    const Vec3f d(RTCRayN_dir_x(ray, N, i), RTCRayN_dir_y(ray, N, i), RTCRayN_dir_z(ray, N, i));
    const float tnear = RTCRayN_tnear(ray, N, i);
    float& tfar = RTCRayN_tfar(ray, N, i);
    float t;
    // tau = 0 (no velocities, or the frame's own instant) is the static
    // Dolbow interpolant, marched as ever; other instants march phi(x, tau).
    const float tau = user->moving ? user->shutter.at(RTCRayN_time(ray, N, i)) : 0.0f;
    const bool incoherent = (ctx->rtc.flags & RTC_INTERSECT_CONTEXT_FLAG_COHERENT) == 0;
    Vec3f n_march;
    bool has_n = false;
    if (tau == 0.0f) {
      if (!g->intersect_brick(args->primID, o, d, tnear, tfar, &t, counters, N == 1 ? &ctx->cache : nullptr,
                              incoherent, Occlusion ? nullptr : &n_march, &has_n))
        continue;
    } else if (!g->intersect_brick_at(args->primID, tau, o, d, tnear, tfar, &t, counters)) {
      continue;
    }
    if constexpr (Occlusion) {
      tfar = -kInf;
    } else {
      tfar = t;
      const Vec3f n = has_n ? n_march
                      : tau == 0.0f ? g->normal_in_brick(args->primID, o + t * d, -d.normalized(), counters, incoherent)
                                    : g->normal_at_time(o + t * d, tau, -d.normalized());
      RTCHitN_Ng_x(hit, N, i) = n.x();
      RTCHitN_Ng_y(hit, N, i) = n.y();
      RTCHitN_Ng_z(hit, N, i) = n.z();
      RTCHitN_u(hit, N, i) = 0.0f;
      RTCHitN_v(hit, N, i) = 0.0f;
      RTCHitN_primID(hit, N, i) = args->primID;
      RTCHitN_geomID(hit, N, i) = args->geomID;
      RTCHitN_instID(hit, N, i, 0) = args->context->instID[0];
    }
  }
}

void level_set_intersect(const RTCIntersectFunctionNArguments* args) { level_set_query<false>(args); }
void level_set_occluded(const RTCOccludedFunctionNArguments* args) { level_set_query<true>(args); }

// Waechter and Binder 2019 (Ray Tracing Gems ch. 6): move p off the surface
// along n by a fixed number of float steps, or by a fixed distance near the
// origin where float steps are tiny.
Vec3f offset_origin(const Vec3f& p, const Vec3f& n) {
  constexpr float kOrigin = 1.0f / 32.0f, kFloatScale = 1.0f / 65536.0f, kIntScale = 256.0f;
  Vec3f out;
  for (int k = 0; k < 3; ++k) {
    const int of = int(kIntScale * n[k]);
    const float moved = std::bit_cast<float>(std::bit_cast<int32_t>(p[k]) + (p[k] < 0.0f ? -of : of));
    out[k] = std::abs(p[k]) < kOrigin ? p[k] + kFloatScale * n[k] : moved;
  }
  return out;
}

}  // namespace

struct Scene::Impl {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  std::vector<Geom> geoms;
  std::vector<std::unique_ptr<SphereData>> sphere_data;  // stable addresses for Embree
  std::vector<std::unique_ptr<LevelSetUser>> level_set_users;
  Shutter shutter;
  std::map<const LevelSetGeometry*, RTCScene> level_set_scenes;
  std::mutex error_mutex;
  std::string errors;
  bool committed = false;

  // Bytes Embree holds on this device (its memory monitor: allocations
  // positive, frees negative; called from Embree's build threads).
  std::atomic<int64_t> embree_bytes{0};
  static bool on_memory(void* user, ssize_t bytes, bool /*post*/) {
    static_cast<Impl*>(user)->embree_bytes.fetch_add(int64_t(bytes), std::memory_order_relaxed);
    return true;
  }

  static void on_error(void* user, RTCError code, const char* str) {
    auto* self = static_cast<Impl*>(user);
    std::lock_guard<std::mutex> lock(self->error_mutex);
    if (!self->errors.empty()) self->errors += "; ";
    self->errors += std::string(str ? str : "unknown error") + " (code " + std::to_string(int(code)) + ")";
  }
  // Embree: errors come through a C callback, which must not throw; they
  // are collected there and thrown here, after the call that raised them.
  void check(const char* what) {
    std::string e;
    {
      std::lock_guard<std::mutex> lock(error_mutex);
      e.swap(errors);
    }
    const RTCError code = rtcGetDeviceError(device);
    if (e.empty() && code != RTC_ERROR_NONE) e = "error code " + std::to_string(int(code));
    if (!e.empty()) throw Error(std::string("Embree: ") + what + ": " + e);
  }
  uint32_t attach(RTCGeometry g, Geom info, const char* what) {
    const uint32_t id = uint32_t(geoms.size());
    rtcCommitGeometry(g);
    rtcAttachGeometryByID(scene, g, id);
    rtcReleaseGeometry(g);
    check(what);
    geoms.push_back(std::move(info));
    committed = false;
    return id;
  }
};

Scene::Scene(int threads) : impl_(std::make_unique<Impl>()) {
  const std::string config = threads > 0 ? "threads=" + std::to_string(threads) : "";
  impl_->device = rtcNewDevice(config.c_str());
  if (!impl_->device)
    throw Error("Embree: cannot create a device (error code " + std::to_string(int(rtcGetDeviceError(nullptr))) +
                ")");
  rtcSetDeviceErrorFunction(impl_->device, &Impl::on_error, impl_.get());
  rtcSetDeviceMemoryMonitorFunction(impl_->device, &Impl::on_memory, impl_.get());
  impl_->scene = rtcNewScene(impl_->device);
  rtcSetSceneBuildQuality(impl_->scene, RTC_BUILD_QUALITY_HIGH);
  // Watertight triangle and quad edges; user geometry ignores the flag.
  rtcSetSceneFlags(impl_->scene, RTC_SCENE_FLAG_ROBUST);
  impl_->check("creating the scene");
}

Scene::~Scene() {
  for (auto& [ptr, s] : impl_->level_set_scenes) rtcReleaseScene(s);
  if (impl_->scene) rtcReleaseScene(impl_->scene);
  if (impl_->device) rtcReleaseDevice(impl_->device);
}

void Scene::set_shutter(float open, float close) {
  if (!std::isfinite(open) || !std::isfinite(close) || !(close >= open))
    throw Error("scene: a shutter needs finite open <= close");
  if (geometry_added_) throw Error("scene: the shutter must be set before geometry is added");
  shutter_[0] = open;
  shutter_[1] = close;
  impl_->shutter = Shutter{open, close};
}

bool Scene::moves(const Vec3f& velocity, int emitter, const char* what) {
  geometry_added_ = true;
  if (!velocity.allFinite()) throw Error(std::string("scene: a ") + what + "'s velocity must be finite");
  if (velocity == Vec3f::Zero()) return false;
  if (emitter >= 0) throw Error(std::string("scene: an emitting ") + what + " cannot move (lights have no time)");
  const bool open = shutter_[1] > shutter_[0];
  has_motion_ = has_motion_ || open;
  return open;
}

int Scene::add_material(MaterialPtr material) {
  if (!material) throw Error("scene: null material");
  materials_.push_back(std::move(material));
  return int(materials_.size()) - 1;
}

int Scene::add_light(LightPtr light) {
  if (!light) throw Error("scene: null light");
  lights_.push_back(std::move(light));
  return int(lights_.size()) - 1;
}

uint32_t Scene::add_mesh(const TriangleMesh& mesh, const Transform& object_to_world, int material, int emitter,
                         std::optional<bool> two_sided, const MeshShading* shading, const Vec3f& velocity) {
  if (mesh.faces.empty()) throw Error("scene: a mesh needs triangles");
  check_two_sided(material, two_sided);
  // Two time steps (vertices at open and close) when it moves while the
  // shutter is open; one, placed at open, otherwise.
  const bool moving = moves(velocity, emitter, "mesh");
  const unsigned steps = moving ? 2u : 1u;
  for (const Face& f : mesh.faces)
    for (uint32_t i : f)
      if (i >= mesh.vertices.size()) throw Error("scene: a mesh index is out of range");
  const size_t corners = 3 * mesh.num_faces();
  if (shading && ((!shading->normals.empty() && shading->normals.size() != corners) ||
                  (!shading->uvs.empty() && shading->uvs.size() != corners)))
    throw Error("scene: a mesh's shading attributes need one entry per face corner");
  const Transform& xf = object_to_world;
  const bool identity = xf.is_identity();
  // A mirroring transform turns counter-clockwise triangles clockwise:
  // corners 1 and 2 trade places, in the index buffer and in the shading.
  const bool mirror = xf.linear.determinant() < 0.0f;
  const int c1 = mirror ? 2 : 1, c2 = mirror ? 1 : 2;
  RTCGeometry g = rtcNewGeometry(impl_->device, RTC_GEOMETRY_TYPE_TRIANGLE);
  rtcSetGeometryTimeStepCount(g, steps);
  float* v[2] = {nullptr, nullptr};
  for (unsigned k = 0; k < steps; ++k)
    v[k] = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, k, RTC_FORMAT_FLOAT3,
                                                       3 * sizeof(float), mesh.num_vertices()));
  auto* idx = static_cast<uint32_t*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                             3 * sizeof(uint32_t), mesh.num_faces()));
  impl_->check("allocating a triangle mesh");
  const bool displaced = velocity != Vec3f::Zero();
  for (size_t i = 0; i < mesh.num_vertices(); ++i) {
    const Vec3f p = mesh.vertices[i].cast<float>();
    const Vec3f q = identity ? p : xf.point(p);
    for (unsigned s = 0; s < steps; ++s) {
      const Vec3f qs = displaced ? Vec3f(q + impl_->shutter.step(s) * velocity) : q;
      for (int k = 0; k < 3; ++k) v[s][3 * i + size_t(k)] = qs[k];
    }
  }
  for (size_t f = 0; f < mesh.num_faces(); ++f) {
    idx[3 * f] = mesh.faces[f][0];
    idx[3 * f + 1] = mesh.faces[f][size_t(c1)];
    idx[3 * f + 2] = mesh.faces[f][size_t(c2)];
  }
  Geom info;
  info.kind = GeometryKind::Mesh;
  info.material = material;
  info.emitter = emitter;
  info.two_sided = two_sided;
  if (shading && (!shading->normals.empty() || !shading->uvs.empty())) {
    auto world = std::make_shared<MeshShading>();
    const Mat3f nm = xf.linear.inverse().transpose();
    auto reorder = [&](const auto& in, auto& out, auto&& map) {
      if (in.empty()) return;
      out.reserve(in.size());
      for (size_t f = 0; f < mesh.num_faces(); ++f)
        for (int k : {0, c1, c2}) out.push_back(map(in[3 * f + size_t(k)]));
    };
    reorder(shading->normals, world->normals,
            [&](const Vec3f& n) { return identity ? n : Vec3f((nm * n).normalized()); });
    reorder(shading->uvs, world->uvs, [](const Vec2f& uv) { return uv; });
    info.shading = std::move(world);
  }
  stats_.triangles += mesh.num_faces();
  return impl_->attach(g, std::move(info), "adding a triangle mesh");
}

uint32_t Scene::add_quad(const Vec3f& corner, const Vec3f& edge_u, const Vec3f& edge_v, int material, int emitter,
                         std::optional<bool> two_sided) {
  const Vec3f n = edge_u.cross(edge_v);
  check_two_sided(material, two_sided);
  if (!(n.norm() > 0.0f) || !corner.allFinite() || !n.allFinite()) throw Error("scene: degenerate quad");
  geometry_added_ = true;
  RTCGeometry g = rtcNewGeometry(impl_->device, RTC_GEOMETRY_TYPE_QUAD);
  auto* v = static_cast<float*>(
      rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), 4));
  auto* idx = static_cast<uint32_t*>(
      rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT4, 4 * sizeof(uint32_t), 1));
  impl_->check("allocating a quad");
  const Vec3f p[4] = {corner, corner + edge_u, corner + edge_u + edge_v, corner + edge_v};
  for (int i = 0; i < 4; ++i)
    for (int k = 0; k < 3; ++k) v[3 * i + k] = p[i][k];
  for (uint32_t i = 0; i < 4; ++i) idx[i] = i;
  Geom info;
  info.kind = GeometryKind::Quad;
  info.material = material;
  info.emitter = emitter;
  info.two_sided = two_sided;
  info.normal = n.normalized();
  return impl_->attach(g, std::move(info), "adding a quad");
}

uint32_t Scene::add_sphere(const Vec3f& center, float radius, int material, int emitter, const Vec3f& velocity) {
  if (!(radius > 0.0f) || !std::isfinite(radius) || !center.allFinite())
    throw Error("scene: a sphere needs a finite centre and a positive radius");
  const bool moving = moves(velocity, emitter, "sphere");
  SphereData data{center, radius, Vec3f::Zero(), impl_->shutter};
  if (moving) data.velocity = velocity;
  else data.center = center + impl_->shutter.open * velocity;  // a still at the shutter's instant
  impl_->sphere_data.push_back(std::make_unique<SphereData>(data));
  RTCGeometry g = rtcNewGeometry(impl_->device, RTC_GEOMETRY_TYPE_USER);
  rtcSetGeometryTimeStepCount(g, moving ? 2u : 1u);
  rtcSetGeometryUserPrimitiveCount(g, 1);
  rtcSetGeometryUserData(g, impl_->sphere_data.back().get());
  rtcSetGeometryBoundsFunction(g, sphere_bounds, nullptr);
  rtcSetGeometryIntersectFunction(g, sphere_intersect);
  rtcSetGeometryOccludedFunction(g, sphere_occluded);
  Geom info;
  info.kind = GeometryKind::Sphere;
  info.material = material;
  info.emitter = emitter;
  info.sphere = data;
  return impl_->attach(g, std::move(info), "adding a sphere");
}

uint32_t Scene::add_level_set(std::shared_ptr<const LevelSetGeometry> geometry, const Transform& object_to_world,
                              int material, int emitter, const Vec3f& velocity) {
  if (!geometry) throw Error("scene: null level-set geometry");
  const bool moving = moves(velocity, emitter, "level set");
  if (geometry->has_velocity()) {
    if (emitter >= 0) throw Error("scene: an emitting level set cannot move (lights have no time)");
    geometry_added_ = true;
    has_motion_ = has_motion_ || shutter_[1] > shutter_[0];
  }
  const float det = object_to_world.linear.determinant();
  if (!std::isfinite(det) || std::abs(det) < 1e-12f || !object_to_world.translation.allFinite())
    throw Error("scene: a level set's transform must be finite and invertible");
  if (geometry->num_bricks() == 0) throw Error("scene: the level set's zero set is empty (no brick holds a sign change)");
  RTCScene& child = impl_->level_set_scenes[geometry.get()];
  if (!child) {
    // Embree's BVH over the bricks (and its geometry object) is part of
    // what the level set keeps: what the device allocated from here to the
    // child's commit.
    const int64_t embree_before = impl_->embree_bytes.load();
    child = rtcNewScene(impl_->device);
    rtcSetSceneBuildQuality(child, RTC_BUILD_QUALITY_HIGH);
    auto user = std::make_unique<LevelSetUser>();
    user->geometry = geometry.get();
    user->shutter = impl_->shutter;
    user->moving = geometry->has_velocity() && (impl_->shutter.open != 0.0f || impl_->shutter.close != 0.0f);
    user->steps = user->moving && impl_->shutter.close > impl_->shutter.open;
    RTCGeometry g = rtcNewGeometry(impl_->device, RTC_GEOMETRY_TYPE_USER);
    rtcSetGeometryTimeStepCount(g, user->steps ? 2u : 1u);
    rtcSetGeometryUserPrimitiveCount(g, unsigned(geometry->num_bricks()));
    rtcSetGeometryUserData(g, user.get());
    impl_->level_set_users.push_back(std::move(user));
    rtcSetGeometryBoundsFunction(g, level_set_bounds, nullptr);
    rtcSetGeometryIntersectFunction(g, level_set_intersect);
    rtcSetGeometryOccludedFunction(g, level_set_occluded);
    rtcCommitGeometry(g);
    rtcAttachGeometry(child, g);
    rtcReleaseGeometry(g);
    rtcCommitScene(child);
    impl_->check("building a level set's bricks");
    stats_.level_sets += 1;
    stats_.level_set_points += geometry->level_set().size();
    stats_.bricks += geometry->num_bricks();
    const size_t bvh = size_t(std::max<int64_t>(0, impl_->embree_bytes.load() - embree_before));
    stats_.level_set_bvh_bytes += bvh;
    stats_.level_set_bytes += geometry->level_set().memory_bytes() + geometry->memory_bytes() + bvh;
    stats_.level_set_build_seconds += geometry->build_seconds();
  }
  RTCGeometry inst = rtcNewGeometry(impl_->device, RTC_GEOMETRY_TYPE_INSTANCE);
  rtcSetGeometryInstancedScene(inst, child);
  // A rigid velocity moves the instance: two transforms, at open and close,
  // which Embree interpolates linearly (exact for a translation).
  const unsigned steps = moving ? 2u : 1u;
  rtcSetGeometryTimeStepCount(inst, steps);
  for (unsigned k = 0; k < steps; ++k) {
    float xfm[12];  // 3x4 column major
    for (int c = 0; c < 3; ++c)
      for (int r = 0; r < 3; ++r) xfm[3 * c + r] = object_to_world.linear(r, c);
    const Vec3f tr = object_to_world.translation + impl_->shutter.step(k) * velocity;
    for (int r = 0; r < 3; ++r) xfm[9 + r] = tr[r];
    rtcSetGeometryTransform(inst, k, RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR, xfm);
  }
  Geom info;
  info.kind = GeometryKind::LevelSet;
  info.material = material;
  info.emitter = emitter;
  info.level_set = geometry;
  info.normal_matrix = object_to_world.linear.inverse().transpose();
  // Four secant tolerances: a hit lies within one of the zero set, so the
  // new origin is at least three away on the side the ray goes (the
  // Frobenius norm bounds how far the transform stretches object lengths).
  const float stretch = object_to_world.linear.norm();
  info.offset = 4.0f * geometry->tolerance() * stretch;
  return impl_->attach(inst, std::move(info), "adding a level-set instance");
}

void Scene::commit() {
  rtcCommitScene(impl_->scene);
  impl_->check("building the BVH");
  impl_->committed = true;
}

GeometryKind Scene::kind(uint32_t geom_id) const {
  if (geom_id >= impl_->geoms.size()) throw Error("scene: no geometry " + std::to_string(geom_id));
  return impl_->geoms[geom_id].kind;
}

bool Scene::two_sided(uint32_t geom_id) const {
  if (geom_id >= impl_->geoms.size()) throw Error("scene: no geometry " + std::to_string(geom_id));
  const Geom& g = impl_->geoms[geom_id];
  if (g.two_sided) return *g.two_sided;
  return g.material >= 0 && size_t(g.material) < materials_.size() && materials_[size_t(g.material)]->two_sided();
}

void Scene::check_two_sided(int material, std::optional<bool> two_sided) const {
  if (two_sided.value_or(false) && material >= 0 && size_t(material) < materials_.size() &&
      materials_[size_t(material)]->has_interior())
    throw Error("scene: a " + materials_[size_t(material)]->type() +
                " has an inside and an outside and cannot be two_sided");
}

Box<3> Scene::bounds() const {
  Box<3> b;
  if (!impl_->committed || impl_->geoms.empty()) return b;
  RTCBounds rb;
  rtcGetSceneBounds(impl_->scene, &rb);
  b.lo = Vec3f(rb.lower_x, rb.lower_y, rb.lower_z);
  b.hi = Vec3f(rb.upper_x, rb.upper_y, rb.upper_z);
  return b;
}

bool Scene::intersect(const Ray& ray, SurfaceHit* hit, MarchCounters* counters, bool coherent) const {
  QueryContext ctx;
  rtcInitIntersectContext(&ctx.rtc);
  // Embree's hint, which the level-set callback reads too (LevelSetGeometry::intersect_brick).
  if (coherent) ctx.rtc.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  ctx.counters = counters;
  RTCRayHit rh;
  fill_ray(ray, rh.ray);
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;  // Embree: not reset by rtcIntersect1
  rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(impl_->scene, &ctx.rtc, &rh);
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return false;
  const uint32_t id = rh.hit.instID[0] != RTC_INVALID_GEOMETRY_ID ? rh.hit.instID[0] : rh.hit.geomID;
  const Geom& g = impl_->geoms[id];
  SurfaceHit& h = *hit;
  h.t = rh.ray.tfar;
  h.p = ray.at(h.t);
  h.uv = Vec2f(rh.hit.u, rh.hit.v);
  h.geom_id = id;
  h.prim_id = rh.hit.primID;
  h.material = g.material;
  h.emitter = g.emitter;
  const Vec3f ng_raw(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z);
  switch (g.kind) {
    case GeometryKind::Mesh: {
      h.ng = ng_raw.normalized();
      h.ns = h.ng;
      if (g.shading) {
        const size_t c = 3 * size_t(h.prim_id);  // the hit triangle's first corner
        const float u = rh.hit.u, v = rh.hit.v, w = 1.0f - u - v;
        if (const auto& ns = g.shading->normals; !ns.empty()) {
          const Vec3f n = w * ns[c] + u * ns[c + 1] + v * ns[c + 2];
          const float len = n.norm();
          if (len > 0.0f) h.ns = n / len;
          // The file's normals say where outside is; the winding may not.
          if (h.ng.dot(h.ns) < 0.0f) h.ng = -h.ng;
        }
        if (const auto& uvs = g.shading->uvs; !uvs.empty()) h.uv = w * uvs[c] + u * uvs[c + 1] + v * uvs[c + 2];
      }
      break;
    }
    case GeometryKind::Quad:
      h.ng = h.ns = g.normal;
      break;
    case GeometryKind::Sphere:
      h.ng = h.ns = ((h.p - g.sphere.center_at(g.sphere.shutter.at(ray.time))) / g.sphere.radius).normalized();
      break;
    case GeometryKind::LevelSet: {
      // The callback wrote the object-space Dolbow normal.
      const Vec3f n = g.normal_matrix * ng_raw;
      const float len = n.norm();
      h.ng = h.ns = len > 0.0f ? Vec3f(n / len) : Vec3f(-ray.d.normalized());
      break;
    }
  }
  return true;
}

bool Scene::occluded(const Ray& ray, MarchCounters* counters) const {
  QueryContext ctx;
  rtcInitIntersectContext(&ctx.rtc);
  ctx.counters = counters;
  RTCRay r;
  fill_ray(ray, r);
  rtcOccluded1(impl_->scene, &ctx.rtc, &r);
  return r.tfar == -kInf;
}

Ray Scene::spawn_ray(const SurfaceHit& hit, const Vec3f& w) const {
  const Geom& g = impl_->geoms[hit.geom_id];
  const Vec3f n = w.dot(hit.ng) >= 0.0f ? hit.ng : Vec3f(-hit.ng);
  Vec3f o = offset_origin(hit.p, n);
  if (g.kind == GeometryKind::LevelSet) o = offset_origin(hit.p + g.offset * n, n);
  Ray r;
  r.o = o;
  r.d = w;
  r.tmin = 0.0f;
  r.tmax = kInf;
  return r;
}

Ray Scene::spawn_ray_to(const SurfaceHit& hit, const Vec3f& target) const {
  const Vec3f to = target - hit.p;
  Ray r = spawn_ray(hit, to.normalized());
  const Vec3f d = target - r.o;
  const float dist = d.norm();
  r.d = d / dist;
  // Stop a relative 1e-4 short, so a light's own surface is not a blocker.
  r.tmax = dist * (1.0f - 1e-4f);
  return r;
}

}  // namespace pbls::render
