/// @file particles.h
/// @brief The state of a particle fluid (thesis ch. 7, sec. 7.4 to 7.6):
/// positions, velocities, density, pressure and a kernel radius per particle.
///
/// Layout: one array per quantity (structure of arrays). Velocity is stored
/// per component, std::array<std::vector<double>, D>, the layout the MLS
/// operators of poisson.h act on (G_k u_k, project_velocity), so a step never
/// repacks it. Positions are double for the reason given in poisson.h.
///
/// Invariant (checked by validate): every array has size(), every value is
/// finite, density and radius are > 0. Pressure is a derived quantity (an
/// equation of state or a solve writes it) and may be any finite value.
#pragma once

#include "pbls/core/types.h"

#include <array>
#include <string>
#include <vector>

namespace pbls {

template <int D>
struct FluidParticles {
  std::vector<VecD<D>> position;
  std::array<std::vector<double>, D> velocity;  ///< velocity[k][i]: component k of particle i
  std::vector<double> density;                  ///< rho_i, > 0
  std::vector<double> pressure;                 ///< p_i
  std::vector<double> radius;                   ///< kernel radius R_i of particle i's MLS fit, > 0

  size_t size() const { return position.size(); }

  /// Velocity of particle i as a vector.
  VecD<D> velocity_of(size_t i) const {
    VecD<D> v;
    for (int k = 0; k < D; ++k) v[k] = velocity[k][i];
    return v;
  }
  void set_velocity(size_t i, const VecD<D>& v) {
    for (int k = 0; k < D; ++k) velocity[k][i] = v[k];
  }
};

/// Particles at `positions`, at rest, with density rho0, pressure 0 and
/// kernel radius `radius` each. Throws pbls::Error (naming the particle) for
/// a non-finite position, or for rho0 or radius not positive and finite.
template <int D>
FluidParticles<D> make_fluid_particles(std::vector<VecD<D>> positions, double rho0, double radius);

/// Checks the invariant above; throws pbls::Error naming `where`, the
/// quantity and the first offending particle index, e.g.
/// "fluid step: velocity of particle 17 is not finite (component 1 = nan)".
template <int D>
void validate(const FluidParticles<D>& particles, const std::string& where);

}  // namespace pbls
