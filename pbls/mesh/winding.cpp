#include "pbls/mesh/winding.h"

#include "pbls/base/error.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <cmath>
#include <numbers>

namespace pbls {

double winding_number_brute_force(const TriangleMesh& mesh, const Vec3d& q) {
  double sum = 0.0;
  for (size_t f = 0; f < mesh.faces.size(); ++f)
    sum += triangle_solid_angle(mesh.corner(f, 0) - q, mesh.corner(f, 1) - q, mesh.corner(f, 2) - q);
  return sum / (4.0 * std::numbers::pi);
}

FastWinding::FastWinding(const TriangleBvh& bvh, const WindingParams& params) : bvh_(&bvh), params_(params) {
  if (params.order < 0 || params.order > 2) throw Error("fast winding numbers: order must be 0, 1 or 2");
  if (!(params.beta > 0.0)) throw Error("fast winding numbers: beta must be positive");
  const auto& nodes = bvh.nodes();
  moments_.resize(nodes.size());
  // Each node sums its own triangle range: O(n log n) in all, and exact
  // (no shifting of child moments, whose round-off would grow with depth).
  tbb::parallel_for(tbb::blocked_range<size_t>(0, nodes.size(), 64), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t i = r.begin(); i != r.end(); ++i) {
      const auto& node = nodes[i];
      Moments& mo = moments_[i];
      double area = 0.0;
      Vec3d weighted = Vec3d::Zero();
      for (uint32_t t = node.begin; t < node.end; ++t) {
        const double at = 0.5 * (bvh.b(t) - bvh.a(t)).cross(bvh.c(t) - bvh.a(t)).norm();
        area += at;
        weighted += at * (bvh.a(t) + bvh.b(t) + bvh.c(t)) / 3.0;
      }
      // A node of zero total area contributes nothing; its box centre keeps
      // the sphere test meaningful.
      mo.center = area > 0.0 ? Vec3d(weighted / area) : Vec3d(0.5 * (node.lo + node.hi));
      mo.n.setZero();
      mo.m.setZero();
      for (auto& ti : mo.t) ti.setZero();
      double r2 = 0.0;
      for (uint32_t t = node.begin; t < node.end; ++t) {
        const Vec3d y[3] = {bvh.a(t) - mo.center, bvh.b(t) - mo.center, bvh.c(t) - mo.center};
        for (const Vec3d& v : y) r2 = std::max(r2, v.squaredNorm());
        const Vec3d at = 0.5 * (y[1] - y[0]).cross(y[2] - y[0]);
        const Vec3d ct = (y[0] + y[1] + y[2]) / 3.0;
        mo.n += at;
        mo.m += at * ct.transpose();
        const Vec3d s = y[0] + y[1] + y[2];
        const Eigen::Matrix3d second =
            (y[0] * y[0].transpose() + y[1] * y[1].transpose() + y[2] * y[2].transpose() + s * s.transpose()) / 12.0;
        for (int k = 0; k < 3; ++k) mo.t[size_t(k)] += at[k] * second;
      }
      mo.radius2 = r2;
    }
  });
}

double FastWinding::evaluate(const Vec3d& q, WindingStats* stats) const {
  if (!bvh_) throw Error("fast winding numbers: not initialised");
  const auto& nodes = bvh_->nodes();
  const double beta2 = params_.beta * params_.beta;
  const int order = params_.order;
  double sum_far = 0.0, sum_exact = 0.0;
  uint32_t stack[2 * 64 + 2];
  int sp = 0;
  stack[sp++] = 0;
  size_t far = 0, exact = 0;
  while (sp > 0) {
    const uint32_t i = stack[--sp];
    const Moments& mo = moments_[i];
    const Vec3d d = mo.center - q;
    const double rho2 = d.squaredNorm();
    if (rho2 > beta2 * mo.radius2) {
      // Taylor terms of n . grad G about the node centre (header comment).
      const double inv2 = 1.0 / rho2;
      const double inv = std::sqrt(inv2);
      const double inv3 = inv * inv2, inv5 = inv3 * inv2;
      double w = mo.n.dot(d) * inv3;
      if (order >= 1) w += mo.m.trace() * inv3 - 3.0 * d.dot(mo.m * d) * inv5;
      if (order >= 2) {
        double s1 = 0.0, s2 = 0.0, s3 = 0.0;
        for (int k = 0; k < 3; ++k) {
          const Vec3d td = mo.t[size_t(k)] * d;
          s1 += td[k];
          s2 += d[k] * mo.t[size_t(k)].trace();
          s3 += d[k] * d.dot(td);
        }
        w += 0.5 * (-3.0 * (2.0 * s1 + s2) * inv5 + 15.0 * s3 * inv5 * inv2);
      }
      sum_far += w;
      ++far;
      continue;
    }
    const auto& node = nodes[i];
    if (node.leaf()) {
      for (uint32_t t = node.begin; t < node.end; ++t)
        sum_exact += triangle_solid_angle(bvh_->a(t) - q, bvh_->b(t) - q, bvh_->c(t) - q);
      exact += node.end - node.begin;
      continue;
    }
    stack[sp++] = node.right;
    stack[sp++] = i + 1;
  }
  if (stats) {
    stats->far_nodes += far;
    stats->exact_triangles += exact;
  }
  // Far terms already carry the 1/(4 pi) of grad G except for that factor;
  // exact terms are solid angles.
  return (sum_far + sum_exact) / (4.0 * std::numbers::pi);
}

}  // namespace pbls
