// Padded, shuffled, Owen-scrambled Sobol sampler (Burley 2020, "Practical
// Hash-based Owen Scrambling", JCGT 9(4)).
//
// Every call of get_1d/get_2d consumes one "slot". Each slot draws from its
// own copy of the 2D Sobol (0,2)-sequence: the sample index is shuffled by an
// Owen scramble of the index bits (which maps each aligned block of 2^m
// indices onto another aligned block, so the first 2^m samples of a pixel
// stay a (0,m,2)-net), and each coordinate is Owen-scrambled with its own
// seed. The seeds are hashes of (seed, pixel, slot), so slots are mutually
// independent randomisations: padding in Burley's sense, which removes the
// correlation between dimensions that plain high-dimensional Sobol shows in
// its poorly distributed 2D projections.
//
// Slot 0 is reserved for the pixel position (get_pixel_2d), whichever order
// it is called in. From slot kMaxStratifiedSlots on the numbers come from a
// PCG32 stream keyed on (seed, pixel, index, slot): at that depth a path
// contributes through so many dimensions that stratification of one pair
// no longer reduces the variance, and the hash is cheaper.
#include "render/shading/sampler.h"

#include "pbls/base/error.h"
#include "pbls/base/rng.h"
#include "render/shading/sobol.h"

#include <string>

namespace pbls::render {

namespace {

constexpr int kMaxStratifiedSlots = 64;

// Independent 32-bit seeds for the three scrambles of one slot.
struct SlotSeeds {
  uint32_t shuffle, x, y;
};

SlotSeeds slot_seeds(uint64_t pixel_hash, int slot) {
  const uint64_t h0 = splitmix64(pixel_hash ^ (static_cast<uint64_t>(slot) * 0x9e3779b97f4a7c15ull));
  const uint64_t h1 = splitmix64(h0);
  return {static_cast<uint32_t>(h0), static_cast<uint32_t>(h0 >> 32), static_cast<uint32_t>(h1)};
}

Vec2f scrambled_sobol_2d(uint32_t index, const SlotSeeds& s) {
  const uint32_t i = owen_scramble(index, s.shuffle);
  return Vec2f(u32_to_unit_float(owen_scramble(sobol_u32(i, 0), s.x)),
               u32_to_unit_float(owen_scramble(sobol_u32(i, 1), s.y)));
}

}  // namespace

Sampler::Sampler(uint64_t seed, int samples_per_pixel) : seed_(seed), spp_(samples_per_pixel) {
  if (samples_per_pixel < 1) {
    throw Error("sampler: samples_per_pixel must be at least 1, got " + std::to_string(samples_per_pixel));
  }
}

void Sampler::start(const Vec2i& pixel, int sample_index) {
  if (sample_index < 0) throw Error("sampler: negative sample index " + std::to_string(sample_index));
  pixel_ = pixel;
  index_ = sample_index;
  dim_ = 1;
  const uint64_t packed = (static_cast<uint64_t>(static_cast<uint32_t>(pixel.x())) << 32) |
                          static_cast<uint32_t>(pixel.y());
  pixel_hash_ = splitmix64(splitmix64(seed_) ^ packed);
}

Vec2f Sampler::get_pixel_2d() {
  return scrambled_sobol_2d(static_cast<uint32_t>(index_), slot_seeds(pixel_hash_, 0));
}

Vec2f Sampler::get_2d() {
  const int slot = dim_++;
  if (slot >= kMaxStratifiedSlots) {
    Rng rng(pixel_hash_ + splitmix64(static_cast<uint64_t>(index_)), static_cast<uint64_t>(slot));
    const float x = rng.uniform();
    return Vec2f(x, rng.uniform());
  }
  return scrambled_sobol_2d(static_cast<uint32_t>(index_), slot_seeds(pixel_hash_, slot));
}

float Sampler::get_1d() {
  const int slot = dim_++;
  if (slot >= kMaxStratifiedSlots) {
    Rng rng(pixel_hash_ + splitmix64(static_cast<uint64_t>(index_)), static_cast<uint64_t>(slot));
    return rng.uniform();
  }
  const SlotSeeds s = slot_seeds(pixel_hash_, slot);
  const uint32_t i = owen_scramble(static_cast<uint32_t>(index_), s.shuffle);
  return u32_to_unit_float(owen_scramble(sobol_u32(i, 0), s.x));
}

}  // namespace pbls::render
