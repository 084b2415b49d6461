// The particle fluid's neighbour search (fluid_solver_impl.h;
// docs/fluids.md sec. 3, step 1): the cell grid, the stable counting sort
// that puts the particles in cell order (so the order, and every sum over
// neighbours, is a function of the positions only: the same for any thread
// count), and the Verlet lists of the pairs within Rs = H + skin, stored as
// CSR and refreshed in place until a particle has moved skin / 2.
#include "fluid_solver_impl.h"

#include <algorithm>
#include <cmath>

namespace pbls {

using namespace fluid_detail;

template <int D>
void FluidSolver<D>::Impl::setup_grid() {
  if (p.periodic) {
    glo = p.domain_lo;
    for (int k = 0; k < D; ++k) {
      const double L = p.domain_hi[k] - p.domain_lo[k];
      dims[k] = std::max(3, int(std::floor(L / H)));
      cs[k] = L / dims[k];
    }
  } else {
    // A margin of one support beyond the domain holds every boundary
    // particle a fluid particle can see (fluid never leaves the domain).
    for (int k = 0; k < D; ++k) {
      glo[k] = p.domain_lo[k] - 1.01 * Rs;
      cs[k] = Rs;
      dims[k] = int(std::ceil((p.domain_hi[k] + 1.01 * Rs - glo[k]) / Rs)) + 1;
    }
  }
  ncell = 1;
  for (int k = 0; k < D; ++k) ncell *= size_t(dims[k]);
}

template <int D>
std::vector<uint32_t> FluidSolver<D>::Impl::sort_by_cell(const std::vector<VecD<D>>& pts, std::vector<uint32_t>& start) const {
  const size_t n = pts.size();
  std::vector<uint32_t> cid(n);
  parallel(n, [&](size_t i) { cid[i] = uint32_t(cell_id(cell_of(pts[i]))); });
  start.assign(ncell + 1, 0);
  for (size_t i = 0; i < n; ++i) ++start[cid[i] + 1];
  for (size_t c = 0; c < ncell; ++c) start[c + 1] += start[c];
  std::vector<uint32_t> perm(n), fill(start.begin(), start.end() - 1);
  for (size_t i = 0; i < n; ++i) perm[fill[cid[i]]++] = uint32_t(i);
  return perm;
}

template <int D>
void FluidSolver<D>::Impl::sort_and_search() {
  const size_t n = x.size();
  if (lists_valid && x_built.size() == n) {
    double m2 = 0.0;
    for (size_t i = 0; i < n; ++i) m2 = std::max(m2, (x[i] - x_built[i]).squaredNorm());
    if (4.0 * m2 <= skin * skin) {
      refresh_lists();
      return;
    }
  }
  lists_valid = skin > 0.0;
  const std::vector<uint32_t> perm = sort_by_cell(x, fcell_start);
  {
    std::vector<VecD<D>> x2(n), v2(n);
    std::vector<double> p2(n), r2(n);
    if (rho.size() != n) rho.assign(n, p.density);
    for (size_t i = 0; i < n; ++i) {
      x2[i] = x[perm[i]];
      v2[i] = v[perm[i]];
      p2[i] = pres[perm[i]];
      r2[i] = rho[perm[i]];
    }
    x.swap(x2);
    v.swap(v2);
    pres.swap(p2);
    rho.swap(r2);
  }
  std::vector<uint32_t> nc(n), bc(n);
  parallel(n, [&](size_t i) {
    uint32_t a = 0, b = 0;
    for_near(x[i], x, fcell_start, [&](uint32_t j, const VecD<D>&, double) { a += j != i; });
    if (!bx.empty()) for_near(x[i], bx, bcell_start, [&](uint32_t, const VecD<D>&, double) { ++b; });
    nc[i] = a;
    bc[i] = b;
  });
  nstart.assign(n + 1, 0);
  bstart.assign(n + 1, 0);
  for (size_t i = 0; i < n; ++i) {
    nstart[i + 1] = nstart[i] + nc[i];
    bstart[i + 1] = bstart[i] + bc[i];
  }
  nidx.resize(nstart[n]);
  ngrad.resize(nstart[n]);
  bidx.resize(bstart[n]);
  bgrad.resize(bstart[n]);
  rsum.resize(n);
  parallel(n, [&](size_t i) {
    uint32_t a = nstart[i], b = bstart[i];
    double s = mass * ker.W(0.0);
    for_near(x[i], x, fcell_start, [&](uint32_t j, const VecD<D>& r, double len) {
      if (j == i) return;
      nidx[a] = j;
      ngrad[a++] = ker.grad(r, len);
      s += mass * ker.W(len);
    });
    if (!bx.empty())
      for_near(x[i], bx, bcell_start, [&](uint32_t j, const VecD<D>& r, double len) {
        bidx[b] = j;
        bgrad[b++] = ker.grad(r, len);
        s += mass * ker.W(len);
      });
    rsum[i] = s;  // the SPH density sum over fluid and wall particles (sec. 3)
  });
  x_built = x;
}

template <int D>
void FluidSolver<D>::Impl::refresh_lists() {
  const size_t n = x.size();
  parallel(n, [&](size_t i) {
    double s = mass * ker.W(0.0);
    for (uint32_t e = nstart[i]; e < nstart[i + 1]; ++e) {
      const VecD<D> r = displacement(x[i], x[nidx[e]]);
      const double len = r.norm();
      ngrad[e] = ker.grad(r, len);
      s += mass * ker.W(len);
    }
    for (uint32_t e = bstart[i]; e < bstart[i + 1]; ++e) {
      const VecD<D> r = x[i] - bx[bidx[e]];
      const double len = r.norm();
      bgrad[e] = ker.grad(r, len);
      s += mass * ker.W(len);
    }
    rsum[i] = s;
  });
}

template void FluidSolver<2>::Impl::setup_grid();
template std::vector<uint32_t> FluidSolver<2>::Impl::sort_by_cell(const std::vector<VecD<2>>&, std::vector<uint32_t>&) const;
template void FluidSolver<2>::Impl::sort_and_search();
template void FluidSolver<2>::Impl::refresh_lists();
template void FluidSolver<3>::Impl::setup_grid();
template std::vector<uint32_t> FluidSolver<3>::Impl::sort_by_cell(const std::vector<VecD<3>>&, std::vector<uint32_t>&) const;
template void FluidSolver<3>::Impl::sort_and_search();
template void FluidSolver<3>::Impl::refresh_lists();

}  // namespace pbls
