// The particle fluid's checks (fluid_solver_impl.h): the parameters a
// FluidSolver is built with (each error names its FluidParams field), the
// placement of the particles it is given or restored from (outside the
// domain or inside an obstacle, named by particle index), and the check
// after every step that no position or velocity went non-finite, the error
// naming the particle, the time and the step (docs/fluids.md sec. 3; the
// scene plumbing locates it in the scene file).
#include "fluid_solver_impl.h"

#include "pbls/base/error.h"

#include <cmath>
#include <limits>
#include <string>

namespace pbls {

using namespace fluid_detail;

template <int D>
void FluidSolver<D>::Impl::validate_params() {
  auto bad = [](const std::string& field, const std::string& why) {
    throw Error("fluid: FluidParams." + field + " " + why);
  };
  for (int k = 0; k < D; ++k) {
    if (!std::isfinite(p.domain_lo[k]) || !std::isfinite(p.domain_hi[k]))
      bad("domain_lo/domain_hi", "must be finite");
    if (!(p.domain_hi[k] > p.domain_lo[k]))
      bad("domain_hi", "must exceed domain_lo on every axis (axis " + std::to_string(k) + ": " +
                           format_number(p.domain_lo[k]) + " to " + format_number(p.domain_hi[k]) + ")");
    if (!std::isfinite(p.gravity[k])) bad("gravity", "must be finite");
  }
  if (!(p.spacing > 0.0) || !std::isfinite(p.spacing))
    bad("spacing", "must be positive and finite, got " + format_number(p.spacing));
  if (!(p.density > 0.0) || !std::isfinite(p.density))
    bad("density", "must be positive and finite, got " + format_number(p.density));
  if (!(p.viscosity >= 0.0) || !std::isfinite(p.viscosity))
    bad("viscosity", "must be >= 0 and finite, got " + format_number(p.viscosity));
  if (!(p.cfl > 0.0) || !(p.cfl <= FluidSolver<D>::cfl_limit()))
    bad("cfl", "must be in (0, " + format_number(FluidSolver<D>::cfl_limit()) + "] (the method's stability bound), got " +
                   format_number(p.cfl));
  if (!(p.max_dt > 0.0) || !std::isfinite(p.max_dt))
    bad("max_dt", "must be positive and finite, got " + format_number(p.max_dt));
  if (!(p.density_tolerance > 0.0) || !(p.density_tolerance < 1.0))
    bad("density_tolerance", "must be in (0, 1), got " + format_number(p.density_tolerance));
  if (p.max_iterations < 1) bad("max_iterations", "must be >= 1, got " + std::to_string(p.max_iterations));
  if (!(p.xsph >= 0.0) || !(p.xsph < 1.0)) bad("xsph", "must be in [0, 1), got " + format_number(p.xsph));
  if (!(p.sound_speed >= 0.0) || !std::isfinite(p.sound_speed))
    bad("sound_speed", "must be >= 0 (0: automatic) and finite, got " + format_number(p.sound_speed));
  if (!(p.artificial_viscosity >= 0.0) || !(p.artificial_viscosity <= 1.0))
    bad("artificial_viscosity", "must be in [0, 1], got " + format_number(p.artificial_viscosity));
  if (p.periodic) {
    if (!p.obstacles.empty()) bad("obstacles", "are not supported in a periodic domain");
    if (!p.inflows.empty()) bad("inflows", "are not supported in a periodic domain");
    for (int k = 0; k < D; ++k)
      if (p.domain_hi[k] - p.domain_lo[k] < 6.0 * p.spacing)
        bad("domain_hi", "a periodic domain needs at least 6 spacings per side (axis " + std::to_string(k) + ")");
    // The remesh (sec. 5) puts the particles on the lattice of cell
    // centres, which tiles the periodic box only if each side is a whole
    // number of spacings.
    for (int k = 0; k < D; ++k) {
      const double cells = (p.domain_hi[k] - p.domain_lo[k]) / p.spacing;
      if (std::abs(cells - std::round(cells)) > 1e-6 * cells)
        bad("spacing", "must divide a periodic domain's side (axis " + std::to_string(k) + ": " +
                           format_number(p.domain_hi[k] - p.domain_lo[k]) + " / " + format_number(p.spacing) + " = " +
                           format_number(cells) + " spacings)");
    }
  }
  for (size_t o = 0; o < p.obstacles.size(); ++o)
    if (!p.obstacles[o].distance)
      bad("obstacles[" + std::to_string(o) + "] (" + p.obstacles[o].name + ")", "has no distance function");
  for (size_t f = 0; f < p.inflows.size(); ++f) {
    const FluidInflow<D>& in = p.inflows[f];
    const std::string name = "inflows[" + std::to_string(f) + "] (" + in.name + ")";
    for (int k = 0; k < D; ++k) {
      if (!std::isfinite(in.lo[k]) || !std::isfinite(in.hi[k]) || !(in.hi[k] > in.lo[k]))
        bad(name, "box must be finite with hi > lo on every axis");
      if (!std::isfinite(in.velocity[k])) bad(name, "velocity must be finite");
      if (in.lo[k] < p.domain_lo[k] || in.hi[k] > p.domain_hi[k]) bad(name, "box must lie inside the domain");
    }
    // start may be -infinity (the scene file's "no start": active from the
    // beginning) and end +infinity; neither may be NaN.
    if (std::isnan(in.start) || std::isnan(in.end) || !(in.end >= in.start) ||
        in.start == std::numeric_limits<double>::infinity())
      bad(name, "needs start <= end (neither NaN), got " + format_number(in.start) + " to " + format_number(in.end));
  }
}

template <int D>
std::string FluidSolver<D>::Impl::placement_error(const VecD<D>& q) const {
  for (int k = 0; k < D; ++k)
    if (!std::isfinite(q[k]) || q[k] < p.domain_lo[k] || q[k] > p.domain_hi[k])
      return "is outside the domain " + point_text<D>(p.domain_lo) + " to " + point_text<D>(p.domain_hi);
  for (size_t o = 0; o < p.obstacles.size(); ++o) {
    const double d = obstacle_distance(o, q);
    if (d < 0.0)
      return "is inside obstacle " + std::to_string(o) + " (" + p.obstacles[o].name + "), distance " +
             format_number(d);
  }
  return {};
}

template <int D>
void FluidSolver<D>::Impl::check_placement(const std::vector<VecD<D>>& pos, const std::string& where) const {
  for (size_t i = 0; i < pos.size(); ++i) {
    const std::string e = placement_error(pos[i]);
    if (!e.empty())
      throw Error(where + ": fluid particle " + std::to_string(i) + " at " + point_text<D>(pos[i]) + " " + e);
  }
}

template <int D>
void FluidSolver<D>::Impl::check_finite() const {
  const size_t n = x.size();
  for (size_t i = 0; i < n; ++i)
    for (int k = 0; k < D; ++k)
      if (!std::isfinite(x[i][k]) || !std::isfinite(v[i][k]))
        throw Error("fluid: " + std::string(std::isfinite(x[i][k]) ? "velocity" : "position") + " of particle " +
                    std::to_string(i) + " is not finite at t = " + format_number(t) + " s (step " +
                    std::to_string(stats.steps + 1) + ", component " + std::to_string(k) + ")");
}

template void FluidSolver<2>::Impl::validate_params();
template std::string FluidSolver<2>::Impl::placement_error(const VecD<2>&) const;
template void FluidSolver<2>::Impl::check_placement(const std::vector<VecD<2>>&, const std::string&) const;
template void FluidSolver<2>::Impl::check_finite() const;
template void FluidSolver<3>::Impl::validate_params();
template std::string FluidSolver<3>::Impl::placement_error(const VecD<3>&) const;
template void FluidSolver<3>::Impl::check_placement(const std::vector<VecD<3>>&, const std::string&) const;
template void FluidSolver<3>::Impl::check_finite() const;

}  // namespace pbls
