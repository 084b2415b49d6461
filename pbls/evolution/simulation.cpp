#include "pbls/evolution/simulation.h"

#include "pbls/base/error.h"
#include "pbls/base/type_table.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <set>
#include <sstream>

namespace pbls {

namespace {

// Reads an operation's parameters, remembering which were read, so that a
// parameter nothing reads is an error rather than silently ignored.
class ParamReader {
 public:
  ParamReader(const OperationSpec& op, size_t index) : op_(op) {
    std::ostringstream os;
    os << "simulation: operation " << index << " (" << op.kind << ")";
    where_ = os.str();
  }
  const std::string& where() const { return where_; }
  [[noreturn]] void fail(const std::string& msg) const { throw Error(where_ + ": " + msg); }

  const std::string* text(const std::string& key) {
    known_.insert(key);
    auto it = op_.params.find(key);
    return it == op_.params.end() ? nullptr : &it->second;
  }
  double parse(const std::string& key, const std::string& s) const {
    errno = 0;
    char* end = nullptr;
    const double v = std::strtod(s.c_str(), &end);
    if (s.empty() || *end != '\0' || errno == ERANGE || !std::isfinite(v))
      fail("parameter '" + key + "' must be a finite number, got '" + s + "'");
    return v;
  }
  double number(const std::string& key, double def, double lo, double hi, bool required = false) {
    const std::string* s = text(key);
    if (!s) {
      if (required) fail("parameter '" + key + "' is required");
      return def;
    }
    const double v = parse(key, *s);
    if (v < lo || v > hi) {
      std::ostringstream os;
      os << "parameter '" << key << "' must be in [" << lo << ", " << hi << "], got " << v;
      fail(os.str());
    }
    return v;
  }
  int integer(const std::string& key, int def, int lo, int hi) {
    const double v = number(key, def, lo, hi);
    if (v != std::floor(v)) fail("parameter '" + key + "' must be an integer, got '" + *text(key) + "'");
    return int(v);
  }
  std::vector<double> numbers(const std::string& key) {
    std::vector<double> out;
    const std::string* s = text(key);
    if (!s) return out;
    std::stringstream ss(*s);
    std::string item;
    while (std::getline(ss, item, ',')) out.push_back(parse(key, item));
    return out;
  }
  // Every parameter given must have been read.
  void finish() const {
    for (const auto& [k, v] : op_.params) {
      if (known_.count(k)) continue;
      std::string valid;
      for (const auto& n : known_) valid += (valid.empty() ? "" : ", ") + n;
      fail("unknown parameter '" + k + "'; valid: " + valid);
    }
  }

 private:
  const OperationSpec& op_;
  std::string where_;
  std::set<std::string> known_;
};

}  // namespace

template <int D>
struct Simulation<D>::Op {
  enum class Kind { Advect, MeanCurvature, NormalMotion } kind = Kind::Advect;
  double start = 0.0, end = 0.0;
  VelocityFieldPtr<D> field;
  AdvectionParams advection;
  double max_dt = 0.0;
  NormalFlowParams flow;
  double speed = 0.0;
  bool active(double t) const { return t >= start && t < end; }
};

namespace {

constexpr double kHuge = 1e30;

template <int D>
using Op = typename Simulation<D>::Op;

template <int D>
void read_advect(ParamReader& rd, Op<D>& op) {
  op.kind = Op<D>::Kind::Advect;
  VelocityFieldSpec fs;
  const std::string* name = rd.text("field");
  if (!name) rd.fail("parameter 'field' is required; valid: " + velocity_field_names<D>());
  fs.name = *name;
  fs.period = rd.number("period", 0.0, 0.0, kHuge);
  fs.center = rd.numbers("center");
  fs.axis = rd.numbers("axis");
  if (const std::string* f = rd.text("file")) fs.file = *f;
  if (const std::string* g = rd.text("grid")) fs.grid = *g;
  fs.fps = rd.number("fps", 0.0, 0.0, kHuge);
  fs.first_frame = rd.integer("first_frame", 0, 0, 1 << 30);
  fs.points_radius = rd.number("points_radius", 0.0, 0.0, kHuge);
  AdvectionParams& ap = op.advection;
  try {
    op.field = make_velocity_field<D>(fs);
    if (const std::string* s = rd.text("integrator")) ap.integrator = parse_integrator(*s);
    if (const std::string* s = rd.text("surface")) ap.surface = parse_surface_mode(*s);
  } catch (const Error& e) {
    rd.fail(e.what());
  }
  ap.spacing = float(rd.number("spacing", 0.0, 0.0, kHuge, true));
  ap.radius = float(rd.number("radius", 0.0, 0.0, kHuge));
  ap.band = float(rd.number("band", 0.0, 0.0, kHuge));
  ap.surface_spacing = float(rd.number("surface_spacing", 0.0, 0.0, kHuge));
  ap.rebuild_interval = rd.integer("rebuild_interval", ap.rebuild_interval, 0, 1 << 30);
  ap.surface_interval = rd.integer("surface_interval", ap.surface_interval, 1, 1 << 30);
  op.max_dt = rd.number("max_dt", 0.0, 0.0, kHuge, true);
  if (!(op.max_dt > 0.0)) rd.fail("parameter 'max_dt' must be positive");
  try {
    ap.validate();
  } catch (const Error& e) {
    rd.fail(e.what());
  }
}

template <int D>
void read_flow(ParamReader& rd, Op<D>& op, bool curvature) {
  op.kind = curvature ? Op<D>::Kind::MeanCurvature : Op<D>::Kind::NormalMotion;
  op.flow.dt = rd.number("dt", 0.0, 0.0, kHuge);
  if (curvature) op.flow.remarch_interval = rd.integer("remarch_interval", op.flow.remarch_interval, 0, 1 << 30);
  if (!curvature) op.speed = rd.number("speed", 0.0, -kHuge, kHuge, true);
}

template <int D>
void read_mean_curvature(ParamReader& rd, Op<D>& op) { read_flow<D>(rd, op, true); }
template <int D>
void read_normal_motion(ParamReader& rd, Op<D>& op) { read_flow<D>(rd, op, false); }

// One reader per dimension for each kind.
struct OperationReaders {
  void (*d2)(ParamReader&, Op<2>&);
  void (*d3)(ParamReader&, Op<3>&);
};

const TypeTable<OperationReaders>& operation_table() {
  static const TypeTable<OperationReaders> table(
      "operation",
      {{"advect", "move the points with a velocity field (the field parameter)",
        {read_advect<2>, read_advect<3>}},
       {"mean_curvature", "mean curvature flow, phi_t = kappa |grad phi|",
        {read_mean_curvature<2>, read_mean_curvature<3>}},
       {"normal_motion", "motion at a constant speed along the normal, phi_t + speed |grad phi| = 0",
        {read_normal_motion<2>, read_normal_motion<3>}}});
  return table;
}

}  // namespace

std::vector<TypeInfo> simulation_operation_types() { return operation_table().info(); }

template <int D>
Simulation<D>::Simulation(LevelSet<D> initial, std::vector<OperationSpec> ops, double t0)
    : current_(std::move(initial)), time_(t0) {
  if (!std::isfinite(t0)) throw Error("simulation: start time must be finite");
  if (current_.empty()) throw Error("simulation: the initial level set is empty");
  for (size_t i = 0; i < ops.size(); ++i) {
    const OperationSpec& spec = ops[i];
    ParamReader rd(spec, i);
    auto op = std::make_unique<Op>();
    if (!(spec.start < spec.end) || std::isnan(spec.start) || std::isinf(spec.start))
      rd.fail("needs a finite start before its end");
    op->start = spec.start;
    op->end = spec.end;
    const auto* kind = operation_table().find(spec.kind);
    if (!kind) rd.fail("unknown operation; valid: " + operation_table().list());
    if constexpr (D == 2) kind->read.d2(rd, *op);
    else kind->read.d3(rd, *op);
    rd.finish();
    ops_.push_back(std::move(op));
  }
}

template <int D>
Simulation<D>::~Simulation() = default;

template <int D>
void Simulation<D>::sync_level_set() {
  if (current_stale_ && advector_) current_ = advector_->level_set();
  current_stale_ = false;
}

template <int D>
void Simulation<D>::step(double dt) {
  if (!(dt > 0.0) || !std::isfinite(dt)) {
    std::ostringstream os;
    os << "simulation: time step must be positive and finite, got " << dt;
    throw Error(os.str());
  }
  const double t0 = time_, t1 = time_ + dt;
  for (const auto& op : ops_) {
    if (!op->active(t0)) continue;
    if (op->kind == Op::Kind::Advect) {
      // The advector carries on from the last step if it is this
      // operation's and nothing else has touched the state since.
      if (!advector_ || advector_op_ != op.get() || advector_->time() != t0) {
        sync_level_set();
        advector_ = std::make_unique<Advector<D>>(current_, op->field, op->advection, t0);
        advector_op_ = op.get();
      }
      advector_->advance_to(t1, op->max_dt);
      current_stale_ = true;
    } else {
      sync_level_set();
      advector_.reset();
      advector_op_ = nullptr;
      if (op->kind == Op::Kind::MeanCurvature) mean_curvature_flow(current_, dt, op->flow);
      else normal_motion(current_, op->speed, dt, op->flow);
    }
  }
  time_ = t1;
}

template <int D>
const LevelSet<D>& Simulation<D>::level_set() {
  sync_level_set();
  return current_;
}

template class Simulation<2>;
template class Simulation<3>;

}  // namespace pbls
