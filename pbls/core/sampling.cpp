#include "pbls/core/sampling.h"

#include "pbls/base/error.h"
#include "pbls/base/rng.h"

#include <tbb/parallel_for.h>

#include <cmath>
#include <sstream>

namespace pbls {

template <int D>
PointCloud<D> sample_shape(const Shape<D>& shape, const SampleParams<D>& params) {
  const float h = params.spacing;
  if (!(h > 0.0f) || !std::isfinite(h)) throw Error("sampling: spacing must be positive and finite");
  if (!(params.jitter >= 0.0f && params.jitter <= 1.0f)) throw Error("sampling: jitter must be in [0, 1]");
  const float band = params.band > 0.0f ? params.band : 6.0f * h;
  Box<D> dom = params.domain;
  if (dom.empty()) {
    dom = shape.bounds();
    dom.lo.array() -= band;
    dom.hi.array() += band;
  }
  Eigen::Matrix<long long, D, 1> n;
  double total = 1.0;
  for (int k = 0; k < D; ++k) {
    n[k] = (long long)std::floor(double(dom.hi[k] - dom.lo[k]) / h) + 1;
    total *= double(n[k]);
  }
  if (total > double(1ll << 31)) {
    std::ostringstream os;
    os << "sampling: " << total << " lattice points at spacing " << h << " is too many";
    throw Error(os.str());
  }

  // Blocks of B^D lattice points; a block is skipped when the sdf at its
  // centre proves no point in it (jitter included) can be kept.
  constexpr int B = 8;
  Eigen::Matrix<long long, D, 1> nb;
  long long nblocks = 1;
  for (int k = 0; k < D; ++k) {
    nb[k] = (n[k] + B - 1) / B;
    nblocks *= nb[k];
  }
  const double reach = std::sqrt(double(D)) * (0.5 * B * h + 0.5 * params.jitter * h);
  std::vector<PointCloud<D>> parts(static_cast<size_t>(nblocks));
  tbb::parallel_for(0ll, nblocks, [&](long long bl) {
    Eigen::Matrix<long long, D, 1> bi;
    long long rest = bl;
    for (int k = 0; k < D; ++k) {
      bi[k] = rest % nb[k];
      rest /= nb[k];
    }
    VecD<D> centre;
    for (int k = 0; k < D; ++k) centre[k] = double(dom.lo[k]) + (double(bi[k] * B) + 0.5 * (B - 1)) * h;
    const double sc = shape.sdf(centre);
    if (params.fill == SampleFill::Band && std::abs(sc) - reach >= band) return;
    if (params.fill == SampleFill::Inside && sc - reach >= band) return;
    PointCloud<D>& out = parts[size_t(bl)];
    Eigen::Matrix<long long, D, 1> li = Eigen::Matrix<long long, D, 1>::Zero();
    for (;;) {
      Eigen::Matrix<long long, D, 1> g = bi * B + li;
      bool inside = true;
      for (int k = 0; k < D; ++k) inside = inside && g[k] < n[k];
      if (inside) {
        long long lin = 0;
        for (int k = D - 1; k >= 0; --k) lin = lin * n[k] + g[k];
        Rng rng(params.seed, uint64_t(lin));
        VecD<D> p;
        for (int k = 0; k < D; ++k)
          p[k] = double(dom.lo[k]) + double(g[k]) * h + double(params.jitter) * h * (double(rng.uniform()) - 0.5);
        const double s = shape.sdf(p);
        const bool keep = params.fill == SampleFill::Volume || (params.fill == SampleFill::Inside && s < band) ||
                          (params.fill == SampleFill::Band && std::abs(s) < band);
        if (keep) out.push_back(p.template cast<float>(), float(s));
      }
      int k = 0;
      for (; k < D; ++k) {
        if (++li[k] < B) break;
        li[k] = 0;
      }
      if (k == D) break;
    }
  });
  PointCloud<D> cloud;
  size_t total_pts = 0;
  for (const auto& p : parts) total_pts += p.size();
  cloud.reserve(total_pts);
  for (const auto& p : parts) cloud.append(p);
  return cloud;
}

template PointCloud<1> sample_shape(const Shape<1>&, const SampleParams<1>&);
template PointCloud<2> sample_shape(const Shape<2>&, const SampleParams<2>&);
template PointCloud<3> sample_shape(const Shape<3>&, const SampleParams<3>&);

}  // namespace pbls
