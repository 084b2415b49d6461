/// @file level_set.h
/// @brief A point-based level set: points in cell order, their grid, their
/// MLS fits, and Dolbow interpolation anywhere (thesis sec. 2.2).
///
/// Dolbow interpolation (eq. 2.9) blends the stored local quadratics:
///   phi(x) = sum_j S_j(x - x_j) w_j(x) / sum_j w_j(x),  w_j(x) = w(|x - x_j|; r_j),
/// over the points j whose support contains x. The gradient we return is the
/// thesis' eq. 2.11, the same weighted average of grad S_j(x - x_j): it
/// ignores the derivative of the weights, which is cheap and smooth enough
/// for shading and surface flows and converges at the same order (tests).
/// The Hessian is the weighted average of the constant Hessians of the S_j,
/// and mean curvature is evaluated from the averaged gradient and Hessian.
///
/// Each point's Dolbow weight uses its own kernel radius r_j (the cloud's
/// per-point radius, else the level set's default radius); the grid's cell
/// size is the largest r_j, so a query always reads the 3^D cells around x.
/// A fit may have used a wider radius (adaptivity); that widens what the fit
/// saw, not the reach of the point's weight.
#pragma once

#include "pbls/core/fit_storage.h"
#include "pbls/core/kernel.h"
#include "pbls/core/mls.h"

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

namespace pbls {

struct LevelSetParams {
  float radius = 0.0f;  ///< default kernel radius R (> 0)
  FitParams fit;
};

/// What a Dolbow evaluation computes (a bit set).
enum DolbowNeed : unsigned { kValue = 1u, kGradient = 2u, kHessian = 4u };

template <int D>
struct DolbowSample {
  /// phi(x); +infinity where no point's support reaches x (see valid()).
  float value = std::numeric_limits<float>::infinity();
  Vec<D> gradient = Vec<D>::Zero();
  Mat<D> hessian = Mat<D>::Zero();
  float weight = 0.0f;  ///< sum of the kernel weights
  int count = 0;        ///< points with non-zero weight
  bool valid() const { return weight > 0.0f; }
  float curvature() const { return mean_curvature<D>(gradient, hessian); }
};

struct FitReport {
  size_t points = 0;
  size_t by_kind[4] = {0, 0, 0, 0};  ///< indexed by FitKind
  float max_radius = 0.0f;           ///< largest radius a fit used
  int min_neighbors = 0;             ///< fewest points any fit saw
  size_t count(FitKind k) const { return by_kind[size_t(k)]; }
};

/// Weighted sums behind one Dolbow evaluation (before the division by W).
template <int D>
struct DolbowSums {
  float W = 0.0f, P = 0.0f;
  Vec<D> G = Vec<D>::Zero();
  Mat<D> H = Mat<D>::Zero();
  int count = 0;
};

template <int D>
class LevelSet {
 public:
  static constexpr int NC = Quadratic<D>::N;

  LevelSet() = default;

  /// Validates the cloud (pbls::Error naming the first bad point), sorts it
  /// into cell order and fits every point, in parallel.
  LevelSet(PointCloud<D> cloud, const LevelSetParams& params);

  /// Replaces the values (indexed like points(), i.e. in cell order) and
  /// refits. Positions are unchanged, so the grid is kept.
  void set_values(const std::vector<float>& values);
  /// Refits every point after values changed through mutable_values().
  void refit();
  std::vector<float>& mutable_values();

  /// Keeps only what Dolbow evaluation reads (docs/tracing.md sec. 8,
  /// memory). The renderer calls it on a level set built for a still
  /// frame. It frees what only refits, evolution and error messages read:
  /// the sample values (points().value), the fit kinds and the input
  /// permutation (9 bytes a point in 3D), and a per-point radius column
  /// whose entries all equal radius() (4 bytes; the weights then use the
  /// reciprocal of the same radius, a rounding apart).
  ///
  /// positions_16bit (off in the renderer: it cost 9 to 23% of the
  /// primary rays/s, docs/tracing.md sec. 8) also stores the positions as
  /// 16-bit offsets within their grid cell (compact_positions(), 6 bytes a
  /// point in 3D instead of 12). The offsets round each coordinate to a
  /// lattice of cell / 65536, moving a point by at most half of that per
  /// axis, 1.5e-5 h for the usual cell of 2h; the fits are kept as they
  /// are, so the surface moves by at most |grad phi| sqrt(D) times that
  /// (plus the weights' change, of the same order), ~2.6e-5 h in 3D on a
  /// distance field, 40 times below the surface error of the fits
  /// (~1e-3 h; docs/method.md sec. 1.5). Every reader then decodes the same
  /// offsets (decode(), position(), PositionCursor, the AVX2 sums).
  ///
  /// Afterwards set_values(), refit() and mutable_values() throw
  /// pbls::Error, input_index() and fit_kinds() are empty, and points() has
  /// no values (points().size() is 0: use size()) and, with
  /// positions_16bit, no positions (use position() or a PositionCursor).
  void release_refit_data(bool positions_16bit = false);
  /// False after release_refit_data().
  bool refittable() const { return refittable_; }
  /// True after release_refit_data(): positions are 16-bit offsets within
  /// the point's grid cell (position_offsets()); points().pos is empty.
  bool compact_positions() const { return !qpos_[0].empty(); }
  /// The compact positions: qpos[k][i], coordinate k of point i as an
  /// offset o in [0, 65535] within its cell c: decode(k, c[k], o). Padded
  /// with 8 zero entries past the last point (whole 8-lane loads).
  const std::array<std::vector<uint16_t>, size_t(D)>& position_offsets() const { return qpos_; }
  /// Largest distance (per axis) that release_refit_data() moved a point.
  float position_rounding() const { return qerr_; }
  /// The lattice spacing of the compact positions, cell_size() / 65536.
  float position_step() const { return qstep_; }
  /// Lower corner coordinate k of grid cell index c: fma(c, cell, origin_k),
  /// one rounding, the same bits in every reader (scalar std::fma and
  /// _mm256_fmadd_ps round alike).
  float cell_base(int k, int c) const { return std::fma(float(c), grid_.cell_size(), grid_.origin()[k]); }
  /// Coordinate k of the compact offset o in cell c: fma(o, step, base).
  float decode(int k, int c, uint16_t o) const { return std::fma(float(o), qstep_, cell_base(k, c)); }
  /// Position of point i: the stored float, or the decoded compact offset
  /// (a binary search for the cell: for sparse reads; sequential readers
  /// use a PositionCursor).
  Vec<D> position(size_t i) const;

  /// Positions of points read in increasing index order, e.g. a grid
  /// range's: one binary search for the first point's cell, then a step at
  /// each cell boundary. Reads the floats when positions are not compact.
  class PositionCursor {
   public:
    explicit PositionCursor(const LevelSet& ls) : ls_(ls) {}
    /// Starting at grid cell `cell` (a row range's first cell): no search.
    PositionCursor(const LevelSet& ls, size_t cell) : ls_(ls) {
      if (ls.compact_positions()) set_cell(cell);
    }
    Vec<D> operator()(uint32_t i) {
      if (!ls_.compact_positions()) return ls_.cloud_.position(i);
      if (i < begin_ || i >= end_) seek(i);
      Vec<D> p;
      for (int k = 0; k < D; ++k) p[k] = std::fma(float(ls_.qpos_[size_t(k)][i]), ls_.qstep_, base_[k]);
      return p;
    }

   private:
    void seek(uint32_t i) {
      const NeighborGrid<D>& g = ls_.grid_;
      size_t l = cell_;
      // Forward over at most a few (possibly empty) cells, else search.
      if (started_ && i >= end_ && l + 4 < g.num_cells() && i < g.cell_end(l + 4)) {
        while (g.cell_end(l) <= i) ++l;
      } else {
        l = g.cell_holding(i);
      }
      set_cell(l);
    }
    void set_cell(size_t l) {
      const NeighborGrid<D>& g = ls_.grid_;
      started_ = true;
      cell_ = l;
      begin_ = g.cell_begin(l);
      end_ = g.cell_end(l);
      const auto c = g.unlinear(l);
      for (int k = 0; k < D; ++k) base_[k] = ls_.cell_base(k, c[k]);
    }
    bool started_ = false;
    const LevelSet& ls_;
    size_t cell_ = 0;
    uint32_t begin_ = 0, end_ = 0;
    float base_[D] = {};
  };

  /// Number of points (also after release_refit_data()).
  size_t size() const { return fits_.size(); }
  bool empty() const { return size() == 0; }
  float radius() const { return params_.radius; }
  const LevelSetParams& params() const { return params_; }
  const PointCloud<D>& points() const { return cloud_; }
  const NeighborGrid<D>& grid() const { return grid_; }
  /// The fit of point i, decoded from the compact storage (fit_storage.h:
  /// a float constant, 16-bit gradient and Hessian mantissas with one
  /// exponent each per point). Every reader sees these same floats.
  Quadratic<D> fit(size_t i) const { return fits_.get(i); }
  /// Coefficient k (quadratic.h's layout) of point i, decoded.
  float coefficient(int k, size_t i) const { return fits_.coefficient(k, i); }
  /// The stored columns, one array per coefficient, for the vector kernels.
  const FitStorage<D>& fits() const { return fits_; }
  const std::vector<FitKind>& fit_kinds() const { return kinds_; }
  const FitReport& report() const { return report_; }
  /// input_index()[i]: index in the cloud given to the constructor of point i.
  const std::vector<uint32_t>& input_index() const { return perm_; }
  Box<D> bounds() const { return bounds_; }

  /// Kernel radius of point i.
  float point_radius(size_t i) const { return cloud_.has_radius() ? cloud_.radius[i] : params_.radius; }
  /// True when points carry their own kernel radius (points().radius).
  bool has_point_radius() const { return cloud_.has_radius(); }

  /// Dolbow interpolation at x of what `Need` asks for (eq. 2.9, 2.11).
  template <unsigned Need>
  DolbowSample<D> dolbow(const Vec<D>& x) const;

  float value(const Vec<D>& x) const { return dolbow<kValue>(x).value; }

  /// The raw weighted sums. In 2D and 3D they run eight points at a time
  /// with AVX2+FMA where the CPU has it (simd.h); otherwise, and in 1D,
  /// they are the plain loop sums_scalar. The two agree to float rounding.
  void sums_value(const Vec<D>& x, DolbowSums<D>& s) const;
  void sums_gradient(const Vec<D>& x, DolbowSums<D>& s) const;
  void sums_all(const Vec<D>& x, DolbowSums<D>& s) const;

  /// Heap bytes held, per part: the vectors' capacities, so what
  /// release_refit_data() freed is not counted.
  struct Memory {
    size_t positions = 0, values = 0, radii = 0, velocities = 0, fits = 0, kinds = 0, permutation = 0, grid = 0;
    size_t total() const { return positions + values + radii + velocities + fits + kinds + permutation + grid; }
  };
  Memory memory() const;
  /// memory().total().
  size_t memory_bytes() const { return memory().total(); }

 private:
  void fit_all();
  void require_refittable(const char* what) const;
  template <unsigned Need>
  void sums_scalar(const Vec<D>& x, DolbowSums<D>& s) const;

  LevelSetParams params_;
  PointCloud<D> cloud_;
  NeighborGrid<D> grid_;
  std::vector<uint32_t> perm_;
  FitStorage<D> fits_;
  std::vector<FitKind> kinds_;
  FitReport report_;
  Box<D> bounds_;
  bool refittable_ = true;
  std::array<std::vector<uint16_t>, size_t(D)> qpos_;  // compact positions, after release_refit_data()
  float qstep_ = 0.0f, qerr_ = 0.0f;
};

template <int D>
template <unsigned Need>
DolbowSample<D> LevelSet<D>::dolbow(const Vec<D>& x) const {
  DolbowSums<D> s;
  if constexpr ((Need & kHessian) != 0) sums_all(x, s);
  else if constexpr ((Need & kGradient) != 0) sums_gradient(x, s);
  else sums_value(x, s);
  DolbowSample<D> out;
  out.weight = s.W;
  out.count = s.count;
  if (s.W > 0.0f) {
    const float iw = 1.0f / s.W;
    out.value = s.P * iw;
    if constexpr ((Need & (kGradient | kHessian)) != 0) out.gradient = s.G * iw;
    if constexpr ((Need & kHessian) != 0) out.hessian = s.H * iw;
  }
  return out;
}

extern template class LevelSet<1>;
extern template class LevelSet<2>;
extern template class LevelSet<3>;

}  // namespace pbls
