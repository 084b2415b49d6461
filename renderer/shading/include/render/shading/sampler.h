/// @file sampler.h
/// @brief Deterministic per-pixel sample sequences.
///
/// Contract: the numbers a pixel sample draws depend only on (seed, pixel,
/// sample index, dimension), never on the thread, tile or order in which
/// pixels are rendered; so images are bit-identical for any thread count.
/// Usage per sample: start(pixel, index) then get_1d()/get_2d() in a fixed
/// order of dimensions.
#pragma once

#include "render/shading/math.h"

namespace pbls::render {

class Sampler {
 public:
  explicit Sampler(uint64_t seed = 0, int samples_per_pixel = 16);
  void start(const Vec2i& pixel, int sample_index);
  float get_1d();
  Vec2f get_2d();
  /// The 2D sample for the pixel-plane position (the first dimensions).
  Vec2f get_pixel_2d();
  int samples_per_pixel() const { return spp_; }
  uint64_t seed() const { return seed_; }

 private:
  uint64_t seed_;
  int spp_;
  Vec2i pixel_ = Vec2i::Zero();
  int index_ = 0;
  int dim_ = 0;
  uint64_t pixel_hash_ = 0;
};

}  // namespace pbls::render
