// The particle fluid's boundaries (fluid_solver_impl.h; docs/fluids.md
// sec. 3, steps 4 and 6): the walls' and obstacles' dummy particles on the
// fluid's lattice and their pressure (Adami, Hu and Adams 2012), the
// obstacles' distance and normal, the safety net that keeps a particle
// inside the walls and out of the obstacles after its move, and the
// inflows that emit new particles.
#include "fluid_solver_impl.h"

#include "pbls/base/error.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

namespace pbls {

using namespace fluid_detail;

template <int D>
void FluidSolver<D>::Impl::sample_boundary() {
  if (p.periodic) return;
  // Box walls: layers of the lattice aligned with each wall face, deep
  // enough to fill a fluid particle's support at the wall (docs/fluids.md sec. 3, item 4).
  const int layers = int(std::ceil(H / h));
  std::vector<VecD<D>> pts;
  for (int k = 0; k < D; ++k)
    for (int side = 0; side < 2; ++side) {
      if (!p.walls[2 * k + side]) continue;
      std::array<int, D> lo_i, hi_i, idx;
      for (int a = 0; a < D; ++a) {
        lo_i[a] = -layers;
        hi_i[a] = int(std::ceil((p.domain_hi[a] - p.domain_lo[a]) / h)) + layers - 1;
      }
      lo_i[k] = 0;
      hi_i[k] = layers - 1;
      idx = lo_i;
      while (true) {
        VecD<D> q;
        for (int a = 0; a < D; ++a) q[a] = p.domain_lo[a] + (idx[a] + 0.5) * h;
        q[k] = side == 0 ? p.domain_lo[k] - (idx[k] + 0.5) * h : p.domain_hi[k] + (idx[k] + 0.5) * h;
        pts.push_back(q);
        int a = 0;
        while (a < D && ++idx[a] > hi_i[a]) idx[a] = lo_i[a], ++a;
        if (a == D) break;
      }
    }
  // Obstacles: the lattice nodes within one support inside each solid.
  if (!p.obstacles.empty()) {
    std::array<int, D> lo_i, hi_i, idx;
    for (int a = 0; a < D; ++a) {
      lo_i[a] = -layers;
      hi_i[a] = int(std::ceil((p.domain_hi[a] - p.domain_lo[a]) / h)) + layers - 1;
    }
    idx = lo_i;
    while (true) {
      VecD<D> q;
      for (int a = 0; a < D; ++a) q[a] = p.domain_lo[a] + (idx[a] + 0.5) * h;
      for (size_t o = 0; o < p.obstacles.size(); ++o) {
        const double d = obstacle_distance(o, q);
        if (d <= 0.0 && d > -H) {
          pts.push_back(q);
          break;
        }
      }
      int a = 0;
      while (a < D && ++idx[a] > hi_i[a]) idx[a] = lo_i[a], ++a;
      if (a == D) break;
    }
  }
  // The faces' layers meet at the corners on the same lattice nodes:
  // keep one of each (positions compared to 1e-6 spacing).
  {
    std::vector<std::pair<std::array<long long, D>, size_t>> keys(pts.size());
    for (size_t i = 0; i < pts.size(); ++i) {
      for (int k = 0; k < D; ++k) keys[i].first[k] = std::llround(pts[i][k] / (1e-6 * h));
      keys[i].second = i;
    }
    std::sort(keys.begin(), keys.end());
    std::vector<VecD<D>> uniq;
    for (size_t i = 0; i < keys.size(); ++i)
      if (i == 0 || keys[i].first != keys[i - 1].first) uniq.push_back(pts[keys[i].second]);
    pts.swap(uniq);
  }
  const std::vector<uint32_t> perm = sort_by_cell(pts, bcell_start);
  bx.resize(pts.size());
  for (size_t i = 0; i < pts.size(); ++i) bx[i] = pts[perm[i]];
}

template <int D>
double FluidSolver<D>::Impl::obstacle_distance(size_t o, const VecD<D>& q) const {
  const double d = p.obstacles[o].distance(q);
  if (!std::isfinite(d))
    throw Error("fluid: obstacle " + std::to_string(o) + " (" + p.obstacles[o].name +
                "): distance is not finite at " + point_text<D>(q));
  return d;
}

template <int D>
VecD<D> FluidSolver<D>::Impl::obstacle_normal(size_t o, const VecD<D>& q) const {
  const FluidObstacle<D>& ob = p.obstacles[o];
  VecD<D> n;
  if (ob.normal) {
    n = ob.normal(q);
  } else {
    // Central differences at spacing / 4 (fluid_solver.h).
    const double e = 0.25 * h;
    for (int k = 0; k < D; ++k) {
      VecD<D> a = q, b = q;
      a[k] += e;
      b[k] -= e;
      n[k] = (ob.distance(a) - ob.distance(b)) / (2.0 * e);
    }
  }
  const double len = n.norm();
  return len > 0.0 ? VecD<D>(n / len) : n;
}

template <int D>
void FluidSolver<D>::Impl::boundary_pressure() {
  // The dummy wall particles' pressure (Adami, Hu and Adams 2012, eq. 27,
  // walls at rest): p_b = (sum_f p_f W_bf + g . sum_f rho_f (x_b - x_f)
  // W_bf) / sum_f W_bf, the fluid's pressure extrapolated with the
  // hydrostatic term, so that a wall holds a column at rest with the same
  // symmetric force the fluid uses between its own particles; rho_b from
  // the inverse of Tait's equation. Only the boundary particles some
  // fluid particle sees are evaluated (marked serially: deterministic).
  const double rho0 = p.density;
  if (!bx.empty()) {
    bactive.assign(bx.size(), 0);
    for (uint32_t b : bidx) bactive[b] = 1;
    bpres.resize(bx.size());
    brho2.resize(bx.size());
    parallel(bx.size(), [&](size_t b) {
      if (!bactive[b]) return;
      double sw = 0.0, sp = 0.0;
      for_near(bx[b], x, fcell_start, [&](uint32_t f, const VecD<D>& r, double len) {
        const double w = ker.W(len);
        sw += w;
        sp += (pres[f] + rho[f] * p.gravity.dot(r)) * w;  // r = x_b - x_f
      });
      const double pb = sw > 0.0 ? std::max(0.0, sp / sw) : 0.0;
      const double rb = rho0 * std::pow(pb / tait_B + 1.0, 1.0 / 7.0);
      bpres[b] = pb;
      brho2[b] = pb / (rb * rb);
    });
  }
}

template <int D>
void FluidSolver<D>::Impl::wall_net(size_t i, char& keep) {
  const double margin = 1e-3 * h;
  for (int k = 0; k < D; ++k) {
    if (x[i][k] < p.domain_lo[k] + margin) {
      if (!p.walls[2 * k]) {
        if (x[i][k] < p.domain_lo[k]) keep = 0;
      } else {
        x[i][k] = p.domain_lo[k] + margin;
        v[i][k] = std::max(0.0, v[i][k]);
      }
    }
    if (x[i][k] > p.domain_hi[k] - margin) {
      if (!p.walls[2 * k + 1]) {
        if (x[i][k] > p.domain_hi[k]) keep = 0;
      } else {
        x[i][k] = p.domain_hi[k] - margin;
        v[i][k] = std::min(0.0, v[i][k]);
      }
    }
  }
  for (size_t o = 0; o < p.obstacles.size(); ++o) {
    const double d = p.obstacles[o].distance(x[i]);
    if (d < 0.0) {
      const VecD<D> nrm = obstacle_normal(o, x[i]);
      x[i] += (margin - d) * nrm;
      const double vn = v[i].dot(nrm);
      if (vn < 0.0) v[i] -= vn * nrm;
    }
  }
}

template <int D>
void FluidSolver<D>::Impl::emit_inflows() {
  for (const FluidInflow<D>& in : p.inflows) {
    if (!(t >= in.start && t < in.end)) continue;
    // Particles near the box: a new lattice point is emitted only once
    // no particle is within a spacing of it, i.e. the particle emitted
    // there before has moved on by one spacing.
    std::vector<VecD<D>> near;
    for (const VecD<D>& q : x) {
      bool ok = true;
      for (int k = 0; k < D; ++k) ok = ok && q[k] > in.lo[k] - h && q[k] < in.hi[k] + h;
      if (ok) near.push_back(q);
    }
    std::array<int, D> n, idx{};
    for (int k = 0; k < D; ++k) n[k] = std::max(1, int(std::floor((in.hi[k] - in.lo[k]) / h + 1e-9)));
    const double limit2 = (h * (1.0 - 1e-6)) * (h * (1.0 - 1e-6));
    while (true) {
      VecD<D> q;
      for (int k = 0; k < D; ++k) q[k] = in.lo[k] + (idx[k] + 0.5) * h;
      bool free = placement_error(q).empty();
      for (size_t j = 0; free && j < near.size(); ++j) free = (near[j] - q).squaredNorm() >= limit2;
      if (free) {
        x.push_back(q);
        v.push_back(in.velocity);
        pres.push_back(0.0);
        rho.push_back(p.density);
        lists_valid = false;
        ++stats.emitted;
      }
      int k = 0;
      while (k < D && ++idx[k] >= n[k]) idx[k++] = 0;
      if (k == D) break;
    }
  }
}

template <int D>
bool FluidSolver<D>::Impl::inside_active_inflow(const VecD<D>& q, VecD<D>& vel) const {
  for (const FluidInflow<D>& in : p.inflows) {
    if (!(t >= in.start && t < in.end)) continue;
    bool ok = true;
    for (int k = 0; k < D; ++k) ok = ok && q[k] >= in.lo[k] && q[k] <= in.hi[k];
    if (ok) {
      vel = in.velocity;
      return true;
    }
  }
  return false;
}

template void FluidSolver<2>::Impl::sample_boundary();
template double FluidSolver<2>::Impl::obstacle_distance(size_t, const VecD<2>&) const;
template VecD<2> FluidSolver<2>::Impl::obstacle_normal(size_t, const VecD<2>&) const;
template void FluidSolver<2>::Impl::boundary_pressure();
template void FluidSolver<2>::Impl::wall_net(size_t, char&);
template void FluidSolver<2>::Impl::emit_inflows();
template bool FluidSolver<2>::Impl::inside_active_inflow(const VecD<2>&, VecD<2>&) const;
template void FluidSolver<3>::Impl::sample_boundary();
template double FluidSolver<3>::Impl::obstacle_distance(size_t, const VecD<3>&) const;
template VecD<3> FluidSolver<3>::Impl::obstacle_normal(size_t, const VecD<3>&) const;
template void FluidSolver<3>::Impl::boundary_pressure();
template void FluidSolver<3>::Impl::wall_net(size_t, char&);
template void FluidSolver<3>::Impl::emit_inflows();
template bool FluidSolver<3>::Impl::inside_active_inflow(const VecD<3>&, VecD<3>&) const;

}  // namespace pbls
