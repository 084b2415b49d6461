/// @file quadratic.h
/// @brief The local quadratic S_j of an MLS fit, in Taylor form.
///
/// Thesis eq. 2.4 writes S = A + Bx + Cy + Dz + Exy + Fyz + Gxz + Hx^2 + Iy^2
/// + Jz^2 about the point x_j. We store the same polynomial as
///   S(d) = a + g . d + 1/2 d^T H d,      d = x - x_j (world units),
/// so that g = (B, C, D) is the gradient at x_j and H = [[2H, E, G], [E, 2I,
/// F], [G, F, 2J]] the Hessian. Layout of c[]: a, g_0..g_{D-1}, then the
/// Hessian's diagonal H_00..H_{D-1,D-1}, then its upper off-diagonal entries
/// in the order (0,1), (1,2), (0,2) (3D) or (0,1) (2D).
#pragma once

#include "pbls/core/types.h"

#include <cmath>

namespace pbls {

template <int D>
struct Quadratic {
  static constexpr int N = quadratic_size(D);
  float c[N] = {};

  /// Off-diagonal pair (a, b) of slot D + 1 + D + m.
  static constexpr int off_a(int m) { return D == 3 ? (m == 2 ? 0 : m) : 0; }
  static constexpr int off_b(int m) { return D == 3 ? (m == 2 ? 2 : m + 1) : 1; }

  float constant() const { return c[0]; }
  Vec<D> gradient0() const {
    Vec<D> g;
    for (int k = 0; k < D; ++k) g[k] = c[1 + k];
    return g;
  }
  Mat<D> hessian() const {
    Mat<D> h;
    for (int k = 0; k < D; ++k) h(k, k) = c[1 + D + k];
    for (int m = 0; m < sym_size(D) - D; ++m) {
      h(off_a(m), off_b(m)) = c[1 + 2 * D + m];
      h(off_b(m), off_a(m)) = c[1 + 2 * D + m];
    }
    return h;
  }

  /// S(d).
  float value(const Vec<D>& d) const {
    float s = c[0];
    for (int k = 0; k < D; ++k) s += d[k] * (c[1 + k] + 0.5f * c[1 + D + k] * d[k]);
    for (int m = 0; m < sym_size(D) - D; ++m) s += c[1 + 2 * D + m] * d[off_a(m)] * d[off_b(m)];
    return s;
  }
  /// grad S(d) = g + H d.
  Vec<D> gradient(const Vec<D>& d) const {
    Vec<D> g;
    for (int k = 0; k < D; ++k) g[k] = c[1 + k] + c[1 + D + k] * d[k];
    for (int m = 0; m < sym_size(D) - D; ++m) {
      const float h = c[1 + 2 * D + m];
      g[off_a(m)] += h * d[off_b(m)];
      g[off_b(m)] += h * d[off_a(m)];
    }
    return g;
  }
};

/// Mean curvature kappa = div(grad S / |grad S|) of a field with gradient g
/// and Hessian H at a point:
///   kappa = (|g|^2 tr H - g^T H g) / |g|^3,
/// the sum of the principal curvatures (2/r on a sphere of radius r, 1/r on a
/// circle). With g = (B, C, D) and H as above this is
///   2 (B^2 (I + J) + C^2 (H + J) + D^2 (H + I) - BCE - CDF - BDG) / |g|^3;
/// the thesis' printed eq. 2.6 has D^2 F for D^2 H and swaps F and G in the
/// cross terms (docs/method.md sec. 1.6). Returns 0 where |g| vanishes.
template <int D>
inline float mean_curvature(const Vec<D>& g, const Mat<D>& H) {
  const float g2 = g.squaredNorm();
  if (!(g2 > 1e-20f)) return 0.0f;
  const float num = g2 * H.trace() - g.dot(H * g);
  return num / (g2 * std::sqrt(g2));
}

}  // namespace pbls
