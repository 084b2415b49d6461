// Dolbow interpolation restricted to one segment of a ray.
//
// The marcher samples phi several times along a short stretch of ray (a run
// of sub-cells). A grid query reads the 27 cells around every sample, about
// six times more points than the kernel supports reach; gathering once the
// points whose support meets the stretch, into a compact structure of
// arrays, makes each following sample read only those. The sums are the
// same as LevelSet::dolbow's (thesis eq. 2.9, 2.11) up to float summation
// order, so callers that need bit-identical values at a point seen from
// two sides (a brick face) use the level set's own evaluation there.
#pragma once

#include "pbls/core/level_set.h"

#include <cstdint>
#include <vector>

namespace pbls::render {

/// SegmentDolbow::Block (see there), at namespace scope so that
/// level_set_geometry.h can declare it without this header.
struct SegmentDolbowBlock {
  uint64_t owner = 0;     // LevelSetGeometry's id; 0: empty
  uint32_t key = 0;       // brick index
  size_t n = 0;           // points held
  std::vector<float> x, y, z, r2, inv_r;
  std::vector<float> c[10];
  /// Heap bytes held (the vectors' capacities).
  size_t bytes() const {
    size_t b = x.capacity() + y.capacity() + z.capacity() + r2.capacity() + inv_r.capacity();
    for (const auto& v : c) b += v.capacity();
    return b * sizeof(float);
  }
};

class SegmentDolbow {
 public:
  /// Floats per point in pack()'s table: x, y, z, r^2, 1/r, then the ten
  /// coefficients in c_'s layout, and one float of padding, so that a
  /// record is one 64-byte cache line.
  static constexpr size_t kRecord = 16;
  /// Everything gather() copies for a point, one record per point in index
  /// order (64-byte aligned records, see kRecord). Gathering from it reads
  /// one cache line per gathered point where the level set's own structure
  /// of arrays costs fifteen, one per column; the values are the same
  /// floats, so the sums are bit for bit those without the table.
  struct Records {
    std::vector<float> data;  // kRecord floats per point, over-allocated by one record for alignment
    size_t offset = 0;        // floats before the first record (64-byte alignment)
    const float* get() const { return data.data() + offset; }
    size_t bytes() const { return data.capacity() * sizeof(float); }
  };
  static Records pack(const LevelSet<3>& ls);

  /// Collects, in index order, the points j of `ls` with
  /// |x_j - [a, b]| < r_j (their kernel reaches the segment). With
  /// `records` (pack() of the same level set) the copies read from it.
  void gather(const LevelSet<3>& ls, const Vec3f& a, const Vec3f& b, const Records* records = nullptr);
  /// A compact copy of the points whose support reaches a box (a brick),
  /// in index order, in blocks of 8 (columns as in c_ below, padded with
  /// entries of radius 0). gather_block() over a segment inside the box
  /// selects the blocks of 8 holding a point whose support reaches the
  /// segment, and value() then sums over those blocks in place: no copy,
  /// and reads of a few kilobytes that stay in cache instead of the grid's
  /// rows and fifteen scattered columns.
  using Block = SegmentDolbowBlock;
  /// Fills `block` with the points of `ls` in the grid cells cell_lo - 1 to
  /// cell_lo + cells (per axis; a brick of `cells` cells at cell_lo and
  /// the cells its points' supports come from) whose distance to `box` is
  /// below their radius (times 1 + 1e-4, against rounding).
  static void build_block(const LevelSet<3>& ls, const int32_t cell_lo[3], int cells, const Box<3>& box,
                          Block& block);
  /// Copies the points of `block` whose support reaches [a, b]
  /// (|x_j - [a, b]| < r_j, as gather()) into this object, in the block's
  /// order: the samples that follow read only those (about half of the
  /// block's groups of 8 on a one-cell brick).
  void gather_block(const Block& block, const Vec3f& a, const Vec3f& b);
  /// phi at x (inside the block's box) from the whole block, summed so that
  /// the result depends only on the sequence of terms w_j S_j and w_j with
  /// weight at x in the block's order, which is the level set's index
  /// order (the r-th such term goes to lane r mod 8 of the vector sums;
  /// the scalar build adds them one at a time). Two blocks whose boxes both
  /// hold x hold the same points with non-zero weight at x, in the same
  /// order, so both give the same bits: the value on a face shared by two
  /// bricks (level_set_geometry.h). +infinity where no support reaches x.
  static float face_value(const Block& block, const Vec3f& x);
  /// Whether face_value's sums can be formed from the level set itself with
  /// the same bits (core_value): the AVX2+FMA kernels, positions stored as
  /// floats (the grid's cell is the largest support radius, so its 3^3
  /// cells around x hold every point with weight there).
  static bool canonical(const LevelSet<3>& ls);
  /// face_value(block, x)'s bits for any block whose box holds x, summed
  /// over the level set's grid instead (only where canonical(ls)): the
  /// same terms with weight, formed by the same operations, in the same
  /// index order, accumulated the same way. So a sample may come from a
  /// brick's block when this thread's cache holds it and from the level
  /// set otherwise, and the marcher's hits do not depend on the cache.
  static float core_value(const LevelSet<3>& ls, const Vec3f& x);
  /// sum_j w_j grad S_j(x - x_j) over the block (thesis eq. 2.11 times
  /// sum_j w_j, which the normal does not need); false where no support
  /// reaches x. x inside the block's box.
  static bool gradient(const Block& block, const Vec3f& x, Vec3f* g);
  /// After gather_block(): face_value(block, x) from the gathered points
  /// only, the same bits for x on the gathered segment (they hold every
  /// point with weight there, in the block's order, and the sum depends
  /// only on the sequence of terms with weight).
  float face_value(const Vec3f& x) const;
  /// After gather_block(): gradient(block, x, g) from the gathered points,
  /// for x on the gathered segment (the same points with weight, in
  /// another grouping, so equal up to float summation order).
  bool gradient(const Vec3f& x, Vec3f* g) const;
  /// Whether the last gather was gather_block() (value(), face_value() and
  /// gradient() then read the block).
  bool from_block() const { return block_ != nullptr; }
  size_t size() const { return n_; }
  /// phi at x, which must lie on the gathered segment; +infinity where no
  /// support reaches x.
  float value(const Vec3f& x) const;

 private:
  // Structure of arrays padded to a multiple of 8 with entries of radius 0
  // (they never weigh). c_[0..9]: a, g0, g1, g2, H00/2, H11/2, H22/2, H01,
  // H12, H02 (quadratic.h, the diagonal halved once here).
  std::vector<float> x_, y_, z_, r2_, inv_r_;
  std::vector<float> c_[10];
  std::vector<uint32_t> index_;
  size_t n_ = 0;
  // After gather_block: &run_, the points of the block whose support
  // reaches the segment, in the block's order (so in the level set's index
  // order), padded to whole groups of 8; value(), face_value() and
  // gradient() sum over those. Null after gather().
  const Block* block_ = nullptr;
  Block run_;
  static std::vector<uint32_t>& index_scratch();
};

}  // namespace pbls::render
