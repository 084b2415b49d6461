// Particle state of the fluid chapter (particles.h).
#include "pbls/fluids/particles.h"
#include "pbls/base/format.h"

#include "pbls/base/error.h"

#include <cmath>
#include <sstream>

namespace pbls {

template <int D>
FluidParticles<D> make_fluid_particles(std::vector<VecD<D>> positions, double rho0, double radius) {
  if (!(rho0 > 0.0) || !std::isfinite(rho0))
    throw Error("fluid particles: rest density must be positive and finite, got " + format_number(rho0));
  if (!(radius > 0.0) || !std::isfinite(radius))
    throw Error("fluid particles: kernel radius must be positive and finite, got " + format_number(radius));
  FluidParticles<D> f;
  const size_t n = positions.size();
  f.position = std::move(positions);
  for (int k = 0; k < D; ++k) f.velocity[k].assign(n, 0.0);
  f.density.assign(n, rho0);
  f.pressure.assign(n, 0.0);
  f.radius.assign(n, radius);
  validate(f, "fluid particles");
  return f;
}

template <int D>
void validate(const FluidParticles<D>& f, const std::string& where) {
  const size_t n = f.size();
  auto sized = [&](size_t m, const char* what) {
    if (m != n)
      throw Error(where + ": " + what + " has " + std::to_string(m) + " entries for " + std::to_string(n) +
                  " particles");
  };
  for (int k = 0; k < D; ++k) sized(f.velocity[k].size(), "velocity");
  sized(f.density.size(), "density");
  sized(f.pressure.size(), "pressure");
  sized(f.radius.size(), "radius");
  const std::string at = ": ";
  for (size_t i = 0; i < n; ++i) {
    const std::string p = " of particle " + std::to_string(i);
    for (int k = 0; k < D; ++k) {
      if (!std::isfinite(f.position[i][k]))
        throw Error(where + at + "position" + p + " is not finite (component " + std::to_string(k) + " = " +
                    format_number(f.position[i][k]) + ")");
      if (!std::isfinite(f.velocity[k][i]))
        throw Error(where + at + "velocity" + p + " is not finite (component " + std::to_string(k) + " = " +
                    format_number(f.velocity[k][i]) + ")");
    }
    if (!(f.density[i] > 0.0) || !std::isfinite(f.density[i]))
      throw Error(where + at + "density" + p + " must be positive and finite, got " + format_number(f.density[i]));
    if (!std::isfinite(f.pressure[i])) throw Error(where + at + "pressure" + p + " is not finite");
    if (!(f.radius[i] > 0.0) || !std::isfinite(f.radius[i]))
      throw Error(where + at + "kernel radius" + p + " must be positive and finite, got " + format_number(f.radius[i]));
  }
}

#define PBLS_PARTICLES_INSTANTIATE(D)                                                                \
  template FluidParticles<D> make_fluid_particles<D>(std::vector<VecD<D>>, double, double);          \
  template void validate<D>(const FluidParticles<D>&, const std::string&);

PBLS_PARTICLES_INSTANTIATE(1)
PBLS_PARTICLES_INSTANTIATE(2)
PBLS_PARTICLES_INSTANTIATE(3)

}  // namespace pbls
