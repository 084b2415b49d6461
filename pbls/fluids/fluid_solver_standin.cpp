// STAND-IN for the incompressible solver of fluid_solver.h, so that the
// scene's fluid sequences, their point caches and the free-surface builder
// can be built and tested before the real solver (fluid_solver.cpp, written
// on another branch) is merged. It is NOT a fluid solver: no pressure, no
// incompressibility, no viscosity. Particles fall under gravity, collide
// with the walls and obstacles (pushed out to spacing / 2, their normal
// velocity removed), and are kept apart by one pass of pairwise position
// corrections to a distance of one spacing (so that they do not pile up on
// one point). The lead deletes this file at the merge; nothing may depend
// on its dynamics (the tests check plumbing, not physics).
#include "pbls/fluids/fluid_solver.h"

#include "pbls/base/error.h"
#include "pbls/base/format.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <unordered_map>

namespace pbls {

template <int D>
struct FluidSolver<D>::Impl {
  FluidParams<D> params;
  FluidParticles<D> particles;
  FluidStats stats;
  double time = 0.0;
  /// Per inflow: the distance its last emitted layer has moved since.
  std::vector<double> travelled;
};

namespace {

template <int D>
void check_params(const FluidParams<D>& p) {
  auto positive = [](double v, const char* name) {
    if (!(v > 0.0) || !std::isfinite(v)) throw Error(std::string(name) + " must be positive and finite, got " + format_number(v));
  };
  positive(p.spacing, "spacing");
  positive(p.density, "density");
  positive(p.max_dt, "max_dt");
  if (!(p.viscosity >= 0.0) || !std::isfinite(p.viscosity))
    throw Error("viscosity must be >= 0 and finite, got " + format_number(p.viscosity));
  if (!(p.cfl > 0.0) || p.cfl > FluidSolver<D>::cfl_limit())
    throw Error("cfl must be in (0, " + format_number(FluidSolver<D>::cfl_limit()) + "], got " + format_number(p.cfl));
  for (int k = 0; k < D; ++k)
    if (!(p.domain_hi[k] > p.domain_lo[k]))
      throw Error("domain_hi must exceed domain_lo in every coordinate (coordinate " + std::to_string(k) + ")");
  if (!p.gravity.allFinite()) throw Error("gravity must be finite");
}

template <int D>
double obstacle_distance(const FluidObstacle<D>& o, const VecD<D>& x) {
  return o.distance(x);
}

template <int D>
VecD<D> obstacle_normal(const FluidObstacle<D>& o, const VecD<D>& x, double h) {
  if (o.normal) return o.normal(x);
  VecD<D> g;
  const double e = h / 4;
  for (int k = 0; k < D; ++k) {
    VecD<D> a = x, b = x;
    a[k] += e;
    b[k] -= e;
    g[k] = (o.distance(a) - o.distance(b)) / (2 * e);
  }
  const double n = g.norm();
  return n > 0 ? VecD<D>(g / n) : VecD<D>::Zero();
}

}  // namespace

template <int D>
FluidSolver<D>::FluidSolver(const FluidParams<D>& params, std::vector<VecD<D>> fluid_positions) {
  check_params(params);
  const double h = params.spacing;
  for (size_t i = 0; i < fluid_positions.size(); ++i) {
    const VecD<D>& x = fluid_positions[i];
    if (!x.allFinite()) throw Error("particle " + std::to_string(i) + " has a non-finite position");
    for (int k = 0; k < D; ++k)
      if (x[k] < params.domain_lo[k] || x[k] > params.domain_hi[k])
        throw Error("particle " + std::to_string(i) + " lies outside the domain (coordinate " + std::to_string(k) +
                    " = " + format_number(x[k]) + ")");
    for (const auto& o : params.obstacles)
      if (obstacle_distance(o, x) < 0.0) throw Error("particle " + std::to_string(i) + " lies inside obstacle " + o.name);
  }
  impl_ = new Impl;
  impl_->params = params;
  impl_->particles = make_fluid_particles<D>(std::move(fluid_positions), params.density, 2.0 * h);
  impl_->travelled.assign(params.inflows.size(), std::numeric_limits<double>::infinity());
}

template <int D>
FluidSolver<D>::~FluidSolver() {
  delete impl_;
}
template <int D>
FluidSolver<D>::FluidSolver(FluidSolver&& o) noexcept : impl_(o.impl_) {
  o.impl_ = nullptr;
}
template <int D>
FluidSolver<D>& FluidSolver<D>::operator=(FluidSolver&& o) noexcept {
  std::swap(impl_, o.impl_);
  return *this;
}

template <int D>
double FluidSolver<D>::cfl_limit() {
  return 1.0;  // the stand-in's explicit collision step: one spacing per step at most
}

template <int D>
void FluidSolver<D>::advance_to(double t_end) {
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  Impl& s = *impl_;
  const FluidParams<D>& p = s.params;
  const double h = p.spacing;
  FluidParticles<D>& P = s.particles;
  while (s.time < t_end) {
    double vmax = 0.0;
    for (size_t i = 0; i < P.size(); ++i) vmax = std::max(vmax, P.velocity_of(i).norm());
    double dt = p.max_dt;
    if (vmax > 0.0) dt = std::min(dt, p.cfl * h / vmax);
    if (s.time + dt >= t_end || t_end - (s.time + dt) < 1e-12 * std::max(1.0, std::abs(t_end))) dt = t_end - s.time;

    // Inflows: a new layer once the last one has moved on by one spacing.
    for (size_t f = 0; f < p.inflows.size(); ++f) {
      const FluidInflow<D>& in = p.inflows[f];
      if (s.time < in.start || s.time >= in.end) continue;
      if (s.travelled[f] >= h) {
        s.travelled[f] = 0.0;
        VecD<D> n;
        for (int k = 0; k < D; ++k) n[k] = std::max(1.0, std::floor((in.hi[k] - in.lo[k]) / h));
        size_t total = 1;
        for (int k = 0; k < D; ++k) total *= size_t(n[k]);
        for (size_t c = 0; c < total; ++c) {
          size_t r = c;
          VecD<D> x;
          for (int k = 0; k < D; ++k) {
            x[k] = in.lo[k] + (double(r % size_t(n[k])) + 0.5) * h;
            r /= size_t(n[k]);
          }
          P.position.push_back(x);
          for (int k = 0; k < D; ++k) P.velocity[k].push_back(in.velocity[k]);
          P.density.push_back(p.density);
          P.pressure.push_back(0.0);
          P.radius.push_back(2.0 * h);
          ++s.stats.emitted;
        }
      }
      s.travelled[f] += in.velocity.norm() * dt;
    }

    // Gravity, then the move.
    std::vector<VecD<D>> old = P.position;
    for (size_t i = 0; i < P.size(); ++i) {
      VecD<D> v = P.velocity_of(i) + dt * p.gravity;
      P.set_velocity(i, v);
      P.position[i] += dt * v;
    }
    // One pass of pairwise separation to one spacing (a spatial hash of cell
    // h, visited in index order: deterministic).
    const auto key = [&](const VecD<D>& x) {
      int64_t k = 0;
      for (int d = 0; d < D; ++d) k = k * 2000003 + int64_t(std::floor((x[d] - p.domain_lo[d]) / h));
      return k;
    };
    std::unordered_map<int64_t, std::vector<uint32_t>> cells;
    for (size_t i = 0; i < P.size(); ++i) cells[key(P.position[i])].push_back(uint32_t(i));
    std::vector<VecD<D>> shift(P.size(), VecD<D>::Zero());
    for (size_t i = 0; i < P.size(); ++i) {
      const VecD<D> xi = P.position[i];
      const int nb = D == 2 ? 9 : 27;
      for (int c = 0; c < nb; ++c) {
        VecD<D> y = xi;
        int r = c;
        for (int d = 0; d < D; ++d) {
          y[d] += double(r % 3 - 1) * h;
          r /= 3;
        }
        const auto it = cells.find(key(y));
        if (it == cells.end()) continue;
        for (const uint32_t j : it->second) {
          if (j <= i) continue;
          const VecD<D> dx = P.position[j] - xi;
          const double dist = dx.norm();
          if (dist >= h || dist == 0.0) continue;
          const VecD<D> corr = 0.25 * (h - dist) * dx / dist;
          shift[i] -= corr;
          shift[j] += corr;
        }
      }
    }
    for (size_t i = 0; i < P.size(); ++i) P.position[i] += shift[i];

    // Walls and obstacles.
    std::vector<char> keep(P.size(), 1);
    for (size_t i = 0; i < P.size(); ++i) {
      VecD<D>& x = P.position[i];
      for (int k = 0; k < D; ++k) {
        const double lo = p.domain_lo[k] + h / 2, hi = p.domain_hi[k] - h / 2;
        if (x[k] < lo) {
          if (p.walls[size_t(2 * k)]) x[k] = lo;
          else if (x[k] < p.domain_lo[k]) keep[i] = 0;
        } else if (x[k] > hi) {
          if (p.walls[size_t(2 * k + 1)]) x[k] = hi;
          else if (x[k] > p.domain_hi[k]) keep[i] = 0;
        }
      }
      for (const auto& o : p.obstacles) {
        const double d = obstacle_distance(o, x);
        if (d < h / 2) x += (h / 2 - d) * obstacle_normal(o, x, h);
      }
      // Velocity from the corrected move (position-based dynamics).
      if (dt > 0) P.set_velocity(i, (x - old[i]) / dt);
      for (int k = 0; k < D; ++k)
        if (!std::isfinite(x[k]) || !std::isfinite(P.velocity[k][i]))
          throw Error("fluid: particle " + std::to_string(i) + " is not finite at t = " + format_number(s.time + dt));
    }
    size_t w = 0;
    for (size_t i = 0; i < P.size(); ++i) {
      if (!keep[i]) {
        ++s.stats.removed;
        continue;
      }
      P.position[w] = P.position[i];
      for (int k = 0; k < D; ++k) P.velocity[k][w] = P.velocity[k][i];
      P.density[w] = P.density[i];
      P.pressure[w] = P.pressure[i];
      P.radius[w] = P.radius[i];
      ++w;
    }
    P.position.resize(w);
    for (int k = 0; k < D; ++k) P.velocity[k].resize(w);
    P.density.resize(w);
    P.pressure.resize(w);
    P.radius.resize(w);

    s.time += dt;
    ++s.stats.steps;
    s.stats.last_dt = dt;
    double m = 0.0;
    for (size_t i = 0; i < P.size(); ++i) m = std::max(m, P.velocity_of(i).norm());
    s.stats.max_speed = m;
  }
  s.stats.seconds_total += std::chrono::duration<double>(Clock::now() - t0).count();
}

template <int D>
double FluidSolver<D>::time() const {
  return impl_->time;
}
template <int D>
const FluidParams<D>& FluidSolver<D>::params() const {
  return impl_->params;
}
template <int D>
const FluidParticles<D>& FluidSolver<D>::particles() const {
  return impl_->particles;
}
template <int D>
const FluidStats& FluidSolver<D>::stats() const {
  return impl_->stats;
}

template <int D>
void FluidSolver<D>::restore(double time, const std::vector<VecD<D>>& positions,
                             const std::vector<VecD<D>>& velocities) {
  if (positions.size() != velocities.size()) throw Error("fluid restore: positions and velocities differ in count");
  Impl& s = *impl_;
  s.particles = make_fluid_particles<D>(positions, s.params.density, 2.0 * s.params.spacing);
  for (size_t i = 0; i < velocities.size(); ++i) s.particles.set_velocity(i, velocities[i]);
  s.time = time;
  // The inflows' layer clocks are not in the state: they restart (a layer
  // is due at once), which an uninterrupted run does at the same frame only
  // if it restores as well (the scene's sequence does, every frame).
  s.travelled.assign(s.params.inflows.size(), std::numeric_limits<double>::infinity());
}

template <int D>
std::vector<VecD<D>> sample_fluid_region(const FluidParams<D>& params,
                                         const std::function<bool(const VecD<D>&)>& inside) {
  const double h = params.spacing;
  if (!(h > 0.0)) throw Error("spacing must be positive, got " + format_number(h));
  std::array<int64_t, D> n;
  uint64_t total = 1;
  for (int k = 0; k < D; ++k) {
    n[size_t(k)] = int64_t(std::floor((params.domain_hi[k] - params.domain_lo[k]) / h));
    total *= uint64_t(std::max<int64_t>(n[size_t(k)], 0));
  }
  if (total > (uint64_t(1) << 31)) throw Error("sample_fluid_region: more than 2^31 lattice points at this spacing");
  std::vector<VecD<D>> out;
  for (uint64_t c = 0; c < total; ++c) {
    uint64_t r = c;
    VecD<D> x;
    for (int k = 0; k < D; ++k) {
      x[k] = params.domain_lo[k] + (double(r % uint64_t(n[size_t(k)])) + 0.5) * h;
      r /= uint64_t(n[size_t(k)]);
    }
    bool ok = true;
    for (int k = 0; k < D && ok; ++k)
      ok = x[k] - params.domain_lo[k] >= h / 2 - 1e-12 * h && params.domain_hi[k] - x[k] >= h / 2 - 1e-12 * h;
    for (size_t o = 0; o < params.obstacles.size() && ok; ++o) ok = params.obstacles[o].distance(x) >= h / 2;
    if (ok && inside(x)) out.push_back(x);
  }
  return out;
}

template class FluidSolver<2>;
template class FluidSolver<3>;
template std::vector<VecD<2>> sample_fluid_region(const FluidParams<2>&, const std::function<bool(const VecD<2>&)>&);
template std::vector<VecD<3>> sample_fluid_region(const FluidParams<3>&, const std::function<bool(const VecD<3>&)>&);

}  // namespace pbls
