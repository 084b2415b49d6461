// Scene files, part 4: /sequence/fluid, a particle fluid (pbls/fluids/
// fluid_solver.h) whose free surface (pbls/evolution/fluid_surface.h) is
// drawn as the level set shape that `level_set` names. Every key is read
// and checked here, in the cheap phase; the initial particles are sampled
// here too when every region and obstacle is analytic (a few lattice
// sweeps), so that fluid outside the domain or buried in an obstacle is
// reported before anything is written. Level-set regions and obstacles are
// built (fitted) when the simulation starts, and checked then.
#include "scene_file_detail.h"

#include "pbls/base/error.h"
#include "pbls/base/format.h"
#include "pbls/evolution/csg.h"

#include <climits>
#include <cmath>

namespace pbls::render::detail {

bool is_fluid_shape(const JsonValue& v, const SceneBuilder& b, size_t index) {
  if (b.fluid_shape.empty()) return false;
  if (b.fluid_shape[0] == '#') return b.fluid_shape == "#" + std::to_string(index);
  return v.raw().contains("name") && v.raw()["name"].is_string() && v.raw()["name"].get<std::string>() == b.fluid_shape;
}

namespace {

Vec3d vec3d(const JsonValue& v) { return v.vec3().cast<double>(); }

// A region or obstacle: {"shape": analytic} (exact sdf) or {"level_set":
// {a level set's source keys}} (its Dolbow value; outside every support the
// nearest point's linear extrapolation, csg.h).
struct Solid {
  JsonValue where;
  ShapePtr<3> shape;                            // analytic, or null
  std::function<LevelSet<3>()> build;           // a level set source, or null
  std::shared_ptr<std::shared_ptr<const LevelSet<3>>> built = std::make_shared<std::shared_ptr<const LevelSet<3>>>();
  const LevelSet<3>& level_set() const {
    if (!*built) *built = std::make_shared<const LevelSet<3>>(build());
    return **built;
  }
  double distance(const Vec3d& x) const {
    if (shape) return shape->sdf(x);
    return double(value_or_extrapolate(level_set(), Vec<3>(x.cast<float>())));
  }
};

Solid read_solid(const JsonValue& v, SceneBuilder& b) {
  Solid s{v, nullptr, nullptr};
  const bool has_shape = v.has("shape"), has_ls = v.has("level_set");
  if (int(has_shape) + int(has_ls) != 1)
    v.fail("give one of 'shape' (an analytic shape) and 'level_set' (a level set's source keys: shape and spacing, "
           "points, mesh or vdb)");
  if (has_shape) s.shape = read_analytic_shape(v.at("shape"));
  else s.build = read_level_set_source(v.at("level_set"), b);
  return s;
}

// Face names of FluidParams::walls, in its order.
const char* const kFaces[6] = {"-x", "+x", "-y", "+y", "-z", "+z"};

double positive(const JsonValue& v, const char* key, std::optional<double> def, const char* what) {
  const auto x = v.find(key);
  if (!x) {
    if (!def) v.at(key);  // the missing-key error
    return *def;
  }
  const double d = x->number();
  if (!(d > 0.0) || !std::isfinite(d)) x->fail(std::string(what) + " must be positive, got " + format_number(d));
  return d;
}

}  // namespace

std::shared_ptr<const SimulationPlan> read_fluid(const JsonValue& v, SceneBuilder& b, const Sequence& seq,
                                                 std::shared_ptr<const JsonDocument> doc) {
  auto plan = std::make_shared<SimulationPlan>();
  plan->doc = std::move(doc);
  auto fluid = std::make_shared<FluidPlan>();
  FluidParams<3>& p = fluid->params;

  // The drawn shape: a level set shape by name or index, without a source.
  const JsonValue ls = v.at("level_set");
  size_t index = 0;
  if (ls.is_string()) {
    const auto it = b.shape_names.find(ls.string());
    if (it == b.shape_names.end()) ls.fail("no shape is named '" + ls.string() + "'");
    index = it->second;
  } else {
    index = size_t(ls.integer(0, LLONG_MAX));
  }
  if (b.level_sets.find(index) == b.level_sets.end())
    ls.fail("shape " + std::to_string(index) + " is not a level set; the fluid is drawn as a level set shape");
  plan->shape = index;

  const JsonValue domain = v.at("domain");
  p.domain_lo = vec3d(domain.at("min"));
  p.domain_hi = vec3d(domain.at("max"));
  for (int k = 0; k < 3; ++k)
    if (!(p.domain_hi[k] > p.domain_lo[k]))
      domain.fail_member("max", "the domain's max must exceed its min in every coordinate (not in " +
                                    std::string(1, "xyz"[k]) + ")");
  p.walls = FluidParams<3>::filled(true);
  if (const auto open = domain.find("open")) {
    for (const JsonValue& f : open->elements()) {
      const std::string name = f.string();
      int k = 0;
      while (k < 6 && name != kFaces[k]) ++k;
      if (k == 6) f.fail("unknown face '" + name + "'; valid: -x, +x, -y, +y, -z, +z");
      p.walls[size_t(k)] = false;
    }
  }

  p.spacing = positive(v, "spacing", std::nullopt, "the particle spacing");
  p.density = positive(v, "density", 1000.0, "the density");
  // The point caches store the density as a 32-bit float and the run
  // continues from those floats (sequence.h): a rest density that rounds to
  // 0 or infinity there would fail at the first frame, far from its key.
  if (p.density < 1e-30 || p.density > 1e30)
    v.fail_member("density", "the density " + format_number(p.density) +
                                 " is outside 1e-30 to 1e30, the range the point caches (32-bit floats) hold");
  if (const auto nu = v.find("viscosity")) {
    p.viscosity = nu->number();
    if (!(p.viscosity >= 0.0) || !std::isfinite(p.viscosity))
      nu->fail("the kinematic viscosity must be >= 0, got " + format_number(p.viscosity));
  }
  p.gravity = v.has("gravity") ? vec3d(v.at("gravity")) : Vec3d(0.0, -9.81, 0.0);
  if (!(p.gravity.norm() <= 1e6)) v.fail_member("gravity", "gravity must be finite and at most 1e6 in magnitude");
  p.cfl = positive(v, "cfl", p.cfl, "cfl");
  const double limit = FluidSolver<3>::cfl_limit();
  if (p.cfl > limit)
    v.fail_member("cfl", "cfl " + format_number(p.cfl) + " is above the solver's stability bound " +
                             format_number(limit) + ": a step would move the fastest particle more than " +
                             format_number(limit) + " spacings");
  p.max_dt = positive(v, "max_dt", p.max_dt, "max_dt");
  if (p.spacing * 4 > (p.domain_hi - p.domain_lo).minCoeff())
    v.fail_member("spacing", "the spacing " + format_number(p.spacing) +
                                 " leaves fewer than 4 particles across the domain");
  const double cells = (p.domain_hi - p.domain_lo).prod() / std::pow(p.spacing, 3);
  if (cells > 2e8)
    v.fail_member("spacing", "the spacing " + format_number(p.spacing) + " gives " + format_number(cells) +
                                 " lattice cells in the domain (at most 2e8)");

  std::vector<Solid> obstacles, regions;
  if (const auto os = v.find("obstacles")) {
    const auto list = os->elements();
    for (size_t k = 0; k < list.size(); ++k) {
      obstacles.push_back(read_solid(list[k], b));
      FluidObstacle<3> o;
      o.name = list[k].pointer();
      o.distance = [s = obstacles.back()](const Vec3d& x) { return s.distance(x); };
      p.obstacles.push_back(o);
    }
  }
  if (const auto is = v.find("inflows")) {
    for (const JsonValue& f : is->elements()) {
      FluidInflow<3> in;
      in.name = f.pointer();
      in.lo = vec3d(f.at("min"));
      in.hi = vec3d(f.at("max"));
      for (int k = 0; k < 3; ++k)
        if (!(in.hi[k] > in.lo[k])) f.fail_member("max", "an inflow's max must exceed its min in every coordinate");
      for (int k = 0; k < 3; ++k)
        if (in.lo[k] < p.domain_lo[k] || in.hi[k] > p.domain_hi[k])
          f.fail("the inflow box reaches outside the domain (coordinate " + std::string(1, "xyz"[k]) + ")");
      in.velocity = vec3d(f.at("velocity"));
      if (!(in.velocity.norm() > 0.0)) f.fail_member("velocity", "an inflow's velocity must not be zero");
      if (in.velocity.norm() * p.max_dt > limit * p.spacing)
        f.fail_member("velocity", "the inflow speed " + format_number(in.velocity.norm()) + " times max_dt " +
                                      format_number(p.max_dt) + " moves " +
                                      format_number(in.velocity.norm() * p.max_dt / p.spacing) +
                                      " spacings a step, above the CFL bound " + format_number(limit) +
                                      "; lower max_dt");
      in.start = f.has("start") ? f.at("start").number(-1e9, 1e9) : -std::numeric_limits<double>::infinity();
      in.end = f.has("end") ? f.at("end").number(-1e9, 1e9) : std::numeric_limits<double>::infinity();
      if (!(in.end > in.start)) f.fail_member("end", "an inflow's end must come after its start");
      p.inflows.push_back(in);
    }
  }
  const auto rs = v.at("regions").elements();
  if (rs.empty()) v.fail_member("regions", "a fluid needs at least one region of water at the start");
  std::vector<JsonValue> region_keys;
  for (const JsonValue& r : rs) {
    regions.push_back(read_solid(r, b));
    region_keys.push_back(r);
  }
  if (const auto s = v.find("surface")) {
    fluid->surface.band = s->real_or("band", fluid->surface.band, 1.0, 20.0);
    fluid->surface.radius_factor = s->real_or("kernel_radius", fluid->surface.radius_factor, 1.5, 4.0);
    fluid->surface.volume_correction = s->boolean_or("volume_correction", fluid->surface.volume_correction);
  }
  fluid->surface.spacing = p.spacing;

  // The initial particles: each region on the lattice, checked against the
  // domain and the obstacles. Errors at the region or obstacle.
  const FluidParams<3> params = p;
  fluid->initial = [params, regions, obstacles, region_keys] {
    std::vector<Vec3d> all;
    FluidParams<3> free = params;  // without obstacles: what the region holds on its own
    free.obstacles.clear();
    // A lattice one cell wider than the domain on every side, to see fluid
    // outside it.
    FluidParams<3> wide = free;
    wide.domain_lo -= Vec3d::Constant(2 * params.spacing);
    wide.domain_hi += Vec3d::Constant(2 * params.spacing);
    for (size_t r = 0; r < regions.size(); ++r) {
      const Solid& s = regions[r];
      const std::function<bool(const Vec3d&)> inside = [&](const Vec3d& x) { return s.distance(x) < 0.0; };
      for (const Vec3d& x : sample_fluid_region(wide, inside)) {
        bool out = false;
        for (int k = 0; k < 3; ++k) out = out || x[k] < params.domain_lo[k] || x[k] > params.domain_hi[k];
        if (out)
          region_keys[r].fail("the region holds fluid outside the domain, at (" + format_number(x[0]) + ", " +
                              format_number(x[1]) + ", " + format_number(x[2]) + ")");
      }
      const std::vector<Vec3d> alone = sample_fluid_region(free, inside);
      if (alone.empty())
        region_keys[r].fail("the region holds no particle at spacing " + format_number(params.spacing) +
                            " inside the domain");
      for (size_t o = 0; o < obstacles.size(); ++o) {
        size_t covered = 0;
        for (const Vec3d& x : alone) covered += obstacles[o].distance(x) < params.spacing / 2;
        if (covered == alone.size())
          obstacles[o].where.fail("the obstacle encloses all the fluid of region " + std::to_string(r) + " (" +
                                  region_keys[r].pointer() + ")");
      }
      const std::vector<Vec3d> got = sample_fluid_region(params, inside);
      if (got.empty())
        region_keys[r].fail("the obstacles leave no fluid in this region");
      all.insert(all.end(), got.begin(), got.end());
    }
    // Regions that overlap would put two particles on one lattice point.
    std::sort(all.begin(), all.end(), [](const Vec3d& a, const Vec3d& c) {
      return std::lexicographical_compare(a.data(), a.data() + 3, c.data(), c.data() + 3);
    });
    all.erase(std::unique(all.begin(), all.end()), all.end());
    return all;
  };
  bool analytic = true;
  for (const Solid& s : regions) analytic = analytic && s.shape;
  for (const Solid& s : obstacles) analytic = analytic && s.shape;
  if (analytic) (void)fluid->initial();  // checked now, before anything is written

  *b.fluid_surface = [fluid] {
    const std::vector<Vec3d> x = fluid->initial();
    return build_fluid_surface(x, {}, fluid->surface).level_set;
  };

  nlohmann::json keys = v.raw();
  keys.erase("level_set");
  nlohmann::json identity = {{"fluid", keys},
                             {"fps", seq.fps},
                             {"start", seq.start},
                             {"steps_per_frame", seq.steps_per_frame},
                             // The solver and the surface builder are part of what a cache is.
                             // fluid-2: the caches carry the density (sequence.h).
                             // fluid-3: the surface is the union with the particles' balls.
                             // fluid-4: the surface's volume is corrected to N h^3.
                             {"method", "fluid-4"}};
  plan->key = fingerprint(identity.dump());
  plan->fluid = fluid;
  return plan;
}

}  // namespace pbls::render::detail
