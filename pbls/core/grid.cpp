#include "pbls/core/grid.h"

#include "pbls/base/error.h"

#include <queue>
#include <sstream>

namespace pbls {

template <int D>
std::vector<uint32_t> NeighborGrid<D>::sort(PointCloud<D>& cloud, float cell_size) {
  if (!(cell_size > 0.0f) || !std::isfinite(cell_size)) {
    std::ostringstream os;
    os << "acceleration grid: cell size must be positive and finite, got " << cell_size;
    throw Error(os.str());
  }
  if (cloud.size() >= size_t(UINT32_MAX)) throw Error("acceleration grid: more than 2^32 - 1 points");
  cell_ = cell_size;
  inv_cell_ = 1.0f / cell_size;
  num_points_ = cloud.size();
  const size_t n = cloud.size();
  if (n == 0) {
    origin_.setZero();
    dims_.setOnes();
    cell_start_.assign(2, 0);
    return {};
  }
  const Box<D> b = cloud.bounds();
  origin_ = b.lo;
  double cells = 1.0;
  for (int k = 0; k < D; ++k) {
    const double extent = double(b.hi[k]) - double(b.lo[k]);
    const double m = std::floor(extent / double(cell_size)) + 1.0;
    cells *= m;
    if (cells > double(kMaxCells)) {
      std::ostringstream os;
      os << "acceleration grid: the points span " << (b.hi - b.lo).transpose()
         << " which at cell size " << cell_size << " needs more than " << kMaxCells
         << " cells; use a larger kernel radius or split the cloud";
      throw Error(os.str());
    }
    dims_[k] = int(m);
  }
  const size_t nc = size_t(cells);
  cell_start_.assign(nc + 1, 0);
  std::vector<uint32_t> cell_of_point(n);
  for (size_t i = 0; i < n; ++i) {
    const size_t l = linear(cell_of(cloud.position(i)));
    cell_of_point[i] = uint32_t(l);
    ++cell_start_[l + 1];
  }
  for (size_t l = 0; l < nc; ++l) cell_start_[l + 1] += cell_start_[l];
  std::vector<uint32_t> fill(cell_start_.begin(), cell_start_.end() - 1);
  std::vector<uint32_t> perm(n);
  for (size_t i = 0; i < n; ++i) perm[fill[cell_of_point[i]]++] = uint32_t(i);
  cloud.permute(perm);
  return perm;
}

template <int D>
void NeighborGrid<D>::radius_query(const PointCloud<D>& cloud, const Vec<D>& x, float r,
                                   std::vector<uint32_t>& out) const {
  out.clear();
  const float r2 = r * r;
  for_each_range(x, r, [&](uint32_t b, uint32_t e) {
    for (uint32_t i = b; i < e; ++i)
      if (dist2_to(cloud, i, x) < r2) out.push_back(i);
  });
}

template <int D>
void NeighborGrid<D>::knn(const PointCloud<D>& cloud, const Vec<D>& x, int k,
                          std::vector<uint32_t>& out, std::vector<float>& dist2) const {
  out.clear();
  dist2.clear();
  if (k <= 0 || num_points_ == 0) return;
  using Entry = std::pair<float, uint32_t>;  // (d2, index): max-heap keeps the k best
  std::priority_queue<Entry> heap;
  const Index c0 = cell_of(x);
  for (int ring = 0;; ++ring) {
    Index lo, hi;
    bool covers_all = true;
    for (int a = 0; a < D; ++a) {
      lo[a] = std::max(0, c0[a] - ring);
      hi[a] = std::min(dims_[a] - 1, c0[a] + ring);
      covers_all = covers_all && lo[a] == 0 && hi[a] == dims_[a] - 1;
    }
    // Visit the cells of this ring: those with Chebyshev distance == ring.
    Index c = lo;
    while (true) {
      int cheb = 0;
      for (int a = 0; a < D; ++a) cheb = std::max(cheb, std::abs(c[a] - c0[a]));
      if (cheb == ring) {
        const size_t l = linear(c);
        for (uint32_t i = cell_start_[l]; i < cell_start_[l + 1]; ++i) {
          const Entry e{dist2_to(cloud, i, x), i};
          if (int(heap.size()) < k) heap.push(e);
          else if (e < heap.top()) {
            heap.pop();
            heap.push(e);
          }
        }
      }
      // Odometer step over the block [lo, hi].
      int a = 0;
      for (; a < D; ++a) {
        if (++c[a] <= hi[a]) break;
        c[a] = lo[a];
      }
      if (a == D) break;
    }
    if (covers_all) break;
    if (int(heap.size()) == k) {
      // Every unvisited point lies outside the visited block of cells; the
      // block's nearest face bounds their distance from below.
      float gap = std::numeric_limits<float>::infinity();
      for (int a = 0; a < D; ++a) {
        if (lo[a] > 0) gap = std::min(gap, x[a] - (origin_[a] + float(lo[a]) * cell_));
        if (hi[a] < dims_[a] - 1) gap = std::min(gap, origin_[a] + float(hi[a] + 1) * cell_ - x[a]);
      }
      if (gap > 0.0f && heap.top().first <= gap * gap) break;
    }
  }
  out.resize(heap.size());
  dist2.resize(heap.size());
  for (size_t i = heap.size(); i-- > 0;) {
    dist2[i] = heap.top().first;
    out[i] = heap.top().second;
    heap.pop();
  }
}

template class NeighborGrid<1>;
template class NeighborGrid<2>;
template class NeighborGrid<3>;

}  // namespace pbls
