#include "pbls/mesh/accuracy.h"

#include "pbls/base/error.h"
#include "pbls/mesh/repair.h"
#include "pbls/base/rng.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

namespace pbls {

namespace {

// Random point of a random face, the face chosen with probability
// proportional to its area.
struct SurfaceSampler {
  const TriangleMesh& mesh;
  std::vector<double> cumulative;
  explicit SurfaceSampler(const TriangleMesh& m) : mesh(m), cumulative(m.faces.size()) {
    double a = 0.0;
    for (size_t f = 0; f < m.faces.size(); ++f) cumulative[f] = a += m.area(f);
  }
  std::pair<Vec3d, size_t> sample(Rng& rng) const {
    const double x = rng.uniform_double() * cumulative.back();
    const size_t f = size_t(std::upper_bound(cumulative.begin(), cumulative.end(), x) - cumulative.begin());
    const size_t face = std::min(f, cumulative.size() - 1);
    double u = rng.uniform_double(), v = rng.uniform_double();
    if (u + v > 1.0) u = 1.0 - u, v = 1.0 - v;
    const Vec3d p = mesh.corner(face, 0) + u * (mesh.corner(face, 1) - mesh.corner(face, 0)) +
                    v * (mesh.corner(face, 2) - mesh.corner(face, 0));
    return {p, face};
  }
};

}  // namespace

ZeroSetReport measure_zero_set(const LevelSet<3>& ls, const MeshDistance& md, double spacing,
                               const ZeroSetParams& params) {
  if (!(spacing > 0.0)) throw Error("zero-set accuracy: spacing must be positive");
  const TriangleMesh& mesh = md.mesh();
  const SurfaceSampler sampler(mesh);
  // Boundary edges as zero-area triangles (a, b, a): the BVH's closest
  // point then is the nearest point of the nearest boundary edge.
  const FaceAdjacency adj = face_adjacency(mesh);
  TriangleMesh rims;
  rims.vertices = mesh.vertices;
  for (size_t f = 0; f < mesh.faces.size(); ++f)
    for (int k = 0; k < 3; ++k)
      if (adj.neighbor[f][size_t(k)] == FaceAdjacency::kBoundary)
        rims.faces.push_back({mesh.faces[f][size_t(k)], mesh.faces[f][size_t((k + 1) % 3)], mesh.faces[f][size_t(k)]});
  const TriangleBvh rim_bvh = rims.faces.empty() ? TriangleBvh() : TriangleBvh(rims);
  const double margin2 = std::pow(params.hole_margin * spacing, 2);
  auto near_hole = [&](const Vec3d& x) { return !rims.faces.empty() && rim_bvh.closest(x).dist2 < margin2; };
  // A hole's surface is where the winding number passes 1/2; points of the
  // zero set on it have w near 1/2, points off the mesh elsewhere have w
  // near 0 or 1 (exactly, away from holes).
  auto on_hole_surface = [&](const Vec3d& x) { return !rims.faces.empty() && std::abs(md.winding_number(x) - 0.5) < 0.25; };

  ZeroSetReport rep;
  // Zero set to mesh. -1: did not converge; -2: on a hole.
  std::vector<double> dist(params.seeds, -1.0);
  const double tol = params.tolerance * spacing;
  tbb::parallel_for(size_t(0), params.seeds, [&](size_t i) {
    Rng rng(params.seed, i);
    const auto [p, face] = sampler.sample(rng);
    const Vec3d n = mesh.area_vector(face).normalized();
    Vec3f x = (p + n * (spacing * (2.0 * rng.uniform_double() - 1.0))).cast<float>();
    for (int it = 0; it < params.max_iterations; ++it) {
      const DolbowSample<3> d = ls.dolbow<kValue | kGradient>(x);
      if (!d.valid()) return;
      if (std::abs(d.value) < tol) {
        const Vec3d xd = x.cast<double>();
        dist[i] = near_hole(xd) || on_hole_surface(xd) ? -2.0 : md.closest(xd).distance() / spacing;
        return;
      }
      const float g2 = d.gradient.squaredNorm();
      if (!(g2 > 1e-12f)) return;
      Vec3f step = d.gradient * (d.value / g2);
      const float len = step.norm();
      if (len > float(spacing)) step *= float(spacing) / len;
      x -= step;
    }
  });
  std::vector<double> ok;
  rep.seeds = params.seeds;
  for (double d : dist) {
    if (d == -2.0) ++rep.at_holes;
    if (d >= 0.0) ok.push_back(d);
  }
  rep.converged = ok.size() + rep.at_holes;
  if (!ok.empty()) {
    std::sort(ok.begin(), ok.end());
    rep.max = ok.back();
    double s = 0.0;
    for (double d : ok) s += d;
    rep.mean = s / double(ok.size());
    rep.p99 = ok[std::min(ok.size() - 1, size_t(0.99 * double(ok.size())))];
  }

  // Mesh to zero set.
  std::vector<double> md_dist(params.mesh_samples, 0.0);
  tbb::parallel_for(size_t(0), params.mesh_samples, [&](size_t i) {
    Rng rng(params.seed ^ 0x5a5a5a5aull, i);
    const Vec3d xd = sampler.sample(rng).first;
    if (near_hole(xd)) {
      md_dist[i] = -1.0;
      return;
    }
    const Vec3f x = xd.cast<float>();
    const DolbowSample<3> d = ls.dolbow<kValue | kGradient>(x);
    const float g = d.gradient.norm();
    md_dist[i] = d.valid() && g > 1e-6f ? double(std::abs(d.value) / g) / spacing
                                         : std::numeric_limits<double>::infinity();
  });
  rep.mesh_samples = params.mesh_samples;
  double s = 0.0;
  for (double d : md_dist) {
    if (d == -1.0) {
      ++rep.mesh_at_holes;
      continue;
    }
    if (!std::isfinite(d)) {
      ++rep.unsupported;
      rep.mesh_max = d;
      continue;
    }
    rep.mesh_max = std::max(rep.mesh_max, d);
    s += d;
  }
  const size_t finite = rep.mesh_samples - rep.unsupported - rep.mesh_at_holes;
  rep.mesh_mean = finite ? s / double(finite) : 0.0;
  return rep;
}

}  // namespace pbls
