/// @file grid.h
/// @brief Uniform acceleration grid over a point cloud (thesis sec. 2.4).
///
/// The cell size is the default kernel radius, as the thesis recommends, so a
/// radius-R query visits the 3^D cells around the query point. Points are
/// sorted by cell (counting sort, stable) so that a cell's points are
/// contiguous; cells are numbered with x fastest, so the three cells of a row
/// are one contiguous index range too, and a query reads 3^(D-1) ranges.
/// The grid does not own the points: sort() permutes the cloud it indexes.
#pragma once

#include "pbls/core/point_cloud.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace pbls {

template <int D>
class NeighborGrid {
 public:
  using Index = Eigen::Matrix<int, D, 1>;

  /// Largest number of cells the grid will allocate (a 1 GiB start table).
  static constexpr size_t kMaxCells = size_t(1) << 28;

  NeighborGrid() = default;

  /// Builds the grid with the given cell size and permutes `cloud` into cell
  /// order. Returns perm with new point i = old point perm[i]. Throws
  /// pbls::Error for a non-positive cell size or a grid over kMaxCells.
  std::vector<uint32_t> sort(PointCloud<D>& cloud, float cell_size);

  bool empty() const { return num_points_ == 0; }
  float cell_size() const { return cell_; }
  const Vec<D>& origin() const { return origin_; }
  const Index& dims() const { return dims_; }
  size_t num_cells() const { return cell_start_.empty() ? 0 : cell_start_.size() - 1; }
  size_t num_points() const { return num_points_; }

  /// Cell holding p, clamped into the grid.
  Index cell_of(const Vec<D>& p) const {
    Index c;
    for (int k = 0; k < D; ++k) {
      const float f = std::floor((p[k] - origin_[k]) * inv_cell_);
      c[k] = std::clamp(static_cast<int>(std::max(f, -1.0f)), 0, dims_[k] - 1);
    }
    return c;
  }
  size_t linear(const Index& c) const {
    size_t l = 0;
    for (int k = D - 1; k >= 0; --k) l = l * size_t(dims_[k]) + size_t(c[k]);
    return l;
  }
  Index unlinear(size_t l) const {
    Index c;
    for (int k = 0; k < D; ++k) {
      c[k] = int(l % size_t(dims_[k]));
      l /= size_t(dims_[k]);
    }
    return c;
  }
  /// Points of cell l are [cell_begin(l), cell_end(l)).
  uint32_t cell_begin(size_t l) const { return cell_start_[l]; }
  uint32_t cell_end(size_t l) const { return cell_start_[l + 1]; }
  Box<D> cell_box(const Index& c) const {
    Box<D> b;
    for (int k = 0; k < D; ++k) {
      b.lo[k] = origin_[k] + float(c[k]) * cell_;
      b.hi[k] = b.lo[k] + cell_;
    }
    return b;
  }

  /// Largest number of ranges ranges() can return for r <= cell_size():
  /// the widened box spans up to 4 cells per axis when r equals the cell.
  static constexpr int kMaxRanges = D == 1 ? 1 : (D == 2 ? 4 : 16);

  /// Writes into out[] the contiguous ranges [begin, end) of point indices
  /// whose cells meet the box [x - r, x + r], for r <= cell_size(), and
  /// returns their number (at most kMaxRanges; empty ranges are skipped).
  /// Every point within r of x lies in one of them.
  /// Radii are widened by a relative 1e-6 so that rounding in the caller's
  /// distance test never puts a point outside.
  int ranges(const Vec<D>& x, float r, uint32_t (*out)[2]) const {
    if (num_points_ == 0) return 0;
    Index lo, hi;
    if (!cell_box(x, r, lo, hi)) return 0;
    // Skipping rows beyond r and clipping rows to the ball's chord was
    // measured 6-9% slower for Dolbow sums: the per-row square roots and
    // branches cost more than the candidates they save.
    int n = 0;
    auto emit = [&](size_t row) {
      const uint32_t b = cell_start_[row + size_t(lo[0])], e = cell_start_[row + size_t(hi[0]) + 1];
      if (b != e) {
        out[n][0] = b;
        out[n][1] = e;
        ++n;
      }
    };
    if constexpr (D == 1) {
      emit(0);
    } else if constexpr (D == 2) {
      for (int y = lo[1]; y <= hi[1]; ++y) emit(size_t(y) * size_t(dims_[0]));
    } else {
      for (int z = lo[2]; z <= hi[2]; ++z)
        for (int y = lo[1]; y <= hi[1]; ++y) emit((size_t(z) * size_t(dims_[1]) + size_t(y)) * size_t(dims_[0]));
    }
    return n;
  }

  /// The cells of one range of ranges_cells(): the coordinates of its first
  /// cell, the number of cells along x (the same for every range of one
  /// query) and, for k < nx - 1, bound[k], the first point index of cell
  /// c[0] + k + 1 (so point i of the range lies in cell c[0] + the number
  /// of bounds <= i).
  struct RangeCells {
    int c[D];
    int nx;
    uint32_t bound[3];
  };

  /// ranges(x, r, out) for r <= cell_size(), also writing each range's
  /// cells into cells[] (for readers that decode positions stored relative
  /// to their cell, LevelSet::compact_positions()).
  int ranges_cells(const Vec<D>& x, float r, uint32_t (*out)[2], RangeCells* cells) const {
    if (num_points_ == 0) return 0;
    Index lo, hi;
    if (!cell_box(x, r, lo, hi)) return 0;
    const int nx = hi[0] - lo[0] + 1;  // at most 4 (r <= cell)
    int n = 0;
    auto emit = [&](size_t row, int y, int z) {
      const size_t l0 = row + size_t(lo[0]);
      const uint32_t b = cell_start_[l0], e = cell_start_[row + size_t(hi[0]) + 1];
      if (b == e) return;
      out[n][0] = b;
      out[n][1] = e;
      RangeCells& rc = cells[n];
      rc.c[0] = lo[0];
      if constexpr (D >= 2) rc.c[1] = y;
      if constexpr (D >= 3) rc.c[2] = z;
      rc.nx = nx;
      for (int k = 0; k + 1 < nx; ++k) rc.bound[k] = cell_start_[l0 + size_t(k) + 1];
      ++n;
    };
    if constexpr (D == 1) {
      emit(0, 0, 0);
    } else if constexpr (D == 2) {
      for (int y = lo[1]; y <= hi[1]; ++y) emit(size_t(y) * size_t(dims_[0]), y, 0);
    } else {
      for (int z = lo[2]; z <= hi[2]; ++z)
        for (int y = lo[1]; y <= hi[1]; ++y)
          emit((size_t(z) * size_t(dims_[1]) + size_t(y)) * size_t(dims_[0]), y, z);
    }
    return n;
  }

  /// The cell holding point index i < num_points() (a binary search).
  size_t cell_holding(uint32_t i) const {
    return size_t(std::upper_bound(cell_start_.begin(), cell_start_.end(), i) - cell_start_.begin()) - 1;
  }

  /// Calls f(begin, end) for every contiguous range of point indices whose
  /// cells meet the box [x - r, x + r], for any r (see ranges()).
  template <class F>
  void for_each_range(const Vec<D>& x, float r, F&& f) const {
    if (num_points_ == 0) return;
    if (r <= cell_) {
      uint32_t rg[kMaxRanges][2];
      const int n = ranges(x, r, rg);
      for (int i = 0; i < n; ++i) f(rg[i][0], rg[i][1]);
      return;
    }
    const float rr = r * (1.0f + 1e-6f);
    Index lo, hi;
    for (int k = 0; k < D; ++k) {
      const float a = std::floor((x[k] - rr - origin_[k]) * inv_cell_);
      const float b = std::floor((x[k] + rr - origin_[k]) * inv_cell_);
      if (!(b >= 0.0f) || !(a <= float(dims_[k] - 1))) return;
      lo[k] = a < 0.0f ? 0 : int(a);
      hi[k] = b > float(dims_[k] - 1) ? dims_[k] - 1 : int(b);
    }
    // Rows along x of the block lo..hi, each one contiguous range.
    Index c = lo;
    for (;;) {
      size_t row = 0;
      for (int k = D - 1; k >= 1; --k) row = row * size_t(dims_[k]) + size_t(c[k]);
      row *= size_t(dims_[0]);
      const uint32_t b = cell_start_[row + size_t(lo[0])], e = cell_start_[row + size_t(hi[0]) + 1];
      if (b != e) f(b, e);
      int k = 1;
      for (; k < D; ++k) {
        if (++c[k] <= hi[k]) break;
        c[k] = lo[k];
      }
      if (k >= D) break;
    }
  }

  /// Indices of the points strictly within r of x (|p - x|^2 < r^2, squared
  /// distance summed in axis order in float), in increasing index order.
  void radius_query(const PointCloud<D>& cloud, const Vec<D>& x, float r,
                    std::vector<uint32_t>& out) const;

  /// The k nearest points to x (fewer if the cloud is smaller), nearest first,
  /// ties broken by index. dist2 receives their squared distances.
  void knn(const PointCloud<D>& cloud, const Vec<D>& x, int k, std::vector<uint32_t>& out,
           std::vector<float>& dist2) const;

 private:
  /// The cells [lo, hi] (clipped to the grid) that meet the box [x - r,
  /// x + r], r widened by a relative 1e-6 so that rounding in the caller's
  /// distance test never puts a point outside; false when the box misses
  /// the grid (or x is NaN).
  bool cell_box(const Vec<D>& x, float r, Index& lo, Index& hi) const {
    const float rr = r * (1.0f + 1e-6f);
    for (int k = 0; k < D; ++k) {
      const float a = std::floor((x[k] - rr - origin_[k]) * inv_cell_);
      const float b = std::floor((x[k] + rr - origin_[k]) * inv_cell_);
      if (!(b >= 0.0f) || !(a <= float(dims_[k] - 1))) return false;  // also rejects NaN
      lo[k] = a < 0.0f ? 0 : int(a);
      hi[k] = b > float(dims_[k] - 1) ? dims_[k] - 1 : int(b);
    }
    return true;
  }

  Vec<D> origin_ = Vec<D>::Zero();
  float cell_ = 1.0f;
  float inv_cell_ = 1.0f;
  Index dims_ = Index::Zero();
  size_t num_points_ = 0;
  std::vector<uint32_t> cell_start_;  // size num_cells + 1
};

/// Squared distance between point i of the cloud and x, summed in axis order.
/// The grid's radius query and every brute-force check use this one function
/// so that their results agree bit for bit.
template <int D>
inline float dist2_to(const PointCloud<D>& c, size_t i, const Vec<D>& x) {
  float s = 0.0f;
  for (int k = 0; k < D; ++k) {
    const float d = c.pos[k][i] - x[k];
    s += d * d;
  }
  return s;
}

extern template class NeighborGrid<1>;
extern template class NeighborGrid<2>;
extern template class NeighborGrid<3>;

}  // namespace pbls
