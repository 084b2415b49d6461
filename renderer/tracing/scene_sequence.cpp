// Scene files, part 3: the "sequence" key (frames and their times, the
// simulation of one level set) and the camera's "animation" and
// "keyframes". Everything here is read and checked in the cheap phase: the
// simulation's operations go through pbls::Simulation's own validation
// (against a stand-in level set of a few points), and its complaints are
// reported at the operation's keys.
#include "scene_file_detail.h"

#include "pbls/base/error.h"
#include "pbls/core/sampling.h"
#include "pbls/io/velocity.h"

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstdio>
#include <filesystem>

namespace pbls::render {

namespace {

// Cubic Hermite on [t0, t1] with end tangents m0, m1 (per unit time).
template <class T>
T hermite(const T& p0, const T& m0, const T& p1, const T& m1, double t0, double t1, double t) {
  const double h = t1 - t0, s = (t - t0) / h;
  const double s2 = s * s, s3 = s2 * s;
  const double h00 = 2 * s3 - 3 * s2 + 1, h10 = s3 - 2 * s2 + s, h01 = -2 * s3 + 3 * s2, h11 = s3 - s2;
  return T(p0 * float(h00) + m0 * float(h10 * h) + p1 * float(h01) + m1 * float(h11 * h));
}

// Catmull-Rom tangent at key i for uneven times (one-sided at the ends).
template <class Get>
auto tangent(const std::vector<CameraKeyframe>& k, size_t i, Get get) {
  const size_t a = i == 0 ? 0 : i - 1, b = i + 1 == k.size() ? i : i + 1;
  return decltype(get(k[0]))((get(k[b]) - get(k[a])) * float(1.0 / (k[b].time - k[a].time)));
}

}  // namespace

CameraParams animate_camera(const CameraParams& base, const CameraAnimation& anim, double start, double duration,
                            double t) {
  CameraParams c = base;
  if (anim.type == CameraAnimation::Type::Turntable) {
    const float degrees = float(double(anim.degrees) * (t - start) / duration);
    const Mat3f r = Transform::rotate(anim.axis, degrees).linear;
    c.eye = anim.center + r * (base.eye - anim.center);
    c.target = anim.center + r * (base.target - anim.center);
    c.up = r * base.up;
  } else if (anim.type == CameraAnimation::Type::Keyframes) {
    const auto& k = anim.keys;
    if (t <= k.front().time || k.size() == 1) {
      c.eye = k.front().eye, c.target = k.front().target, c.fov_degrees = k.front().fov_degrees;
    } else if (t >= k.back().time) {
      c.eye = k.back().eye, c.target = k.back().target, c.fov_degrees = k.back().fov_degrees;
    } else {
      size_t i = 0;
      while (k[i + 1].time <= t) ++i;  // k[i].time <= t < k[i + 1].time
      const auto eye = [](const CameraKeyframe& f) { return f.eye; };
      const auto target = [](const CameraKeyframe& f) { return f.target; };
      const auto fov = [](const CameraKeyframe& f) { return Vec3f(f.fov_degrees, 0, 0); };
      // At t = t0 the Hermite basis is exactly (1, 0, 0, 0): the key itself.
      const double t0 = k[i].time, t1 = k[i + 1].time;
      c.eye = hermite(k[i].eye, tangent(k, i, eye), k[i + 1].eye, tangent(k, i + 1, eye), t0, t1, t);
      c.target = hermite(k[i].target, tangent(k, i, target), k[i + 1].target, tangent(k, i + 1, target), t0, t1, t);
      // An overshooting fov is kept inside the valid range.
      const float f = hermite(fov(k[i]), tangent(k, i, fov), fov(k[i + 1]), tangent(k, i + 1, fov), t0, t1, t)[0];
      c.fov_degrees = std::clamp(f, 1e-3f, 179.0f);
    }
  }
  return c;
}

namespace detail {

std::string fingerprint(const std::string& text) {
  uint64_t h = 1469598103934665603ull;
  for (unsigned char c : text) h = (h ^ c) * 1099511628211ull;
  char b[20];
  std::snprintf(b, sizeof b, "%016llx", static_cast<unsigned long long>(h));
  return b;
}

namespace {

void read_turntable(const JsonValue& v, const CameraParams& cam, CameraAnimation& a) {
  a.type = CameraAnimation::Type::Turntable;
  a.center = v.vec3_or("center", cam.target);
  a.axis = v.vec3_or("axis", Vec3f(0, 1, 0));
  if (!(a.axis.norm() > 0.0f)) v.fail_member("axis", "the turntable axis must not be zero");
  a.degrees = v.real_or("degrees", 360.0f, -1e6, 1e6);
}

}  // namespace

const TypeTable<AnimationReader>& animation_types() {
  static const TypeTable<AnimationReader> table(
      "camera animation", {{"turntable", "orbit eye, target and up about an axis over the sequence", read_turntable}});
  return table;
}

void read_camera_animation(const JsonValue& camera, const CameraParams& cam, CameraAnimation& a) {
  const auto anim = camera.find("animation");
  const auto keys = camera.find("keyframes");
  if (anim && keys) camera.fail("give one of 'animation' (a turntable) and 'keyframes'");
  if (anim) {
    read_type(*anim, animation_types()).read(*anim, cam, a);
  } else if (keys) {
    a.type = CameraAnimation::Type::Keyframes;
    const auto list = keys->elements();
    if (list.empty()) keys->fail("a keyframed camera needs at least one keyframe");
    for (size_t i = 0; i < list.size(); ++i) {
      const JsonValue& v = list[i];
      CameraKeyframe k;
      k.time = v.at("time").number(-1e9, 1e9);
      k.eye = v.at("eye").vec3();
      k.target = v.at("target").vec3();
      k.fov_degrees = v.real_or("fov", cam.fov_degrees, 1e-3, 179.0);
      if (i > 0 && !(k.time > a.keys.back().time)) {
        char b[64];
        std::snprintf(b, sizeof b, "%g", a.keys.back().time);
        v.fail_member("time", std::string("keyframe times must increase strictly; the previous key is at ") + b);
      }
      a.keys.push_back(k);
    }
  }
}

namespace {

// A JSON value as pbls::Simulation's parameter text: numbers exactly
// (17 significant digits round-trip a double), strings as they are, arrays
// of numbers comma separated (centres, axes).
std::string parameter_text(const JsonValue& v) {
  auto num = [](const JsonValue& x) {
    char b[40];
    std::snprintf(b, sizeof b, "%.17g", x.number());
    return std::string(b);
  };
  if (v.is_number()) return num(v);
  if (v.is_string()) return v.string();
  if (v.is_array()) {
    std::string s;
    for (const JsonValue& e : v.elements()) {
      if (!s.empty()) s += ',';
      s += num(e);
    }
    return s;
  }
  v.fail("expected a number, a string or an array of numbers");
}

// pbls::Simulation reports "simulation: operation I (kind): message", and
// "parameter 'key'" for a parameter; report it at that key when the
// operation has it, else at the operation.
[[noreturn]] void fail_at_operation(const JsonValue& op, const std::string& what) {
  std::string msg = what;
  if (const size_t p = msg.find("): "); msg.rfind("simulation: operation", 0) == 0 && p != std::string::npos)
    msg = msg.substr(p + 3);
  for (const char* marker : {"unknown parameter '", "parameter '"}) {
    const size_t at = msg.find(marker);
    if (at == std::string::npos) continue;
    const size_t from = at + std::string(marker).size(), to = msg.find('\'', from);
    const std::string key = msg.substr(from, to - from);
    if (op.raw().contains(key)) op.fail_member(key, msg);
  }
  op.fail(msg);
}

// A small ball of points: enough for pbls::Simulation's constructor, which
// needs a non-empty level set but only validates the operations.
LevelSet<3> stand_in() {
  SampleParams<3> sp;
  sp.spacing = 0.5f;
  sp.jitter = 0.0f;
  LevelSetParams lp;
  lp.radius = 1.0f;
  return LevelSet<3>(sample_shape<3>(Sphere<3>(Vec3d::Zero(), 1.0), sp), lp);
}

// A continuous operation goes to pbls::Simulation as text, which reads and
// checks its parameters (read_simulation validates each at its place).
void read_continuous(const JsonValue& op, SceneBuilder& b, SimulationPlan& plan, std::vector<JsonValue>& continuous) {
  OperationSpec spec;
  spec.kind = op.at("type").string();
  for (const auto& [key, value] : op.members()) {
    if (key == "type") continue;
    if (key == "start") spec.start = value.number();
    else if (key == "end") spec.end = value.number();
    else if (key == "file" && value.is_string()) {
      // A velocity file: found as other data files are; a frame pattern
      // ('#'), which names no one file, relative to the scene's folder.
      const std::string f = value.string();
      if (pbls::is_frame_pattern(f)) {
        const std::filesystem::path p(f);
        spec.params[key] = p.is_relative() ? (b.dir / p).string() : f;
      } else {
        spec.params[key] = b.resolve_file(value);
      }
    } else spec.params[key] = parameter_text(value);
  }
  plan.operations.push_back(spec);
  continuous.push_back(op);
}

template <CsgOp csg>
void read_csg_event(const JsonValue& op, SceneBuilder& b, SimulationPlan& plan, std::vector<JsonValue>&) {
  SimulationPlan::CsgEvent e;
  e.op = csg;
  e.at = op.at("at").number(-1e9, 1e9);
  e.operand = read_level_set_source(op.at("level_set"), b);
  plan.events.push_back(e);
}

std::shared_ptr<const SimulationPlan> read_simulation(const JsonValue& v, SceneBuilder& b, const Sequence& seq,
                                                      std::shared_ptr<const JsonDocument> doc) {
  pbls::install_velocity_readers();  // advect's vdb and points fields
  auto plan = std::make_shared<SimulationPlan>();
  plan->doc = std::move(doc);
  // The simulated shape: its index in /shapes, or its name.
  const JsonValue ls = v.at("level_set");
  size_t index = 0;
  if (ls.is_string()) {
    const std::string name = ls.string();
    const auto it = b.shape_names.find(name);
    if (it == b.shape_names.end()) {
      std::string names;
      for (const auto& [n, i] : b.shape_names) names += (names.empty() ? "" : ", ") + n;
      ls.fail("no shape is named '" + name + "'; " +
              (names.empty() ? std::string("no shape has a name") : "named shapes: " + names));
    }
    index = it->second;
  } else {
    index = size_t(ls.integer(0, LLONG_MAX));
  }
  const auto src = b.level_sets.find(index);
  if (src == b.level_sets.end()) {
    std::string valid;
    for (const auto& [i, s] : b.level_sets) valid += (valid.empty() ? "" : ", ") + std::to_string(i);
    ls.fail("shape " + std::to_string(index) + " is not a level set; " +
            (valid.empty() ? std::string("the file has no level set shapes") : "level sets: " + valid));
  }
  plan->shape = index;
  plan->initial = src->second.build;
  // The simulated shape enters by its source keys, not by how it is named.
  nlohmann::json simulation = v.raw();
  simulation.erase("level_set");
  nlohmann::json identity = {{"level_set", src->second.identity},
                             {"simulation", simulation},
                             {"fps", seq.fps},
                             {"start", seq.start},
                             {"steps_per_frame", seq.steps_per_frame}};

  std::vector<JsonValue> continuous;
  for (const JsonValue& op : v.at("operations").elements())
    read_type(op, operation_types()).read(op, b, *plan, continuous);
  // Validate each operation alone, so that the error names its place.
  const LevelSet<3> dummy = stand_in();
  for (size_t k = 0; k < continuous.size(); ++k) {
    try {
      Simulation<3> check(dummy, {plan->operations[k]}, seq.start);
    } catch (const Error& e) {
      fail_at_operation(continuous[k], e.what());
    }
  }
  std::stable_sort(plan->events.begin(), plan->events.end(),
                   [](const SimulationPlan::CsgEvent& a, const SimulationPlan::CsgEvent& c) { return a.at < c.at; });
  plan->key = fingerprint(identity.dump());
  return plan;
}

}  // namespace

// pbls::Simulation's operations (its table, simulation.cpp), then the
// instantaneous CSG events that the sequence applies itself.
const TypeTable<OperationReader>& operation_types() {
  static const TypeTable<OperationReader> table("operation", [] {
    std::vector<TypeTable<OperationReader>::Entry> entries;
    for (const TypeInfo& t : simulation_operation_types()) entries.push_back({t.name, t.summary, read_continuous});
    entries.push_back({"union", "at time at, the union with another level set", read_csg_event<CsgOp::Union>});
    entries.push_back(
        {"intersection", "at time at, the intersection with another level set", read_csg_event<CsgOp::Intersection>});
    entries.push_back({"difference", "at time at, subtract another level set", read_csg_event<CsgOp::Difference>});
    return entries;
  }());
  return table;
}

std::shared_ptr<const Sequence> read_sequence(const JsonValue& v, SceneBuilder& b, const CameraParams& base_camera,
                                              const CameraAnimation& animation,
                                              std::shared_ptr<const JsonDocument> doc) {
  auto seq = std::make_shared<Sequence>();
  seq->frames = int(v.at("frames").integer(1, 1000000));
  // Doubles, not floats: frame times k / fps must not drift (29.97 fps).
  if (const auto fps = v.find("fps")) seq->fps = fps->number(1e-6, 1e6);
  if (const auto start = v.find("start")) seq->start = start->number(-1e9, 1e9);
  seq->steps_per_frame = int(v.integer_or("steps_per_frame", 1, 1, 1000000));
  seq->base_camera = base_camera;
  seq->camera = animation;
  const auto sim = v.find("simulation"), fluid = v.find("fluid");
  if (sim && fluid) v.fail("give one of 'simulation' (a level set's evolution) and 'fluid'");
  if (sim) seq->simulation = read_simulation(*sim, b, *seq, std::move(doc));
  if (fluid) seq->simulation = read_fluid(*fluid, b, *seq, std::move(doc));
  return seq;
}

}  // namespace detail

}  // namespace pbls::render
