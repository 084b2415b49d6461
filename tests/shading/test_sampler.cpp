// The padded Owen-scrambled Sobol sampler: determinism, stratification,
// decorrelation.
#include "render/shading/sampler.h"
#include "render/shading/sobol.h"

#include <doctest/doctest.h>

#include <cmath>
#include <map>
#include <vector>

using namespace pbls::render;

namespace {

// Draws the fixed dimension layout a path tracer would: pixel, then
// alternating 1D and 2D slots.
std::vector<float> draw(Sampler& s, const Vec2i& pixel, int index) {
  s.start(pixel, index);
  std::vector<float> v;
  const Vec2f p = s.get_pixel_2d();
  v.insert(v.end(), {p.x(), p.y()});
  for (int k = 0; k < 40; ++k) {
    if (k % 3 == 0) {
      v.push_back(s.get_1d());
    } else {
      const Vec2f q = s.get_2d();
      v.insert(v.end(), {q.x(), q.y()});
    }
  }
  return v;
}

// Every elementary interval [a 2^-i, (a+1) 2^-i) x [b 2^-j, (b+1) 2^-j) with
// i + j = m holds exactly one of the 2^m points: the (0, m, 2)-net property.
bool is_02_net(const std::vector<Vec2f>& pts, int m) {
  for (int i = 0; i <= m; ++i) {
    const int j = m - i;
    std::vector<int> count(size_t(1) << m, 0);
    for (const Vec2f& p : pts) {
      const int a = static_cast<int>(std::ldexp(p.x(), i)), b = static_cast<int>(std::ldexp(p.y(), j));
      ++count[(static_cast<size_t>(a) << j) | static_cast<size_t>(b)];
    }
    for (int c : count) {
      if (c != 1) return false;
    }
  }
  return true;
}

double correlation(const std::vector<double>& a, const std::vector<double>& b) {
  const double n = static_cast<double>(a.size());
  double ma = 0, mb = 0;
  for (size_t i = 0; i < a.size(); ++i) ma += a[i] / n, mb += b[i] / n;
  double sab = 0, saa = 0, sbb = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    sab += (a[i] - ma) * (b[i] - mb);
    saa += (a[i] - ma) * (a[i] - ma);
    sbb += (b[i] - mb) * (b[i] - mb);
  }
  return sab / std::sqrt(saa * sbb);
}

}  // namespace

TEST_CASE("Sobol direction numbers: the first two dimensions are a (0,2)-sequence") {
  // Each aligned block of 2^m points is a (0, m, 2)-net; checked for the
  // first blocks of sizes 2^1 .. 2^12 and a block far down the sequence.
  for (int m = 1; m <= 12; ++m) {
    for (uint32_t start : {0u, 7u << m}) {
      std::vector<Vec2f> pts;
      for (uint32_t i = 0; i < (1u << m); ++i) {
        pts.emplace_back(u32_to_unit_float(sobol_u32(start + i, 0)), u32_to_unit_float(sobol_u32(start + i, 1)));
      }
      CHECK_MESSAGE(is_02_net(pts, m), "m = " << m << ", start = " << start);
    }
  }
}

TEST_CASE("Owen scrambling keeps the net property and changes the points") {
  constexpr int m = 8;
  std::vector<Vec2f> pts;
  int unchanged = 0;
  for (uint32_t i = 0; i < (1u << m); ++i) {
    const uint32_t x = sobol_u32(i, 0), y = sobol_u32(i, 1);
    const uint32_t sx = owen_scramble(x, 0x1234u), sy = owen_scramble(y, 0xabcdu);
    unchanged += (sx == x);
    pts.emplace_back(u32_to_unit_float(sx), u32_to_unit_float(sy));
  }
  CHECK(is_02_net(pts, m));
  CHECK(unchanged < 4);
}

TEST_CASE("Sampler: numbers depend only on (seed, pixel, index, dimension)") {
  Sampler a(42, 64), b(42, 64);
  std::map<std::pair<int, int>, std::vector<float>> first;
  for (int y = 0; y < 4; ++y) {
    for (int x = 0; x < 4; ++x) {
      for (int i = 0; i < 8; ++i) first[{y * 4 + x, i}] = draw(a, Vec2i(x, y), i);
    }
  }
  // Another sampler visiting pixels and indices in a scrambled order, with
  // unrelated draws in between, must reproduce every number bit for bit.
  for (int k = 15; k >= 0; --k) {
    const int x = (k * 7) % 4, y = ((k * 7) / 4) % 4;
    for (int i = 7; i >= 0; --i) {
      draw(b, Vec2i(3 - x, y), (i + 3) % 8);
      CHECK(draw(b, Vec2i(x, y), i) == first[{y * 4 + x, i}]);
    }
  }
  // The pixel sample does not depend on when it is asked for.
  b.start(Vec2i(2, 1), 5);
  b.get_1d();
  b.get_2d();
  const Vec2f late = b.get_pixel_2d();
  CHECK(late.x() == first[{6, 5}][0]);
  CHECK(late.y() == first[{6, 5}][1]);
  // A different seed gives different numbers.
  Sampler c(43, 64);
  CHECK(draw(c, Vec2i(0, 0), 0) != first[{0, 0}]);
}

TEST_CASE("Sampler: each 2D slot of a pixel's first 2^m samples is a (0,m,2)-net") {
  Sampler s(7, 256);
  for (int m : {4, 6, 8}) {
    const int n = 1 << m;
    std::vector<Vec2f> pixel_pts, slot_pts;
    std::vector<int> strata(n, 0);
    for (int i = 0; i < n; ++i) {
      s.start(Vec2i(3, 7), i);
      pixel_pts.push_back(s.get_pixel_2d());
      for (int k = 0; k < 4; ++k) s.get_2d();
      slot_pts.push_back(s.get_2d());
      ++strata[static_cast<int>(s.get_1d() * n)];
    }
    CHECK_MESSAGE(is_02_net(pixel_pts, m), "pixel dimensions, m = " << m);
    CHECK_MESSAGE(is_02_net(slot_pts, m), "slot 6, m = " << m);
    bool one_each = true;
    for (int c : strata) one_each = one_each && c == 1;
    CHECK_MESSAGE(one_each, "1D slot, m = " << m);
  }
}

TEST_CASE("Sampler: pixels and dimensions are decorrelated") {
  // Pearson correlation of n pairs of independent uniforms has standard
  // deviation 1 / sqrt(n - 1) = 0.022 at n = 2048; 0.1 is 4.5 sigma, and
  // a shared scramble (the failure this guards against) gives 1.
  constexpr int n = 2048;
  Sampler s(1, n);
  std::vector<double> px0, px1, d_a, d_b, d_c;
  for (int i = 0; i < n; ++i) {
    s.start(Vec2i(10, 10), i);
    const Vec2f p0 = s.get_pixel_2d();
    const Vec2f q = s.get_2d();
    const float r = s.get_1d();
    px0.push_back(p0.x());
    d_a.push_back(q.x());
    d_b.push_back(r);
    d_c.push_back(p0.y());
    s.start(Vec2i(11, 10), i);
    px1.push_back(s.get_pixel_2d().x());
  }
  CHECK(std::abs(correlation(px0, px1)) < 0.1);
  CHECK(std::abs(correlation(px0, d_a)) < 0.1);
  CHECK(std::abs(correlation(d_a, d_b)) < 0.1);
  CHECK(std::abs(correlation(d_c, d_a)) < 0.1);
  // Neighbouring pixels must not share points either.
  int equal = 0;
  for (int i = 0; i < n; ++i) equal += (px0[i] == px1[i]);
  CHECK(equal < 4);
}

TEST_CASE("Sampler: deep dimensions fall back to a hashed stream, still deterministic, in the unit interval") {
  Sampler s(3, 16);
  std::vector<float> first;
  for (int pass = 0; pass < 2; ++pass) {
    s.start(Vec2i(5, 9), 11);
    for (int k = 0; k < 200; ++k) {
      const float v = (k % 2) ? s.get_1d() : s.get_2d().y();
      CHECK(v >= 0.0f);
      CHECK(v < 1.0f);
      if (pass == 0) {
        first.push_back(v);
      } else {
        CHECK(v == first[k]);
      }
    }
  }
  // The fallback stream differs between sample indices: the same layout
  // of draws for index 12 shares no value with index 11 beyond chance.
  s.start(Vec2i(5, 9), 12);
  int equal = 0;
  for (int k = 0; k < 200; ++k) equal += ((k % 2) ? s.get_1d() : s.get_2d().y()) == first[k];
  CHECK(equal < 4);
}

TEST_CASE("Sobol: the byte-table evaluation gives the bitwise definition's bits") {
  // sobol_u32 (four table lookups) must equal sobol_u32_bitwise (one XOR
  // per set bit of the index, the definition) for every index the sampler
  // can pass: the Owen-shuffled indices are arbitrary 32-bit numbers, so
  // check the edges of each byte and a hashed spread of full-width indices.
  for (int dim = 0; dim < 2; ++dim) {
    for (uint32_t b = 0; b < 4; ++b)
      for (const uint32_t x : {0u, 1u, 0x80u, 0xffu, 0x5au})
        CHECK(sobol_u32(x << (8 * b), dim) == sobol_u32_bitwise(x << (8 * b), dim));
    uint32_t h = 12345u;
    for (int i = 0; i < 100000; ++i) {
      h = owen_scramble(uint32_t(i), 0x9e3779b9u) ^ (h * 747796405u + 2891336453u);
      REQUIRE(sobol_u32(h, dim) == sobol_u32_bitwise(h, dim));
    }
  }
  // The table is a compile-time constant: its use in constant expressions
  // is checked by the compiler too.
  static_assert(sobol_u32(0xffffffffu, 0) == 0xffffffffu);
  static_assert(sobol_u32(0xdeadbeefu, 1) == sobol_u32_bitwise(0xdeadbeefu, 1));
}
