/// @file sampling.h
/// @brief Sampling an analytic shape into a cloud of signed distance points.
///
/// Points start on a lattice of spacing h and are jittered by up to
/// jitter * h / 2 along each axis, so the cloud is unorganised yet has no
/// holes larger than a cell. Each point's jitter comes from a random stream
/// keyed by (seed, lattice index): the cloud is the same for any number of
/// threads. Lattice blocks that cannot reach the kept region are skipped
/// using the 1-Lipschitz bound |sdf(p) - sdf(c)| <= |p - c|.
#pragma once

#include "pbls/core/point_cloud.h"
#include "pbls/core/shapes.h"

namespace pbls {

enum class SampleFill {
  Band,    ///< |sdf| < band
  Inside,  ///< sdf < band: the band and the whole interior
  Volume,  ///< every lattice point of the domain
};

template <int D>
struct SampleParams {
  float spacing = 0.05f;  ///< lattice spacing h
  float band = 0.0f;      ///< half-width of the kept band; 0 means 6 h
  SampleFill fill = SampleFill::Band;
  float jitter = 0.5f;    ///< in [0, 1]: 0 a regular lattice, 1 anywhere in its cell
  uint64_t seed = 1;
  Box<D> domain;          ///< region sampled; empty means the shape's bounds grown by the band
};

/// Samples `shape`; values are the shape's sdf at each point. Throws
/// pbls::Error for a non-positive spacing, a jitter outside [0, 1], or more
/// than 2^31 lattice points.
template <int D>
PointCloud<D> sample_shape(const Shape<D>& shape, const SampleParams<D>& params);

extern template PointCloud<1> sample_shape(const Shape<1>&, const SampleParams<1>&);
extern template PointCloud<2> sample_shape(const Shape<2>&, const SampleParams<2>&);
extern template PointCloud<3> sample_shape(const Shape<3>&, const SampleParams<3>&);

}  // namespace pbls
