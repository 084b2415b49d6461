// The fluid time stepper and its walls (stepper.h).
#include "pbls/fluids/stepper.h"
#include "pbls/base/format.h"

#include "pbls/base/error.h"
#include "pbls/base/timing.h"

#include <cmath>
#include <sstream>

namespace pbls {

namespace {

const char* kAxis = "xyz";

}  // namespace

template <int D>
BoxWalls<D>::BoxWalls(const VecD<D>& lo, const VecD<D>& hi, Mode mode, std::array<bool, 2 * D> walls,
                      double restitution)
    : lo_(lo), hi_(hi), mode_(mode), walls_(walls), restitution_(restitution) {
  if (!lo.allFinite() || !hi.allFinite() || ((hi - lo).array() <= 0.0).any())
    throw Error("box walls: need finite lo < hi on every axis");
  if (!(restitution >= 0.0 && restitution <= 1.0))
    throw Error("box walls: restitution must lie in [0, 1], got " + format_number(restitution));
}

template <int D>
void BoxWalls<D>::check(const FluidParticles<D>& f) const {
  for (size_t i = 0; i < f.size(); ++i)
    for (int k = 0; k < D; ++k) {
      const double x = f.position[i][k];
      if ((walls_[2 * k] && x < lo_[k]) || (walls_[2 * k + 1] && x > hi_[k]))
        throw Error("box walls: particle " + std::to_string(i) + " lies outside the wall on axis " +
                    std::string(1, kAxis[k]) + " (" + format_number(x) + " not in [" + format_number(lo_[k]) + ", " + format_number(hi_[k]) + "])");
    }
}

template <int D>
void BoxWalls<D>::ghosts(const FluidParticles<D>& f, GhostSet<D>& out) const {
  out.clear();
  if (mode_ != Mode::Reflection) return;
  using Mat = Eigen::Matrix<double, D, D>;
  for (size_t i = 0; i < f.size(); ++i) {
    const VecD<D>& x = f.position[i];
    const double r = f.radius[i];
    // The walls whose mirror image of x lies within r (distance 2 d < r),
    // at most one per axis (the nearer wall, in a box narrower than r).
    std::array<int, D> side;
    int count = 0;
    for (int k = 0; k < D; ++k) {
      side[k] = -1;
      const double dl = x[k] - lo_[k], dh = hi_[k] - x[k];
      if (walls_[2 * k] && 2.0 * dl < r && (!walls_[2 * k + 1] || dl <= dh))
        side[k] = 0;
      else if (walls_[2 * k + 1] && 2.0 * dh < r)
        side[k] = 1;
      count += side[k] >= 0;
    }
    if (count == 0) continue;
    // Every non-empty subset of the near walls: one mirror per wall, two
    // at an edge or corner (the image across both), so the fit near a
    // corner sees a full neighbourhood. The velocity map flips the normal
    // component of each mirroring wall.
    for (int mask = 1; mask < (1 << D); ++mask) {
      bool ok = true;
      VecD<D> g = x;
      Mat m = Mat::Identity();
      for (int k = 0; k < D; ++k) {
        if (!(mask >> k & 1)) continue;
        if (side[k] < 0) {
          ok = false;
          break;
        }
        const double w = side[k] == 0 ? lo_[k] : hi_[k];
        g[k] = 2.0 * w - x[k];
        m(k, k) = -1.0;
      }
      if (!ok) continue;
      // A mirror farther than r from the particle is outside its kernel.
      if ((g - x).norm() >= r) continue;
      out.position.push_back(g);
      out.source.push_back(i);
      out.velocity_map.push_back(m);
    }
  }
}

template <int D>
void BoxWalls<D>::enforce(FluidParticles<D>& f) const {
  for (size_t i = 0; i < f.size(); ++i)
    for (int k = 0; k < D; ++k)
      for (int s = 0; s < 2; ++s) {
        if (!walls_[2 * k + s]) continue;
        const double w = s == 0 ? lo_[k] : hi_[k];
        double& x = f.position[i][k];
        const bool out = s == 0 ? x < w : x > w;
        if (!out) continue;
        double& v = f.velocity[k][i];
        if (mode_ == Mode::Reflection) {
          x = 2.0 * w - x;  // mirrored back in, elastic
          v = -v;
        } else {
          x = w;  // stopped on the wall
          v = -restitution_ * v;
        }
        // A step longer than the box (a blown-up state) could still leave it.
        x = std::clamp(x, lo_[k], hi_[k]);
      }
}

template <int D>
void PeriodicBoundary<D>::check(const FluidParticles<D>& f) const {
  for (size_t i = 0; i < f.size(); ++i)
    for (int k = 0; k < D; ++k) {
      const double x = f.position[i][k];
      if (x < box_.lo[k] || x >= box_.lo[k] + box_.length[k])
        throw Error("periodic boundary: particle " + std::to_string(i) + " lies outside the box on axis " +
                    std::string(1, kAxis[k]));
    }
}

template <int D>
void PeriodicBoundary<D>::enforce(FluidParticles<D>& f) const {
  for (auto& x : f.position)
    for (int k = 0; k < D; ++k) {
      const double L = box_.length[k];
      double t = x[k] - box_.lo[k];
      t -= L * std::floor(t / L);
      x[k] = box_.lo[k] + (t >= L ? 0.0 : t);  // floor's rounding at the top edge
    }
}

template <int D>
std::vector<double> StepContext<D>::extend(const std::vector<double>& v) const {
  std::vector<double> e(v);
  e.reserve(v.size() + ghosts.size());
  for (size_t g = 0; g < ghosts.size(); ++g) e.push_back(v[ghosts.source[g]]);
  return e;
}

template <int D>
std::array<std::vector<double>, D> StepContext<D>::extend(const std::array<std::vector<double>, D>& v) const {
  std::array<std::vector<double>, D> e = v;
  for (size_t g = 0; g < ghosts.size(); ++g) {
    VecD<D> s;
    for (int k = 0; k < D; ++k) s[k] = v[k][ghosts.source[g]];
    const VecD<D> m = ghosts.velocity_map[g] * s;
    for (int k = 0; k < D; ++k) e[k].push_back(m[k]);
  }
  return e;
}

template <int D>
std::vector<double> StepContext<D>::apply(const SparseRowMatrix& m, const std::vector<double>& ext) const {
  if (size_t(m.cols()) != ext.size()) throw Error("fluid step: operator and extended field sizes differ");
  const size_t n = size_t(m.rows()) - ghosts.size();
  std::vector<double> out(n, 0.0);
  for (size_t r = 0; r < n; ++r)
    for (SparseRowMatrix::InnerIterator it(m, Eigen::Index(r)); it; ++it) out[r] += it.value() * ext[size_t(it.col())];
  return out;
}

template <int D>
FluidStepStats fluid_step(FluidParticles<D>& f, const FluidStepParams<D>& p, const PressureStep<D>& pressure,
                          const FluidBoundary<D>* boundary) {
  const auto t0 = Clock::now();
  if (!(p.dt > 0.0) || !std::isfinite(p.dt)) throw Error("fluid step: dt must be positive and finite, got " + format_number(p.dt));
  if (!p.gravity.allFinite()) throw Error("fluid step: gravity is not finite");
  if (!(p.viscosity >= 0.0) || !std::isfinite(p.viscosity))
    throw Error("fluid step: viscosity must be >= 0 and finite, got " + format_number(p.viscosity));
  validate(f, "fluid step");
  const size_t n = f.size();
  if (n == 0) throw Error("fluid step: no particles");
  if (boundary) boundary->check(f);

  GhostSet<D> ghosts;
  if (boundary) boundary->ghosts(f, ghosts);
  std::vector<VecD<D>> points = f.position;
  points.insert(points.end(), ghosts.position.begin(), ghosts.position.end());
  MlsOperatorParams<D> mp = p.mls;
  mp.point_radius = f.radius;
  for (size_t g = 0; g < ghosts.size(); ++g) mp.point_radius.push_back(f.radius[ghosts.source[g]]);
  std::vector<bool> fit;
  if (ghosts.size() > 0) {
    fit.assign(points.size(), false);
    std::fill(fit.begin(), fit.begin() + std::ptrdiff_t(n), true);
  }
  MlsOperators<D> ops;
  try {
    ops = build_mls_operators<D>(points, mp, fit);
  } catch (const Error& e) {
    throw Error(std::string("fluid step (point i is particle i): ") + e.what());
  }
  const StepContext<D> ctx{ops, ghosts, p.dt};

  // Eq. 7.4: body force.
  for (int k = 0; k < D; ++k)
    for (double& v : f.velocity[k]) v += p.dt * p.gravity[k];
  // Viscosity, explicit: u += dt nu L u (the ghosts' reflected velocity
  // makes the walls free-slip for the tangential part).
  if (p.viscosity > 0.0) {
    const auto ext = ctx.extend(f.velocity);
    for (int k = 0; k < D; ++k) {
      const std::vector<double> lu = ctx.apply(ops.laplacian, ext[k]);
      for (size_t i = 0; i < n; ++i) f.velocity[k][i] += p.dt * p.viscosity * lu[i];
    }
  }
  // Eq. 7.6 (or 7.8 to 7.10).
  if (pressure) pressure(f, ctx);
  // Eq. 7.5 / 7.7: the particles move with the updated velocity.
  for (size_t i = 0; i < n; ++i)
    for (int k = 0; k < D; ++k) f.position[i][k] += p.dt * f.velocity[k][i];
  if (boundary) boundary->enforce(f);
  validate(f, "fluid step (after the step)");

  FluidStepStats st;
  st.ghosts = ghosts.size();
  st.widened_points = ops.widened_points;
  for (size_t i = 0; i < n; ++i) st.max_speed = std::max(st.max_speed, f.velocity_of(i).norm());
  st.seconds = seconds_since(t0);
  return st;
}

template <int D>
PressureStep<D> periodic_projection_step(const MlsOperatorParams<D>& mls, const SolverParams& solver) {
  if (!mls.periodic) throw Error("periodic projection step: the MLS parameters must be periodic");
  return [mls, solver](FluidParticles<D>& f, const StepContext<D>&) {
    f.velocity = project_velocity<D>(f.position, f.velocity, mls, solver, nullptr, &f.pressure);
  };
}

#define PBLS_STEPPER_INSTANTIATE(D)                                                                               \
  template class BoxWalls<D>;                                                                                     \
  template class PeriodicBoundary<D>;                                                                             \
  template struct StepContext<D>;                                                                                 \
  template FluidStepStats fluid_step<D>(FluidParticles<D>&, const FluidStepParams<D>&, const PressureStep<D>&,    \
                                        const FluidBoundary<D>*);                                                 \
  template PressureStep<D> periodic_projection_step<D>(const MlsOperatorParams<D>&, const SolverParams&);

PBLS_STEPPER_INSTANTIATE(1)
PBLS_STEPPER_INSTANTIATE(2)
PBLS_STEPPER_INSTANTIATE(3)

}  // namespace pbls
