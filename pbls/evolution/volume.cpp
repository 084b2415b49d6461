#include "pbls/evolution/volume.h"

#include "pbls/base/error.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <cmath>
#include <sstream>
#include <vector>

namespace pbls {

namespace {

constexpr int kBlock = 8;

// H(q) = 1/2 + 945/512 (q - 20/9 q^3 + 14/5 q^5 - 12/7 q^7 + 11/27 q^9) on
// [-1, 1], the integral of delta(q) = 945/512 (1 - 11/3 q^2)(1 - q^2)^3.
double smooth_heaviside(double q) {
  if (q <= -1.0) return 0.0;
  if (q >= 1.0) return 1.0;
  const double q2 = q * q;
  return 0.5 + (945.0 / 512.0) * q *
                   (1.0 + q2 * (-20.0 / 9.0 + q2 * (14.0 / 5.0 + q2 * (-12.0 / 7.0 + q2 * (11.0 / 27.0)))));
}

// Empty: no point's support reaches the block (decided afterwards, see
// lattice_volume).
enum class BlockClass { Outside, Inside, Mixed, Empty };

// Sums h^D H(-d / eps) over the lattice of spacing h on `dom`, in blocks.
// classify(box) decides a block, returns Mixed (evaluate its cells) or
// Empty; cell(x) returns the distance estimate d at a cell centre. Empty
// blocks connected through empty blocks (across faces) to the domain's
// boundary are outside: that region surrounds everything the points
// describe. The others, enclosed empty regions such as the core of a
// narrow-band sample, are decided by empty_inside(box).
template <int D, class Classify, class Cell, class EmptyInside>
VolumeEstimate lattice_volume(const Box<D>& dom, double h, double eps, Classify&& classify, Cell&& cell,
                              EmptyInside&& empty_inside) {
  using Idx = Eigen::Matrix<long long, D, 1>;
  Idx n, nb;
  long long nblocks = 1;
  double total = 1.0;
  for (int k = 0; k < D; ++k) {
    n[k] = std::max<long long>(1, (long long)std::ceil((double(dom.hi[k]) - double(dom.lo[k])) / h));
    nb[k] = (n[k] + kBlock - 1) / kBlock;
    nblocks *= nb[k];
    total *= double(n[k]);
  }
  if (total > 4e9) {
    std::ostringstream os;
    os << "volume: " << total << " quadrature cells at spacing " << h << " is too many; use a larger cell";
    throw Error(os.str());
  }
  auto block_index = [&](long long bl) {
    Idx bi;
    for (int k = 0; k < D; ++k) {
      bi[k] = bl % nb[k];
      bl /= nb[k];
    }
    return bi;
  };
  auto block_box = [&](const Idx& bi, Idx& lo, Idx& hi) {
    Box<D> box;
    for (int k = 0; k < D; ++k) {
      lo[k] = bi[k] * kBlock;
      hi[k] = std::min(n[k], lo[k] + kBlock);
      box.lo[k] = float(double(dom.lo[k]) + double(lo[k]) * h);
      box.hi[k] = float(double(dom.lo[k]) + double(hi[k]) * h);
    }
    return box;
  };
  std::vector<BlockClass> cls(static_cast<size_t>(nblocks));
  tbb::parallel_for(tbb::blocked_range<long long>(0, nblocks, 16), [&](const tbb::blocked_range<long long>& range) {
    for (long long bl = range.begin(); bl != range.end(); ++bl) {
      Idx lo, hi;
      cls[size_t(bl)] = classify(block_box(block_index(bl), lo, hi));
    }
  });
  // Flood fill the empty blocks from the boundary (sequential, in index
  // order: deterministic).
  std::vector<char> exterior(size_t(nblocks), 0);
  std::vector<long long> stack;
  for (long long bl = 0; bl < nblocks; ++bl) {
    if (cls[size_t(bl)] != BlockClass::Empty) continue;
    const Idx bi = block_index(bl);
    bool boundary = false;
    for (int k = 0; k < D; ++k) boundary = boundary || bi[k] == 0 || bi[k] == nb[k] - 1;
    if (boundary) {
      exterior[size_t(bl)] = 1;
      stack.push_back(bl);
    }
  }
  while (!stack.empty()) {
    const long long bl = stack.back();
    stack.pop_back();
    const Idx bi = block_index(bl);
    long long stride = 1;
    for (int k = 0; k < D; ++k) {
      for (int s = -1; s <= 1; s += 2) {
        const long long c = bi[k] + s;
        if (c < 0 || c >= nb[k]) continue;
        const long long nbr = bl + s * stride;
        if (cls[size_t(nbr)] == BlockClass::Empty && !exterior[size_t(nbr)]) {
          exterior[size_t(nbr)] = 1;
          stack.push_back(nbr);
        }
      }
      stride *= nb[k];
    }
  }
  std::vector<double> part(size_t(nblocks), 0.0);
  std::vector<size_t> evals(size_t(nblocks), 0);
  const double cell_volume = std::pow(h, D);
  tbb::parallel_for(tbb::blocked_range<long long>(0, nblocks, 16), [&](const tbb::blocked_range<long long>& range) {
    for (long long bl = range.begin(); bl != range.end(); ++bl) {
      Idx lo, hi;
      const Box<D> box = block_box(block_index(bl), lo, hi);
      long long cells = 1;
      for (int k = 0; k < D; ++k) cells *= hi[k] - lo[k];
      BlockClass c = cls[size_t(bl)];
      if (c == BlockClass::Empty)
        c = !exterior[size_t(bl)] && empty_inside(box) ? BlockClass::Inside : BlockClass::Outside;
      if (c == BlockClass::Outside) continue;
      if (c == BlockClass::Inside) {
        part[size_t(bl)] = double(cells) * cell_volume;
        continue;
      }
      double s = 0.0;
      Idx g = lo;
      for (;;) {
        VecD<D> x;
        for (int k = 0; k < D; ++k) x[k] = double(dom.lo[k]) + (double(g[k]) + 0.5) * h;
        s += smooth_heaviside(-cell(x) / eps);
        int k = 0;
        for (; k < D; ++k) {
          if (++g[k] < hi[k]) break;
          g[k] = lo[k];
        }
        if (k == D) break;
      }
      part[size_t(bl)] = s * cell_volume;
      evals[size_t(bl)] = size_t(cells);
    }
  });
  VolumeEstimate est;
  est.cell = h;
  for (long long b = 0; b < nblocks; ++b) {
    est.volume += part[size_t(b)];
    est.evaluations += evals[size_t(b)];
    if (cls[size_t(b)] == BlockClass::Mixed) ++est.mixed_blocks;
    else ++est.decided_blocks;
    if (cls[size_t(b)] == BlockClass::Empty && exterior[size_t(b)]) ++est.exterior_blocks;
  }
  return est;
}

template <int D>
VolumeEstimate level_set_volume(const LevelSet<D>& ls, double h, double eps, bool unsupported_outside) {
  const PointCloud<D>& c = ls.points();
  const NeighborGrid<D>& grid = ls.grid();
  const float reach = grid.cell_size();  // the largest kernel radius
  Box<D> dom = ls.bounds();
  dom.lo.array() -= reach;
  dom.hi.array() += reach;

  // Sign of the nearest point's linear extrapolation: decides what no
  // point's support reaches.
  auto far_sign_inside = [&](const Vec<D>& x) {
    thread_local std::vector<uint32_t> idx;
    thread_local std::vector<float> d2;
    grid.knn(c, x, 1, idx, d2);
    if (idx.empty()) return false;
    const uint32_t j = idx[0];
    const Vec<D> d = x - c.position(j);
    const Quadratic<D> q = ls.fit(j);
    return q.constant() + q.gradient0().dot(d) < 0.0f;
  };

  auto classify = [&](const Box<D>& box) {
    const Vec<D> ctr = box.center();
    const float half_diag = 0.5f * box.extent().norm();
    bool any = false, all_pos = true, all_neg = true;
    grid.for_each_range(ctr, half_diag + reach, [&](uint32_t b, uint32_t e) {
      for (uint32_t j = b; j < e && (all_pos || all_neg); ++j) {
        const Vec<D> xj = c.position(j);
        const float r = ls.point_radius(j);
        // Nearest and farthest distance from x_j to the box.
        float near2 = 0.0f, far2 = 0.0f;
        for (int k = 0; k < D; ++k) {
          const float a = box.lo[k] - xj[k], bb = xj[k] - box.hi[k];
          const float dn = std::max({a, bb, 0.0f});
          const float df = std::max(std::abs(a), std::abs(bb));
          near2 += dn * dn;
          far2 += df * df;
        }
        if (near2 >= r * r) continue;
        any = true;
        const float rr = std::min(r, std::sqrt(far2));
        const Quadratic<D> q = ls.fit(j);
        const float spread = q.gradient0().norm() * rr + 0.5f * q.hessian().norm() * rr * rr;
        if (q.constant() - spread <= 0.0f) all_pos = false;
        if (q.constant() + spread >= 0.0f) all_neg = false;
      }
    });
    if (!any) return BlockClass::Empty;
    if (all_pos) return BlockClass::Outside;
    if (all_neg) return BlockClass::Inside;
    return BlockClass::Mixed;
  };

  auto cell = [&](const VecD<D>& xd) -> double {
    const Vec<D> x = xd.template cast<float>();
    const DolbowSample<D> s = ls.template dolbow<kValue | kGradient>(x);
    if (!s.valid()) return !unsupported_outside && far_sign_inside(x) ? -1e30 : 1e30;
    const double g = double(s.gradient.norm());
    if (!(g > 1e-6)) return s.value < 0.0f ? -1e30 : 1e30;
    return double(s.value) / g;
  };
  auto empty_inside = [&](const Box<D>& box) { return !unsupported_outside && far_sign_inside(box.center()); };
  return lattice_volume<D>(dom, h, eps, classify, cell, empty_inside);
}

template <int D>
VolumeEstimate shape_volume(const Shape<D>& shape, double h, double eps) {
  Box<D> dom = shape.bounds();
  dom.lo.array() -= float(4.0 * eps);
  dom.hi.array() += float(4.0 * eps);
  auto classify = [&](const Box<D>& box) {
    const VecD<D> ctr = box.center().template cast<double>();
    const double half_diag = 0.5 * double(box.extent().norm());
    const double s = shape.sdf(ctr);
    // The sdf is 1-Lipschitz: |s| beyond the half diagonal plus eps decides.
    if (s > half_diag + eps) return BlockClass::Outside;
    if (s < -half_diag - eps) return BlockClass::Inside;
    return BlockClass::Mixed;
  };
  auto cell = [&](const VecD<D>& x) { return shape.sdf(x); };
  return lattice_volume<D>(dom, h, eps, classify, cell, [](const Box<D>&) { return false; });
}

void check_params(const VolumeParams& p, bool need_cell) {
  if (need_cell && p.cell == 0.0f) throw Error("volume: the cell size must be given for an analytic shape");
  if (!(p.cell >= 0.0f) || !std::isfinite(p.cell)) throw Error("volume: cell size must be positive and finite");
  if (!(p.smoothing > 0.0f) || !std::isfinite(p.smoothing))
    throw Error("volume: smoothing must be positive and finite");
}

}  // namespace

template <int D>
VolumeEstimate measure_volume(const LevelSet<D>& ls, const VolumeParams& params) {
  check_params(params, false);
  if (ls.empty()) return {};
  const double h = params.cell > 0.0f ? double(params.cell) : 0.25 * double(ls.radius());
  VolumeEstimate est = level_set_volume(ls, h, double(params.smoothing) * h, params.unsupported_outside);
  if (params.coarse)
    est.coarse_volume =
        level_set_volume(ls, 2.0 * h, 2.0 * double(params.smoothing) * h, params.unsupported_outside).volume;
  return est;
}

template <int D>
VolumeEstimate measure_volume(const Shape<D>& shape, const VolumeParams& params) {
  check_params(params, true);
  const double h = double(params.cell);
  VolumeEstimate est = shape_volume(shape, h, double(params.smoothing) * h);
  if (params.coarse) est.coarse_volume = shape_volume(shape, 2.0 * h, 2.0 * double(params.smoothing) * h).volume;
  return est;
}

template VolumeEstimate measure_volume(const LevelSet<2>&, const VolumeParams&);
template VolumeEstimate measure_volume(const LevelSet<3>&, const VolumeParams&);
template VolumeEstimate measure_volume(const Shape<2>&, const VolumeParams&);
template VolumeEstimate measure_volume(const Shape<3>&, const VolumeParams&);

}  // namespace pbls
