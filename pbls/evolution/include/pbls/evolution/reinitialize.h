/// @file reinitialize.h
/// @brief Reinitialisation by the PDE phi_t + S(phi_0)(|grad phi| - 1) = 0
/// (thesis sec. 3.1, eq. 3.1), kept for comparison with marching.
///
/// Semi-Lagrangian, as the thesis describes: along the characteristics
/// dx/dtau = S n, n = grad phi / |grad phi|, the equation reads
/// d phi / dtau = S, so one pseudo-time step is
///   phi_i <- phi(x_i - S_i dtau n_i) + S_i dtau,
/// "looking towards the interface along the gradient and interpolating":
/// the departure value is the Dolbow interpolant (eq. 2.9) of the current
/// values and n_i the Dolbow gradient at x_i (eq. 2.11). S is the smoothed
/// sign S = phi_0 / sqrt(phi_0^2 + eps^2) of the values before the first
/// step, eps = R / 2, so points near the interface move little. A departure
/// point outside the level set's support keeps the old value. Points do not
/// move; every step refits.
///
/// The thesis' caveat holds and the tests show it: where the data's
/// gradient has the wrong sign, values flow towards the interface instead of
/// away, and the interface itself drifts by O(dtau) per step wherever the
/// interpolant is not already a distance (marching, by contrast, keeps the
/// zero set where projection put it).
#pragma once

#include "pbls/core/level_set.h"

namespace pbls {

struct ReinitParams {
  int iterations = 20;
  float step = 0.25f;      ///< dtau, times the level set's radius R
  float sign_width = 0.5f; ///< eps of the smoothed sign, times R
};

struct ReinitReport {
  int iterations = 0;
  float last_change = 0.0f;  ///< largest |change| of a value in the last iteration
  size_t kept = 0;           ///< departure points without support, summed over iterations
};

/// Throws pbls::Error for non-positive iterations, step or sign width.
template <int D>
ReinitReport reinitialize(LevelSet<D>& ls, const ReinitParams& params = {});

extern template ReinitReport reinitialize(LevelSet<2>&, const ReinitParams&);
extern template ReinitReport reinitialize(LevelSet<3>&, const ReinitParams&);

}  // namespace pbls
