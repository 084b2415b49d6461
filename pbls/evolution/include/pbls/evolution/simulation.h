/// @file simulation.h
/// @brief A list of surface operations run over time, for sequence drivers:
/// construct with the operations (all parameters validated before anything
/// runs), then call step(dt) once per frame and read level_set().
///
/// Operations (each active on [start, end), end = infinity by default):
///   advect          move the points with a velocity field (advection.h)
///     field (rotation | enright | vortex), period, center "x,y[,z]",
///     axis "x,y,z", integrator (rk4 | ssp_rk3 | euler), spacing (required),
///     radius, band, surface_spacing, rebuild_interval, surface_interval,
///     surface (carry | regenerate), max_dt (required: the largest step)
///   mean_curvature  phi_t = kappa |grad phi| (normal_flow.h)
///     dt (0: stable), remarch_interval
///   normal_motion   phi_t + c |grad phi| = 0
///     speed (required), dt (every step redistances, normal_flow.h)
/// Several operations active at once are applied one after the other within
/// a step (first-order operator splitting), in list order.
///
/// State handoff: advection keeps its own state (points and the carried
/// surface samples P); an operation that changes values works on a level
/// set. Switching from advection to a value operation takes the advector's
/// level set; switching back starts a new advector from the current level
/// set (P re-projected). Within a run of steps of one advection operation
/// nothing is lost; two advection operations active at once hand the state
/// over twice per step (each restarts its advector), which is correct but
/// re-projects P every step.
#pragma once

#include "pbls/evolution/advection.h"
#include "pbls/evolution/normal_flow.h"
#include "pbls/base/type_table.h"

#include <limits>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace pbls {

struct OperationSpec {
  std::string kind;
  double start = 0.0;
  double end = std::numeric_limits<double>::infinity();
  std::map<std::string, std::string> params;  ///< values as text, parsed and checked at construction
};

/// The operation kinds (advect, mean_curvature, normal_motion) with their
/// documentation lines, in the order of the documentation; the registry is
/// simulation.cpp's table, which also reads each kind's parameters.
std::vector<TypeInfo> simulation_operation_types();

template <int D>
class Simulation {
 public:
  /// One operation's state; defined in simulation.cpp, where each kind's
  /// reader fills it.
  struct Op;

  /// Validates every operation: pbls::Error naming the operation's index and
  /// kind and what is wrong (unknown kind or parameter, bad number, unknown
  /// field or integrator, negative time step, start >= end, ...).
  Simulation(LevelSet<D> initial, std::vector<OperationSpec> ops, double t0 = 0.0);
  ~Simulation();

  /// Advances by dt (> 0, finite).
  void step(double dt);
  double time() const { return time_; }
  /// The level set at time(); refreshed from the advector when it ran last.
  const LevelSet<D>& level_set();

 private:
  void sync_level_set();

  std::vector<std::unique_ptr<Op>> ops_;
  LevelSet<D> current_;
  std::unique_ptr<Advector<D>> advector_;
  const Op* advector_op_ = nullptr;  ///< the operation advector_ belongs to
  bool current_stale_ = false;  ///< the advector has moved past current_
  double time_ = 0.0;
};

extern template class Simulation<2>;
extern template class Simulation<3>;

}  // namespace pbls
