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

#include <vector>

namespace pbls::render {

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
};

}  // namespace pbls::render
