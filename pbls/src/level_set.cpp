#include "pbls/level_set.h"

#include "pbls/error.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <sstream>

namespace pbls {

template <int D>
LevelSet<D>::LevelSet(PointCloud<D> cloud, const LevelSetParams& params) : params_(params) {
  if (!(params.radius > 0.0f) || !std::isfinite(params.radius)) {
    std::ostringstream os;
    os << "level set: kernel radius must be positive and finite, got " << params.radius;
    throw Error(os.str());
  }
  cloud.validate();
  cloud_ = std::move(cloud);
  float cell = params.radius;
  if (cloud_.has_radius())
    for (float r : cloud_.radius) cell = std::max(cell, r);
  perm_ = grid_.sort(cloud_, cell);
  bounds_ = cloud_.bounds();
  fit_all();
}

template <int D>
void LevelSet<D>::set_values(const std::vector<float>& values) {
  if (values.size() != cloud_.size()) throw Error("level set: set_values got the wrong number of values");
  for (size_t i = 0; i < values.size(); ++i)
    if (!std::isfinite(values[i]))
      throw Error("level set: point " + std::to_string(i) + ": non-finite value");
  cloud_.value = values;
  fit_all();
}

template <int D>
void LevelSet<D>::refit() {
  for (size_t i = 0; i < cloud_.size(); ++i)
    if (!std::isfinite(cloud_.value[i]))
      throw Error("level set: point " + std::to_string(i) + ": non-finite value");
  fit_all();
}

template <int D>
void LevelSet<D>::fit_all() {
  const size_t n = cloud_.size();
  fits_.resize(n);
  kinds_.resize(n);
  std::vector<float> used_radius(n);
  std::vector<int> neighbors(n);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 512), [&](const tbb::blocked_range<size_t>& range) {
    Fitter<D> fitter(cloud_, grid_, params_.fit);
    for (size_t i = range.begin(); i != range.end(); ++i) {
      const FitResult<D> r = fitter.fit_point(uint32_t(i), point_radius(i));
      fits_[i] = r.q;
      kinds_[i] = r.kind;
      used_radius[i] = r.radius;
      neighbors[i] = r.neighbors;
    }
  });
  report_ = FitReport{};
  report_.points = n;
  report_.min_neighbors = n ? std::numeric_limits<int>::max() : 0;
  for (size_t i = 0; i < n; ++i) {
    ++report_.by_kind[size_t(kinds_[i])];
    report_.max_radius = std::max(report_.max_radius, used_radius[i]);
    report_.min_neighbors = std::min(report_.min_neighbors, neighbors[i]);
  }
}

template <int D>
size_t LevelSet<D>::memory_bytes() const {
  size_t b = 0;
  for (int k = 0; k < D; ++k) b += cloud_.pos[k].capacity() * sizeof(float) + cloud_.velocity[k].capacity() * sizeof(float);
  b += cloud_.value.capacity() * sizeof(float) + cloud_.radius.capacity() * sizeof(float);
  b += fits_.capacity() * sizeof(Quadratic<D>) + kinds_.capacity() + perm_.capacity() * sizeof(uint32_t);
  b += (grid_.num_cells() + 1) * sizeof(uint32_t);
  return b;
}

template class LevelSet<1>;
template class LevelSet<2>;
template class LevelSet<3>;

}  // namespace pbls
