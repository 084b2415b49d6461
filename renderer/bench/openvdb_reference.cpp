#include "openvdb_reference.h"
#include "pbls/base/timing.h"

#include <openvdb/openvdb.h>
#include <openvdb/tools/Interpolation.h>
#include <openvdb/tools/LevelSetAdvect.h>
#include <openvdb/tools/LevelSetMeasure.h>
#include <openvdb/tools/LevelSetSphere.h>
#include <openvdb/tools/MeshToVolume.h>
#include <openvdb/tools/RayIntersector.h>
#include <openvdb/tools/SignedFloodFill.h>
#include <openvdb/tools/VolumeToMesh.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <mutex>
#include <stdexcept>

namespace pbls::app {

namespace {

double since(Clock::time_point t0) { return seconds_since(t0); }

void init() {
  static std::once_flag once;
  std::call_once(once, [] { openvdb::initialize(); });
}

}  // namespace

struct VdbLevelSet::Impl {
  openvdb::FloatGrid::Ptr grid;
};

VdbLevelSet VdbLevelSet::from_sdf(const std::function<double(double, double, double)>& sdf,
                                  const std::array<double, 3>& lo, const std::array<double, 3>& hi, double h,
                                  int half_width) {
  init();
  const auto t0 = Clock::now();
  const double band = half_width * h;
  auto grid = openvdb::FloatGrid::create(float(band));
  grid->setTransform(openvdb::math::Transform::createLinearTransform(h));
  grid->setGridClass(openvdb::GRID_LEVEL_SET);
  int ilo[3], ihi[3];
  for (int k = 0; k < 3; ++k) {
    ilo[k] = int(std::floor((lo[size_t(k)] - band) / h)) - 1;
    ihi[k] = int(std::ceil((hi[size_t(k)] + band) / h)) + 1;
  }
  // A block of 8^3 voxel centres lies within sqrt(3) * 3.5 h of its centre;
  // the distance there bounds every voxel's (1-Lipschitz), so a block whose
  // centre is farther than band + that reach from the zero set has no voxel
  // in the band.
  const double block_reach = std::sqrt(3.0) * 3.5 * h;
  auto acc = grid->getAccessor();
  for (int bz = ilo[2]; bz <= ihi[2]; bz += 8)
    for (int by = ilo[1]; by <= ihi[1]; by += 8)
      for (int bx = ilo[0]; bx <= ihi[0]; bx += 8) {
        if (std::abs(sdf((bx + 3.5) * h, (by + 3.5) * h, (bz + 3.5) * h)) > band + block_reach) continue;
        for (int z = bz; z < bz + 8; ++z)
          for (int y = by; y < by + 8; ++y)
            for (int x = bx; x < bx + 8; ++x) {
              const double d = sdf(x * h, y * h, z * h);
              if (std::abs(d) < band) acc.setValue(openvdb::Coord(x, y, z), float(d));
            }
      }
  openvdb::tools::signedFloodFill(grid->tree());
  VdbLevelSet out;
  out.impl_ = std::make_shared<const Impl>(Impl{grid});
  out.build_seconds_ = since(t0);
  return out;
}

VdbLevelSet VdbLevelSet::from_mesh(const BenchMesh& mesh, double h, int half_width, int threads) {
  init();
  const auto t0 = Clock::now();
  const auto xform = openvdb::math::Transform::createLinearTransform(h);
  std::vector<openvdb::Vec3s> points;
  points.reserve(mesh.vertices.size());
  // World-space positions: meshToLevelSet applies xform itself.
  for (const auto& v : mesh.vertices) points.emplace_back(v[0], v[1], v[2]);
  std::vector<openvdb::Vec3I> tris;
  tris.reserve(mesh.triangles.size());
  for (const auto& t : mesh.triangles) tris.emplace_back(t[0], t[1], t[2]);
  openvdb::FloatGrid::Ptr grid;
  tbb::task_arena arena(threads);
  arena.execute([&] {
    grid = openvdb::tools::meshToLevelSet<openvdb::FloatGrid>(*xform, points, tris, float(half_width));
  });
  VdbLevelSet out;
  out.impl_ = std::make_shared<const Impl>(Impl{grid});
  out.build_seconds_ = since(t0);
  return out;
}

size_t VdbLevelSet::active_voxels() const { return size_t(impl_->grid->activeVoxelCount()); }
size_t VdbLevelSet::bytes() const { return size_t(impl_->grid->memUsage()); }

namespace {

template <int Iterations>
double trace_with(const openvdb::FloatGrid& grid, const std::vector<BenchRay>& rays, int threads, BenchHits& out) {
  using Search = openvdb::tools::LinearSearchImpl<openvdb::FloatGrid, Iterations>;
  using Intersector = openvdb::tools::LevelSetRayIntersector<openvdb::FloatGrid, Search>;
  out.t.assign(rays.size(), std::numeric_limits<float>::infinity());
  out.point.assign(rays.size(), {0.0f, 0.0f, 0.0f});
  out.normal.assign(rays.size(), {0.0f, 0.0f, 0.0f});
  const Intersector proto(grid);
  tbb::enumerable_thread_specific<Intersector> isects(proto);
  tbb::task_arena arena(threads);
  const auto t0 = Clock::now();
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<size_t>(0, rays.size(), 1024), [&](const tbb::blocked_range<size_t>& r) {
      Intersector& isect = isects.local();
      for (size_t i = r.begin(); i != r.end(); ++i) {
        const BenchRay& br = rays[i];
        // OpenVDB's world-to-index ray map requires a unit direction (an
        // assertion in debug builds); a float direction is only unit to
        // about 1e-7, so normalise it in double. Distances stay in world
        // units either way.
        openvdb::Vec3d dir(br.d[0], br.d[1], br.d[2]);
        dir.normalize();
        const openvdb::math::Ray<double> ray(openvdb::Vec3d(br.o[0], br.o[1], br.o[2]), dir);
        openvdb::Vec3d p, n;
        double t = 0.0;
        if (isect.intersectsWS(ray, p, n, t)) {
          out.t[i] = float(t);
          out.point[i] = {float(p.x()), float(p.y()), float(p.z())};
          n.normalize();
          out.normal[i] = {float(n.x()), float(n.y()), float(n.z())};
        }
      }
    });
  });
  return since(t0);
}

}  // namespace

double VdbLevelSet::trace(const std::vector<BenchRay>& rays, int threads, BenchHits& out,
                          int secant_iterations) const {
  const openvdb::FloatGrid& g = *impl_->grid;
  switch (secant_iterations) {
    case 0: return trace_with<0>(g, rays, threads, out);
    case 1: return trace_with<1>(g, rays, threads, out);
    case 2: return trace_with<2>(g, rays, threads, out);
    case 3: return trace_with<3>(g, rays, threads, out);
    case 4: return trace_with<4>(g, rays, threads, out);
    default: throw std::invalid_argument("VdbLevelSet::trace: secant_iterations must be in [0, 4]");
  }
}

VdbEnrightResult openvdb_enright(double h, int threads) {
  init();
  VdbEnrightResult res;
  res.voxel_size = h;
  tbb::task_arena arena(threads);
  arena.execute([&] {
    const openvdb::Vec3f c(0.35f, 0.35f, 0.35f);
    const float radius = 0.15f;
    auto grid = openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(radius, c, float(h));
    res.active_voxels_t0 = size_t(grid->activeVoxelCount());
    res.bytes_t0 = size_t(grid->memUsage());
    res.volume_t0 = openvdb::tools::levelSetVolume(*grid);
    openvdb::tools::EnrightField<float> field;
    openvdb::tools::LevelSetAdvection<openvdb::FloatGrid, openvdb::tools::EnrightField<float>> adv(*grid, field);
    adv.setSpatialScheme(openvdb::math::HJWENO5_BIAS);
    adv.setTemporalScheme(openvdb::math::TVD_RK3);
    adv.setTrackerSpatialScheme(openvdb::math::HJWENO5_BIAS);
    adv.setTrackerTemporalScheme(openvdb::math::TVD_RK1);
    const auto t0 = Clock::now();
    // Frames of 0.05; advect() takes CFL-limited sub-steps inside each.
    double t = 0.0;
    for (int f = 0; f < 60; ++f) {
      res.steps += int(adv.advect(t, t + 0.05));
      t += 0.05;
      if (f == 29) res.volume_loss_t1_5 = 1.0 - openvdb::tools::levelSetVolume(*grid) / res.volume_t0;
    }
    res.seconds = since(t0);
    res.volume_loss_t3 = 1.0 - openvdb::tools::levelSetVolume(*grid) / res.volume_t0;
    // Shape error, both ways (a Hausdorff distance): the final zero set's
    // mesh vertices against the initial sphere, and points of the initial
    // sphere against the final zero set (|phi| there; where the band does
    // not reach, the band's half-width, a lower bound).
    std::vector<openvdb::Vec3s> pts;
    std::vector<openvdb::Vec4I> quads;
    openvdb::tools::volumeToMesh(*grid, pts, quads, 0.0);
    for (const auto& p : pts)
      res.shape_error_t3 = std::max(res.shape_error_t3, std::abs(double((p - c).length()) - double(radius)));
    openvdb::tools::GridSampler<openvdb::FloatGrid, openvdb::tools::BoxSampler> sampler(*grid);
    const int n = 20000;
    for (int i = 0; i < n; ++i) {
      // Fibonacci sphere: evenly spread directions.
      const double z = 1.0 - 2.0 * (i + 0.5) / n, rho = std::sqrt(1.0 - z * z);
      const double phi = i * 2.399963229728653;  // golden angle
      const openvdb::Vec3d p = openvdb::Vec3d(c) + radius * openvdb::Vec3d(rho * std::cos(phi), rho * std::sin(phi), z);
      res.shape_error_t3 = std::max(res.shape_error_t3, std::abs(double(sampler.wsSample(p))));
    }
  });
  return res;
}

}  // namespace pbls::app
