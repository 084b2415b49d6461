// The acceleration grid against brute force.
#include "pbls/base/error.h"
#include "pbls/core/grid.h"
#include "pbls/base/rng.h"

#include <doctest/doctest.h>

#include <algorithm>

using namespace pbls;

namespace {

template <int D>
PointCloud<D> random_cloud(size_t n, uint64_t seed, float cell, bool on_borders) {
  PointCloud<D> c;
  Rng rng(seed);
  for (size_t i = 0; i < n; ++i) {
    Vec<D> p;
    for (int k = 0; k < D; ++k) {
      p[k] = rng.uniform(-1.0f, 1.0f);
      // A third of the coordinates sit exactly on a cell border (relative
      // to a grid origin at the minimum, which is -1 after the corner
      // points below are added).
      if (on_borders && rng.uniform() < 0.33f) p[k] = -1.0f + cell * float(int(rng.uniform() * (2.0f / cell)));
    }
    c.push_back(p, 0.0f);
  }
  // Pin the bounding box so that cell borders are where the test puts them.
  c.push_back(Vec<D>::Constant(-1.0f), 0.0f);
  c.push_back(Vec<D>::Constant(1.0f), 0.0f);
  return c;
}

template <int D>
void check_radius_queries(size_t n, float cell, uint64_t seed, bool on_borders) {
  PointCloud<D> cloud = random_cloud<D>(n, seed, cell, on_borders);
  NeighborGrid<D> grid;
  grid.sort(cloud, cell);
  Rng rng(seed + 100);
  std::vector<uint32_t> got, want;
  for (int q = 0; q < 300; ++q) {
    Vec<D> x;
    for (int k = 0; k < D; ++k) x[k] = rng.uniform(-1.3f, 1.3f);
    // Queries centred on points too (a point at distance 0), and on borders.
    if (q % 3 == 0) x = cloud.position(size_t(rng.next_u32() % cloud.size()));
    if (q % 5 == 0) x[0] = -1.0f + cell * 3.0f;
    const float radii[] = {cell, 0.5f * cell, 1.7f * cell, 0.0f};
    for (float r : radii) {
      grid.radius_query(cloud, x, r, got);
      want.clear();
      for (size_t i = 0; i < cloud.size(); ++i)
        if (dist2_to(cloud, i, x) < r * r) want.push_back(uint32_t(i));
      REQUIRE(got == want);
    }
  }
}

}  // namespace

TEST_CASE("grid: radius query equals brute force (3D, random and on cell borders)") {
  check_radius_queries<3>(3000, 0.1f, 1, false);
  check_radius_queries<3>(3000, 0.1f, 2, true);
  check_radius_queries<3>(500, 0.37f, 3, true);
}

TEST_CASE("grid: radius query equals brute force (2D and 1D)") {
  check_radius_queries<2>(2000, 0.05f, 4, true);
  check_radius_queries<1>(500, 0.05f, 5, true);
}

TEST_CASE("grid: points are contiguous per cell and the permutation is stable") {
  PointCloud<3> cloud = random_cloud<3>(2000, 9, 0.2f, false);
  for (size_t i = 0; i < cloud.size(); ++i) cloud.value[i] = float(i);
  NeighborGrid<3> grid;
  const auto perm = grid.sort(cloud, 0.2f);
  REQUIRE(perm.size() == cloud.size());
  size_t total = 0;
  for (size_t l = 0; l < grid.num_cells(); ++l) {
    for (uint32_t i = grid.cell_begin(l); i < grid.cell_end(l); ++i) {
      CHECK(grid.linear(grid.cell_of(cloud.position(i))) == l);
      CHECK(cloud.value[i] == float(perm[i]));  // values travelled with their points
      if (i > grid.cell_begin(l)) CHECK(perm[i] > perm[i - 1]);  // stable within a cell
    }
    total += grid.cell_end(l) - grid.cell_begin(l);
  }
  CHECK(total == cloud.size());
}

TEST_CASE("grid: k nearest neighbours equal brute force") {
  PointCloud<3> cloud = random_cloud<3>(2000, 11, 0.1f, true);
  NeighborGrid<3> grid;
  grid.sort(cloud, 0.1f);
  Rng rng(12);
  std::vector<uint32_t> got;
  std::vector<float> d2;
  for (int q = 0; q < 100; ++q) {
    Vec3f x(rng.uniform(-1.5f, 1.5f), rng.uniform(-1.5f, 1.5f), rng.uniform(-1.5f, 1.5f));
    for (int k : {1, 7, 20, 64}) {
      grid.knn(cloud, x, k, got, d2);
      std::vector<std::pair<float, uint32_t>> all;
      for (size_t i = 0; i < cloud.size(); ++i) all.push_back({dist2_to(cloud, i, x), uint32_t(i)});
      std::sort(all.begin(), all.end());
      REQUIRE(got.size() == size_t(k));
      for (int m = 0; m < k; ++m) {
        CHECK(got[size_t(m)] == all[size_t(m)].second);
        CHECK(d2[size_t(m)] == all[size_t(m)].first);
      }
    }
  }
  // More neighbours asked than there are points: all of them.
  PointCloud<3> small = random_cloud<3>(5, 13, 0.1f, false);
  NeighborGrid<3> g2;
  g2.sort(small, 0.1f);
  g2.knn(small, Vec3f::Zero(), 50, got, d2);
  CHECK(got.size() == small.size());
}

TEST_CASE("grid: empty cloud, bad cell size, out-of-grid queries") {
  PointCloud<3> empty;
  NeighborGrid<3> grid;
  grid.sort(empty, 0.1f);
  std::vector<uint32_t> out{1, 2};
  grid.radius_query(empty, Vec3f::Zero(), 1.0f, out);
  CHECK(out.empty());
  std::vector<float> d2;
  grid.knn(empty, Vec3f::Zero(), 3, out, d2);
  CHECK(out.empty());

  PointCloud<3> one;
  one.push_back(Vec3f::Zero(), 0.0f);
  CHECK_THROWS_WITH_AS(grid.sort(one, 0.0f), doctest::Contains("cell size must be positive"), pbls::Error);
  CHECK_THROWS_AS(grid.sort(one, std::nanf("")), pbls::Error);
  grid.sort(one, 0.1f);
  grid.radius_query(one, Vec3f(100, 100, 100), 1.0f, out);
  CHECK(out.empty());
  grid.radius_query(one, Vec3f(std::nanf(""), 0, 0), 1.0f, out);
  CHECK(out.empty());
  grid.radius_query(one, Vec3f(0.05f, 0, 0), 0.1f, out);
  CHECK(out.size() == 1);

  // A cloud whose extent at this cell size needs too many cells.
  PointCloud<3> huge;
  huge.push_back(Vec3f::Zero(), 0.0f);
  huge.push_back(Vec3f(1e4f, 1e4f, 1e4f), 0.0f);
  CHECK_THROWS_WITH_AS(grid.sort(huge, 0.01f), doctest::Contains("larger kernel radius"), pbls::Error);
}
