/// @file winding.h
/// @brief Generalised winding numbers of triangle meshes (Jacobson, Kavan and
/// Sorkine-Hornung 2013), exact and hierarchical (Barill, Dickson, Schmidt,
/// Levin and Jacobson 2018, "Fast Winding Numbers for Soups and Clouds").
///
/// w(q) = (1 / 4 pi) sum_t Omega_t(q), Omega_t the signed solid angle of
/// triangle t seen from q. For a closed, outward-oriented mesh w is 1 inside
/// and 0 outside; across any triangle it jumps by exactly 1; over a hole it
/// varies smoothly, about 1/2 on the hole's plane. Thresholding w at 1/2 is
/// the inside test of the conversion: it needs no closed or manifold mesh.
///
/// The solid angle of a triangle with corners a, b, c relative to q is
/// (Van Oosterom and Strackee 1983)
///   tan(Omega / 2) = a . (b x c) / (|a||b||c| + (a . b)|c| + (b . c)|a| + (c . a)|b|),
/// evaluated with atan2 so that every quadrant is right.
///
/// Fast evaluation (Barill et al. 2018, sec. 3): w(q) = integral over the
/// surface of n(x) . grad G(x - q), with grad G(r) = r / (4 pi |r|^3). For a
/// BVH node whose bounding sphere (centre p, radius r_n, p the area-weighted
/// centroid of its triangles) is far from q, |q - p| > beta r_n, that gradient
/// is Taylor expanded about p; the node then contributes through its moments
///   N = sum_t a_t                        (order 0: a dipole),
///   M = sum_t a_t (c_t - p)^T            (order 1),
///   T_i = sum_t a_{t,i} C_t              (order 2),
/// where a_t is the triangle's area vector, c_t its centroid and C_t the
/// area-normalised second moment (1/12)(sum_v y_v y_v^T + (sum_v y_v)(sum_v y_v)^T),
/// y_v = v - p. Nearer nodes are opened; leaves are summed exactly. The
/// error falls like (1 / beta)^(order + 2) per node. Barill et al. use
/// beta = 2 for an accurate w; the conversion only thresholds w at 1/2, so
/// the default here is beta = 1.5, about 1.4x faster, with largest errors of
/// 2e-2 measured on fandisk, armadillo and elephant-with-holes (6e-3 with
/// beta = 2), still 25 times below what could change a sign.
#pragma once

#include "pbls/mesh/bvh.h"

#include <Eigen/Core>

#include <array>

namespace pbls {

/// Signed solid angle of the triangle (a, b, c), corners given relative to
/// the viewpoint. Positive when the viewpoint is behind it (on the side its
/// counter-clockwise normal points away from). In (-2 pi, 2 pi].
inline double triangle_solid_angle(const Vec3d& a, const Vec3d& b, const Vec3d& c) {
  const double la = a.norm(), lb = b.norm(), lc = c.norm();
  const double num = a.dot(b.cross(c));
  const double den = la * lb * lc + a.dot(b) * lc + b.dot(c) * la + c.dot(a) * lb;
  return 2.0 * std::atan2(num, den);
}

/// Exact winding number at q: the sum over every face (O(faces)).
double winding_number_brute_force(const TriangleMesh& mesh, const Vec3d& q);

struct WindingParams {
  int order = 2;       ///< 0, 1 or 2: terms of the far-field expansion
  double beta = 1.5;   ///< open a node when |q - p| <= beta r_n; +inf evaluates exactly
};

/// Per-query work, for benchmarks and tests.
struct WindingStats {
  size_t far_nodes = 0;
  size_t exact_triangles = 0;
};

class FastWinding {
 public:
  FastWinding() = default;
  /// Precomputes the moments of every node of `bvh`, which must outlive this.
  FastWinding(const TriangleBvh& bvh, const WindingParams& params = {});

  double operator()(const Vec3d& q) const { return evaluate(q, nullptr); }
  double evaluate(const Vec3d& q, WindingStats* stats) const;
  const WindingParams& params() const { return params_; }

 private:
  struct Moments {
    Vec3d center;
    double radius2 = 0.0;  // squared radius of the bounding sphere about center
    Vec3d n;               // order 0
    Eigen::Matrix3d m;     // order 1
    std::array<Eigen::Matrix3d, 3> t;  // order 2
  };
  const TriangleBvh* bvh_ = nullptr;
  WindingParams params_;
  std::vector<Moments> moments_;
};

}  // namespace pbls
