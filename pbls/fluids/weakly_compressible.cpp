// Weakly compressible particle fluid (weakly_compressible.h).
#include "pbls/fluids/weakly_compressible.h"
#include "pbls/base/format.h"

#include "pbls/base/error.h"
#include "pbls/base/timing.h"

#include <cmath>
#include <numbers>
#include <sstream>

namespace pbls {

void EquationOfState::check() const {
  if (!(rest_density > 0.0) || !std::isfinite(rest_density))
    throw Error("equation of state: rest density must be positive and finite, got " + format_number(rest_density));
  if (!(sound_speed > 0.0) || !std::isfinite(sound_speed))
    throw Error("equation of state: sound speed must be positive and finite, got " + format_number(sound_speed));
  if (kind == Kind::Tait && (!(gamma >= 1.0) || !std::isfinite(gamma)))
    throw Error("equation of state: Tait exponent must be >= 1, got " + format_number(gamma));
}

double EquationOfState::pressure(double rho) const {
  const double c2 = sound_speed * sound_speed;
  if (kind == Kind::Linear) return c2 * (rho - rest_density);  // eq. 7.10
  const double b = c2 * rest_density / gamma;
  return b * (std::pow(rho / rest_density, gamma) - 1.0);
}

double EquationOfState::slope(double rho) const {
  const double c2 = sound_speed * sound_speed;
  if (kind == Kind::Linear) return c2;
  return c2 * std::pow(rho / rest_density, gamma - 1.0);
}

template <int D>
PressureStep<D> weakly_compressible_step(const EquationOfState& eos) {
  eos.check();
  return [eos](FluidParticles<D>& f, const StepContext<D>& ctx) {
    const size_t n = f.size();
    // Eq. 7.9: div u at each particle over particles and mirrored ghosts.
    const auto u = ctx.extend(f.velocity);
    std::vector<double> div(n, 0.0);
    for (int k = 0; k < D; ++k) {
      const std::vector<double> g = ctx.apply(ctx.ops.gradient[k], u[k]);
      for (size_t i = 0; i < n; ++i) div[i] += g[i];
    }
    for (size_t i = 0; i < n; ++i) {
      f.density[i] *= 1.0 - ctx.dt * div[i];
      if (!(f.density[i] > 0.0) || !std::isfinite(f.density[i]))
        throw Error("weakly compressible step: density of particle " + std::to_string(i) + " became " +
                    format_number(f.density[i]) + " (dt div u = " + format_number(ctx.dt * div[i]) + "): reduce dt or raise c");
      f.pressure[i] = eos.pressure(f.density[i]);  // eq. 7.10
    }
    // Eq. 7.8: u -= dt grad p / rho.
    const std::vector<double> p = ctx.extend(f.pressure);
    for (int k = 0; k < D; ++k) {
      const std::vector<double> g = ctx.apply(ctx.ops.gradient[k], p);
      for (size_t i = 0; i < n; ++i) f.velocity[k][i] -= ctx.dt * g[i] / f.density[i];
    }
  };
}

namespace {

ColumnSample sample(const FluidParticles<2>& f, double t, double rho0) {
  ColumnSample s;
  s.time = t;
  double sum_y = 0.0, sum_u2 = 0.0;
  for (size_t i = 0; i < f.size(); ++i) {
    const double u2 = f.velocity_of(i).squaredNorm();
    sum_u2 += u2;
    s.max_velocity = std::max(s.max_velocity, std::sqrt(u2));
    s.top = std::max(s.top, f.position[i][1]);
    sum_y += f.position[i][1];
    s.density_error_max = std::max(s.density_error_max, std::abs(f.density[i] / rho0 - 1.0));
  }
  s.rms_velocity = std::sqrt(sum_u2 / double(f.size()));
  s.mean_height = 2.0 * sum_y / double(f.size());
  return s;
}

}  // namespace

StandingColumnResult run_standing_column(const StandingColumnParams& p) {
  p.eos.check();
  if (!(p.spacing > 0.0) || !(p.width >= 4 * p.spacing) || !(p.height >= 4 * p.spacing))
    throw Error("standing column: needs spacing > 0 and a column at least 4 spacings wide and high");
  if (!(p.cfl > 0.0 && p.cfl <= 1.0)) throw Error("standing column: cfl must lie in (0, 1]");
  if (!(p.end_time > 0.0) || !(p.sample_interval > 0.0) || !(p.gravity >= 0.0))
    throw Error("standing column: end time, sample interval must be positive, gravity >= 0");
  const double h = p.spacing, rho0 = p.eos.rest_density;
  const int nx = int(std::lround(p.width / h)), ny = int(std::lround(p.height / h));
  std::vector<VecD<2>> pts =
      jittered_lattice<2>(VecD<2>(0.5 * h, 0.5 * h), h, Eigen::Vector2i(nx, ny), p.jitter, p.seed, true, false);
  FluidParticles<2> f = make_fluid_particles<2>(std::move(pts), rho0, p.radius_over_h * h);
  if (p.hydrostatic_start) {
    // Invert the EOS for p = rho0 g (H - y): linear, rho = rho0 + p / c^2;
    // Tait, rho = rho0 (1 + p / B)^(1 / gamma).
    for (size_t i = 0; i < f.size(); ++i) {
      const double ph = rho0 * p.gravity * std::max(0.0, p.height - f.position[i][1]);
      const double c2 = p.eos.sound_speed * p.eos.sound_speed;
      f.density[i] = p.eos.kind == EquationOfState::Kind::Linear
                         ? rho0 + ph / c2
                         : rho0 * std::pow(1.0 + ph * p.eos.gamma / (c2 * rho0), 1.0 / p.eos.gamma);
      f.pressure[i] = p.eos.pressure(f.density[i]);
    }
  }
  // The box: walls at x = 0, x = W and y = 0; the top is open.
  const BoxWalls<2> walls(VecD<2>(0.0, 0.0), VecD<2>(p.width, 1e6), p.walls, {true, true, true, false},
                          p.restitution);
  FluidStepParams<2> sp;
  sp.dt = p.cfl * std::min(h / p.eos.sound_speed, p.gravity > 0.0 ? std::sqrt(h / p.gravity) : 1e300);
  sp.gravity = VecD<2>(0.0, -p.gravity);
  sp.viscosity = p.viscosity;
  sp.mls.radius = p.radius_over_h * h;
  sp.mls.max_widening = p.max_widening;
  const PressureStep<2> pressure = weakly_compressible_step<2>(p.eos);

  StandingColumnResult r;
  r.dt = sp.dt;
  r.particles = f.size();
  r.samples.push_back(sample(f, 0.0, rho0));
  const auto t0 = Clock::now();
  const int steps = int(std::ceil(p.end_time / sp.dt - 1e-9));
  double next = p.sample_interval;
  for (int s = 1; s <= steps; ++s) {
    FluidParticles<2> before = f;
    try {
      const FluidStepStats st = fluid_step<2>(f, sp, pressure, &walls);
      r.max_widened = std::max(r.max_widened, st.widened_points);
    } catch (const Error& e) {
      r.failed = true;
      r.failure_time = (s - 1) * sp.dt;
      r.failure = e.what();
      f = std::move(before);
      break;
    }
    r.steps = s;
    const double t = s * sp.dt;
    if (t >= next - 1e-9 * sp.dt || s == steps) {
      r.samples.push_back(sample(f, t, rho0));
      while (next <= t + 1e-9 * sp.dt) next += p.sample_interval;
    }
  }
  r.seconds = seconds_since(t0);
  r.seconds_per_step = r.steps > 0 ? r.seconds / r.steps : 0.0;
  r.final_state = std::move(f);
  return r;
}

AcousticWaveResult run_acoustic_wave(const AcousticWaveParams& p) {
  if (p.n < 8 || !(p.sound_speed > 0.0) || !(p.amplitude > 0.0) || !(p.end_time > 0.0))
    throw Error("acoustic wave: needs n >= 8, positive sound speed, amplitude and end time");
  const double h = 1.0 / p.n, c = p.sound_speed, A = p.amplitude, k = 2.0 * std::numbers::pi, rho0 = 1000.0;
  FluidParticles<2> f = make_fluid_particles<2>(
      jittered_lattice<2>(VecD<2>::Zero(), h, Eigen::Vector2i(p.n, p.n), p.jitter, p.seed, true, true), rho0, 2.5 * h);
  for (size_t i = 0; i < f.size(); ++i) f.density[i] = rho0 * (1.0 + A * std::sin(k * f.position[i][0]));
  FluidStepParams<2> sp;
  sp.dt = 0.25 * h / c;
  sp.mls.radius = 2.5 * h;
  sp.mls.periodic = true;
  const PeriodicBoundary<2> box(sp.mls.box);
  EquationOfState eos;
  eos.rest_density = rho0;
  eos.sound_speed = c;
  const PressureStep<2> step = weakly_compressible_step<2>(eos);
  AcousticWaveResult r;
  const auto t0 = Clock::now();
  const int steps = int(std::lround(p.end_time / sp.dt));
  const double half_period = 0.5 / c;  // wavelength 1
  int next = 1;
  for (int s = 1; s <= steps; ++s) {
    try {
      fluid_step<2>(f, sp, step, &box);
    } catch (const Error& e) {
      r.failed = true;
      r.failure = e.what();
      break;
    }
    r.steps = s;
    const double t = s * sp.dt;
    for (size_t i = 0; i < f.size(); ++i)
      r.max_amplitude = std::max(r.max_amplitude, std::abs(f.density[i] / rho0 - 1.0) / A);
    if (s == int(std::lround(next * half_period / sp.dt))) {
      ++next;
      for (size_t i = 0; i < f.size(); ++i)
        r.phase_error = std::max(r.phase_error, std::abs((f.density[i] / rho0 - 1.0) / A -
                                                         std::sin(k * f.position[i][0]) * std::cos(c * k * t)));
    }
  }
  r.seconds = seconds_since(t0);
  return r;
}

#define PBLS_WCSPH_INSTANTIATE(D) template PressureStep<D> weakly_compressible_step<D>(const EquationOfState&);

PBLS_WCSPH_INSTANTIATE(1)
PBLS_WCSPH_INSTANTIATE(2)
PBLS_WCSPH_INSTANTIATE(3)

}  // namespace pbls
