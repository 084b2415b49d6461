/// @file rng.h
/// @brief Small deterministic random numbers for sampling and tests.
///
/// PCG32 (O'Neill 2014, "PCG: A family of simple fast space-efficient
/// statistically good algorithms"): 64-bit LCG state, XSH-RR output. Streams
/// are seeded from a 64-bit key through SplitMix64 so that a (seed, index)
/// pair always gives the same sequence whatever the thread schedule.
#pragma once

#include <cstdint>

namespace pbls {

inline uint64_t splitmix64(uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

class Rng {
 public:
  explicit Rng(uint64_t seed = 0, uint64_t stream = 0) {
    inc_ = (splitmix64(stream) << 1u) | 1u;
    state_ = 0;
    next_u32();
    state_ += splitmix64(seed);
    next_u32();
  }

  uint32_t next_u32() {
    const uint64_t old = state_;
    state_ = old * 6364136223846793005ull + inc_;
    const uint32_t xorshifted = static_cast<uint32_t>(((old >> 18u) ^ old) >> 27u);
    const uint32_t rot = static_cast<uint32_t>(old >> 59u);
    return (xorshifted >> rot) | (xorshifted << ((32u - rot) & 31u));
  }

  /// Uniform in [0, 1): the top 24 bits, so the result is exactly a float
  /// below 1.
  float uniform() { return static_cast<float>(next_u32() >> 8) * 0x1p-24f; }
  double uniform_double() {
    const uint64_t hi = next_u32(), lo = next_u32();
    return static_cast<double>(((hi << 32) | lo) >> 11) * 0x1p-53;
  }
  /// Uniform in [a, b).
  float uniform(float a, float b) { return a + (b - a) * uniform(); }

 private:
  uint64_t state_ = 0;
  uint64_t inc_ = 1;
};

}  // namespace pbls
