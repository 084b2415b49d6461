// The validation cases of the incompressible solver (fluid_validation.h).
#include "pbls/fluids/fluid_validation.h"

#include "pbls/base/error.h"
#include "pbls/base/format.h"
#include "pbls/base/timing.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <numbers>

namespace pbls {

namespace {
constexpr double kG = 9.81;

/// A fluid at rest under g in a weakly compressible solver is compressed
/// by its own weight: Tait's rho = rho0 (1 + rho0 g d / B)^(1/7), B = rho0
/// c0^2 / 7, so a layer at depth d is thinner by rho0 / rho ~ 1 - g d /
/// c0^2. The lattice of a column of height `top` along the last axis is
/// moved to y' = y - g (top y - y^2 / 2) / c0^2 (the integral of that
/// factor from the floor), the state the column holds at rest, so the run
/// starts without the acoustic transient of an uncompressed column (the
/// experiments' columns were at rest too). The shift is at most g top^2 /
/// (2 c0^2): with the automatic c0 >= 20 sqrt(g top) (the column's own
/// front speed, fluid_solver.h), at most 1/800 of the column's height.
/// The settled column is a little shorter than the lattice it came from,
/// so the solver's automatic c0 for it is lower by at most that 1/800
/// relative, a 1/1600 change in c0 (not iterated).
template <int D>
std::vector<VecD<D>> settled(std::vector<VecD<D>> x, double top, double c0) {
  for (VecD<D>& q : x) {
    const double y = q[D - 1];
    q[D - 1] = y - kG * (top * y - 0.5 * y * y) / (c0 * c0);
  }
  return x;
}

/// The lattice of `inside`, settled at the automatic sound speed the solver
/// will choose for it.
template <int D>
std::vector<VecD<D>> settled_region(const FluidParams<D>& p, const std::function<bool(const VecD<D>&)>& inside,
                                    double top) {
  const std::vector<VecD<D>> x = sample_fluid_region<D>(p, inside);
  return settled<D>(x, top, FluidSolver<D>::automatic_sound_speed(p, x));
}
}

template <int D>
HydrostaticResult run_hydrostatic_tank(double height, int cells, double end_time, double cfl) {
  FluidParams<D> p;
  const double h = height / cells;
  p.spacing = h;
  p.cfl = cfl;
  p.domain_lo = VecD<D>::Zero();
  p.domain_hi = VecD<D>::Constant(height);
  p.domain_hi[D - 1] = 1.5 * height;
  p.gravity = VecD<D>::Zero();
  p.gravity[D - 1] = -kG;
  p.viscosity = 1e-6;
  const double H = cells * h;  // the filled height: `cells` layers
  FluidSolver<D> s(p, settled_region<D>(p, [&](const VecD<D>& x) { return x[D - 1] < H; }, H));
  HydrostaticResult r;
  r.particles = s.particles().size();
  r.spacing = h;
  auto top_mean = [&]() {
    const FluidParticles<D>& f = s.particles();
    double top = -1e300;
    for (const auto& x : f.position) top = std::max(top, x[D - 1]);
    double sum = 0.0;
    int n = 0;
    for (const auto& x : f.position)
      if (x[D - 1] > top - 0.5 * h) sum += x[D - 1], ++n;
    return sum / n;
  };
  const double top0 = top_mean();
  const double ref_speed = std::sqrt(kG * H);
  auto rms_speed = [&]() {
    const FluidParticles<D>& f = s.particles();
    double sum = 0.0;
    for (size_t i = 0; i < f.size(); ++i) sum += f.velocity_of(i).squaredNorm();
    return std::sqrt(sum / double(f.size()));
  };
  const int samples = std::max(1, int(std::round(end_time / 0.1)));
  for (int k = 1; k <= samples; ++k) {
    const double t = end_time * k / samples;
    s.advance_to(t);
    const double ratio = rms_speed() / ref_speed;
    if (t >= 1.0 - 1e-9) r.rms_velocity_ratio_max = std::max(r.rms_velocity_ratio_max, ratio);
    r.rms_velocity_ratio_end = ratio;
  }
  const FluidParticles<D>& f = s.particles();
  const double rho_g = p.density * kG;
  double e2 = 0.0, e2i = 0.0;
  size_t ni = 0;
  for (size_t i = 0; i < f.size(); ++i) {
    const double depth = H - f.position[i][D - 1];
    const double err = f.pressure[i] - rho_g * depth;
    e2 += err * err;
    if (depth > 3.0 * h) e2i += err * err, ++ni;
  }
  r.pressure_rel_rms = std::sqrt(e2 / double(f.size())) / (rho_g * H);
  r.pressure_rel_rms_interior = ni ? std::sqrt(e2i / double(ni)) / (rho_g * H) : 0.0;
  r.surface_drop = (top0 - top_mean()) / h;
  r.stats = s.stats();
  return r;
}

TaylorGreenResult run_taylor_green(int cells, double reynolds, double end_time, double max_dt) {
  const Clock::time_point t0 = Clock::now();
  FluidParams<2> p;
  const double L = 1.0, U = 1.0, k = 2.0 * std::numbers::pi / L;
  p.spacing = L / cells;
  p.periodic = true;
  p.domain_lo = VecD<2>::Zero();
  p.domain_hi = VecD<2>::Constant(L);
  p.viscosity = U * L / reynolds;
  // The projection's CG to a relative residual of 1e-5, so that the solve's
  // error stays below the time error of the finest dt studied (2.5e-4 at
  // 64^2: about 1e-4 of E/E0); 64^2 takes about 40 iterations.
  p.density_tolerance = 1e-4;
  p.max_iterations = 1000;
  if (max_dt > 0.0) {
    p.max_dt = max_dt;
    p.cfl = FluidSolver<2>::cfl_limit();
  }
  const auto pos = sample_fluid_region<2>(p, [](const VecD<2>&) { return true; });
  FluidSolver<2> s(p, pos);
  std::vector<VecD<2>> vel(pos.size());
  for (size_t i = 0; i < pos.size(); ++i) {
    const double x = pos[i][0], y = pos[i][1];
    vel[i] = VecD<2>(U * std::sin(k * x) * std::cos(k * y), -U * std::cos(k * x) * std::sin(k * y));
  }
  s.restore(0.0, pos, vel);
  auto energy = [&]() {
    const FluidParticles<2>& f = s.particles();
    double e = 0.0;
    for (size_t i = 0; i < f.size(); ++i) e += 0.5 * f.velocity_of(i).squaredNorm();
    return e;
  };
  TaylorGreenResult r;
  r.particles = pos.size();
  r.spacing = p.spacing;
  const double e0 = energy();
  const int samples = 10;
  for (int j = 1; j <= samples; ++j) {
    const double t = end_time * j / samples;
    s.advance_to(t);
    const double ratio = energy() / e0, exact = std::exp(-4.0 * p.viscosity * k * k * t);
    r.times.push_back(t);
    r.energy_ratio.push_back(ratio);
    r.exact_ratio.push_back(exact);
    r.max_rel_error = std::max(r.max_rel_error, std::abs(ratio - exact) / exact);
  }
  r.rel_error_end = (r.energy_ratio.back() - r.exact_ratio.back()) / r.exact_ratio.back();
  // A fixed step the solver had to cut (the explicit viscosity's bound
  // 0.125 h^2 / nu: 5.9e-4 at 128^2) would silently spoil a dt study.
  if (max_dt > 0.0 && double(s.stats().steps) > std::ceil(end_time / max_dt * (1.0 + 1e-9)) + 1.0)
    throw Error("Taylor-Green: dt = " + format_number(max_dt) + " exceeds the solver's step bound at " +
                std::to_string(cells) + " per side (it took " + std::to_string(s.stats().steps) + " steps for " +
                format_number(end_time) + " s)");
  r.stats = s.stats();
  r.dt = r.stats.last_dt;
  r.seconds = seconds_since(t0);
  return r;
}

double taylor_green_spatial_error(int cells, double reynolds, double end_time, double dt, TaylorGreenResult* coarse,
                                  TaylorGreenResult* fine) {
  const TaylorGreenResult a = run_taylor_green(cells, reynolds, end_time, dt);
  const TaylorGreenResult b = run_taylor_green(cells, reynolds, end_time, 0.5 * dt);
  if (coarse) *coarse = a;
  if (fine) *fine = b;
  const double exact = a.exact_ratio.back();
  return (2.0 * b.energy_ratio.back() - a.energy_ratio.back() - exact) / exact;
}

const std::vector<std::array<double, 2>>& martin_moyce_data() {
  static const std::vector<std::array<double, 2>> d = {
      {0.41, 1.11}, {0.84, 1.22}, {1.19, 1.44}, {1.43, 1.67}, {1.63, 1.89}, {1.83, 2.11}, {1.98, 2.33}, {2.20, 2.56},
      {2.32, 2.78}, {2.51, 3.00}, {2.65, 3.22}, {2.83, 3.44}, {2.98, 3.67}, {3.11, 3.89}, {3.33, 4.11}};
  return d;
}

/// The connected front (fluid_validation.h): the particles with height
/// below `below` (all: infinity) in order of x; the last before a gap wider
/// than `gap`, plus `half`.
template <int D>
double connected_front(const std::vector<VecD<D>>& x, double below, double gap, double half) {
  std::vector<double> xs;
  for (const VecD<D>& q : x)
    if (q[D - 1] < below) xs.push_back(q[0]);
  if (xs.empty()) return 0.0;
  std::sort(xs.begin(), xs.end());
  size_t k = 0;
  while (k + 1 < xs.size() && xs[k + 1] - xs[k] <= gap) ++k;
  return xs[k] + half;
}

template <int D>
DamBreakResult run_dam_break(double a, int cells_per_a, double cfl, double T_end, bool settle) {
  FluidParams<D> p;
  const double h = a / cells_per_a;
  p.spacing = h;
  p.cfl = cfl;
  p.domain_lo = VecD<D>::Zero();
  p.domain_hi = VecD<D>::Zero();
  p.domain_hi[0] = 6.0 * a;
  p.domain_hi[D - 1] = 3.0 * a;
  if (D == 3) p.domain_hi[1] = 0.5 * a;
  p.gravity = VecD<D>::Zero();
  p.gravity[D - 1] = -kG;
  p.viscosity = 1e-6;  // water
  const std::function<bool(const VecD<D>&)> column = [&](const VecD<D>& x) { return x[0] < a && x[D - 1] < 2.0 * a; };
  FluidSolver<D> s(p, settle ? settled_region<D>(p, column, 2.0 * a) : sample_fluid_region<D>(p, column));
  DamBreakResult r;
  r.settled = settle;
  r.sound_speed = s.sound_speed();
  r.particles = s.particles().size();
  r.a = a;
  r.spacing = h;
  const double time_scale = std::sqrt(a / (2.0 * kG));  // t = T sqrt(a / 2g)
  const Clock::time_point t0 = Clock::now();
  for (const auto& [T, Zexp] : martin_moyce_data()) {
    if (T > T_end + 1e-12) break;
    s.advance_to(T * time_scale);
    double front = 0.0;
    for (const auto& x : s.particles().position) front = std::max(front, x[0]);
    const double Z = (front + 0.5 * h) / a;
    const double inf = std::numeric_limits<double>::infinity();
    const double Zc = connected_front<D>(s.particles().position, inf, 2.0 * h, 0.5 * h) / a;
    const double Zf = connected_front<D>(s.particles().position, 2.0 * h, 2.0 * h, 0.5 * h) / a;
    r.T.push_back(T);
    r.Z.push_back(Z);
    r.Z_connected.push_back(Zc);
    r.Z_floor.push_back(Zf);
    r.Z_experiment.push_back(Zexp);
    r.max_rel_diff = std::max(r.max_rel_diff, std::abs(Z - Zexp) / Zexp);
    r.max_rel_diff_connected = std::max(r.max_rel_diff_connected, std::abs(Zc - Zexp) / Zexp);
    r.max_rel_diff_floor = std::max(r.max_rel_diff_floor, std::abs(Zf - Zexp) / Zexp);
  }
  r.seconds = seconds_since(t0);
  r.stats = s.stats();
  return r;
}

template HydrostaticResult run_hydrostatic_tank<2>(double, int, double, double);
template HydrostaticResult run_hydrostatic_tank<3>(double, int, double, double);
template DamBreakResult run_dam_break<2>(double, int, double, double, bool);
template DamBreakResult run_dam_break<3>(double, int, double, double, bool);

}  // namespace pbls
