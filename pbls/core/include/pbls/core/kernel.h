/// @file kernel.h
/// @brief The Wendland C2 kernel of thesis eq. 2.2.
///
/// w(r) = (1 - r/R)^4 (4 r/R + 1) for r < R, else 0. It is compactly
/// supported, positive, C2 at r = 0 and at r = R, and w(0) = 1.
#pragma once

namespace pbls {

/// Kernel as a function of the normalised distance q = r / R.
inline float wendland_q(float q) {
  if (q >= 1.0f) return 0.0f;
  const float a = 1.0f - q;
  const float a2 = a * a;
  return a2 * a2 * (4.0f * q + 1.0f);
}
inline double wendland_q(double q) {
  if (q >= 1.0) return 0.0;
  const double a = 1.0 - q;
  const double a2 = a * a;
  return a2 * a2 * (4.0 * q + 1.0);
}

/// d w / d q, used where the exact derivative of a Dolbow sum is needed:
/// -20 q (1 - q)^3.
inline float wendland_dq(float q) {
  if (q >= 1.0f) return 0.0f;
  const float a = 1.0f - q;
  return -20.0f * q * a * a * a;
}

/// Kernel of eq. 2.2 at distance r for kernel radius R.
inline float wendland(float r, float R) { return wendland_q(r / R); }

}  // namespace pbls
