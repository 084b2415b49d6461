#include "pbls/evolution/surface_samples.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <cmath>

namespace pbls {

template <int D>
void SurfaceSamples<D>::compact(const std::vector<char>& keep) {
  size_t o = 0;
  for (size_t i = 0; i < size(); ++i) {
    if (!keep[i]) continue;
    for (int k = 0; k < D; ++k) {
      pos[k][o] = pos[k][i];
      normal[k][o] = normal[k][i];
    }
    generation[o] = generation[i];
    ++o;
  }
  for (int k = 0; k < D; ++k) {
    pos[k].resize(o);
    normal[k].resize(o);
  }
  generation.resize(o);
}

template <int D>
PointCloud<D> SurfaceSamples<D>::as_cloud() const {
  PointCloud<D> c;
  c.pos = pos;
  c.value.assign(size(), 0.0f);
  return c;
}

template <int D>
std::vector<float> estimate_curvatures(const SurfaceSamples<D>& P, float radius) {
  std::vector<float> kappa(P.size(), 0.0f);
  if (P.empty()) return kappa;
  PointCloud<D> pc = P.as_cloud();
  NeighborGrid<D> grid;
  const std::vector<uint32_t> orig = grid.sort(pc, radius);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, P.size(), 512), [&](const tbb::blocked_range<size_t>& range) {
    std::vector<uint32_t> nb;
    for (size_t i = range.begin(); i != range.end(); ++i) {
      const Vec<D> p = P.position(i), n = P.normal_of(i);
      grid.radius_query(pc, p, radius, nb);
      double sum = 0.0;
      int count = 0;
      for (uint32_t s : nb) {
        const uint32_t j = orig[s];
        if (j == i) continue;
        const Vec<D> m = P.normal_of(j);
        if (n.dot(m) <= 0.5f) continue;
        const Vec<D> d = P.position(j) - p;
        const float d2 = d.squaredNorm();
        if (!(d2 > 0.0f)) continue;
        sum += double((m - n).dot(d)) / double(d2);
        ++count;
      }
      kappa[i] = count > 0 ? float(sum / count) : 0.0f;
    }
  });
  return kappa;
}

template <int D>
bool project_to_zero_set(const LevelSet<D>& ls, Vec<D>& x, Vec<D>* normal, const ProjectionParams& params,
                         int* iterations, float* residual, bool* float_limited) {
  const float R = ls.radius();
  const float tol = params.tolerance * R;
  const float max_step = params.max_step * R;
  if (float_limited) *float_limited = false;
  for (int it = 0; it <= params.max_iterations; ++it) {
    const DolbowSample<D> s = ls.template dolbow<kValue | kGradient>(x);
    if (!s.valid()) return false;
    const float g2 = s.gradient.squaredNorm();
    if (!(g2 > 1e-12f)) return false;
    const bool done = std::abs(s.value) <= tol;
    Vec<D> step = (-s.value / g2) * s.gradient;
    const float len = step.norm();
    // A step below the float spacing of x cannot move it: the projection
    // has reached the resolution of the coordinates.
    const float ulp = 4.0f * std::numeric_limits<float>::epsilon() * std::max(x.cwiseAbs().maxCoeff(), R);
    const bool stuck = !done && len <= ulp;
    if (done || stuck) {
      if (normal) *normal = s.gradient / std::sqrt(g2);
      if (iterations) *iterations = it;
      if (residual) *residual = std::abs(s.value);
      if (float_limited) *float_limited = stuck;
      return true;
    }
    if (it == params.max_iterations) break;
    if (len > max_step) step *= max_step / len;
    x += step;
  }
  return false;
}

template <int D>
std::vector<uint32_t> near_interface_points(const LevelSet<D>& ls) {
  const PointCloud<D>& c = ls.points();
  const size_t n = c.size();
  std::vector<char> near(n, 0);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 1024), [&](const tbb::blocked_range<size_t>& range) {
    for (size_t i = range.begin(); i != range.end(); ++i) {
      const float vi = c.value[i];
      if (vi == 0.0f) {
        near[i] = 1;
        continue;
      }
      const bool inside = vi < 0.0f;
      const Vec<D> x = c.position(i);
      const float r = ls.point_radius(i);
      const float r2 = r * r;
      bool found = false;
      ls.grid().for_each_range(x, r, [&](uint32_t b, uint32_t e) {
        for (uint32_t j = b; j < e && !found; ++j)
          if ((c.value[j] < 0.0f) != inside && dist2_to(c, j, x) < r2) found = true;
      });
      near[i] = found;
    }
  });
  std::vector<uint32_t> out;
  for (size_t i = 0; i < n; ++i)
    if (near[i]) out.push_back(uint32_t(i));
  return out;
}

template <int D>
SurfaceSamples<D> project_near_interface(const LevelSet<D>& ls, const ProjectionParams& params,
                                         ProjectionReport* report, std::vector<uint32_t>* origin,
                                         uint32_t generation) {
  const std::vector<uint32_t> cand = near_interface_points(ls);
  const size_t m = cand.size();
  std::vector<Vec<D>> px(m), pn(m);
  std::vector<int> iters(m, -1);
  std::vector<float> res(m, 0.0f);
  std::vector<char> limited(m, 0);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, m, 256), [&](const tbb::blocked_range<size_t>& range) {
    for (size_t k = range.begin(); k != range.end(); ++k) {
      Vec<D> x = ls.points().position(cand[k]);
      Vec<D> nrm;
      int it = 0;
      float r = 0.0f;
      bool lim = false;
      if (project_to_zero_set(ls, x, &nrm, params, &it, &r, &lim)) {
        px[k] = x;
        pn[k] = nrm;
        iters[k] = it;
        res[k] = r;
        limited[k] = lim;
      }
    }
  });
  SurfaceSamples<D> P;
  P.reserve(m);
  ProjectionReport rep;
  rep.candidates = m;
  if (origin) origin->clear();
  for (size_t k = 0; k < m; ++k) {
    if (iters[k] < 0) {
      ++rep.failed;
      continue;
    }
    P.push_back(px[k], pn[k], generation);
    if (origin) origin->push_back(cand[k]);
    ++rep.projected;
    rep.float_limited += size_t(limited[k]);
    rep.max_iterations = std::max(rep.max_iterations, iters[k]);
    rep.max_residual = std::max(rep.max_residual, res[k]);
  }
  if (report) *report = rep;
  return P;
}

template std::vector<float> estimate_curvatures(const SurfaceSamples<2>&, float);
template std::vector<float> estimate_curvatures(const SurfaceSamples<3>&, float);
template struct SurfaceSamples<2>;
template struct SurfaceSamples<3>;
template bool project_to_zero_set(const LevelSet<2>&, Vec<2>&, Vec<2>*, const ProjectionParams&, int*, float*, bool*);
template bool project_to_zero_set(const LevelSet<3>&, Vec<3>&, Vec<3>*, const ProjectionParams&, int*, float*, bool*);
template std::vector<uint32_t> near_interface_points(const LevelSet<2>&);
template std::vector<uint32_t> near_interface_points(const LevelSet<3>&);
template SurfaceSamples<2> project_near_interface(const LevelSet<2>&, const ProjectionParams&, ProjectionReport*,
                                                  std::vector<uint32_t>*, uint32_t);
template SurfaceSamples<3> project_near_interface(const LevelSet<3>&, const ProjectionParams&, ProjectionReport*,
                                                  std::vector<uint32_t>*, uint32_t);

}  // namespace pbls
