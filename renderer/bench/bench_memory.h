/// @file bench_memory.h
/// @brief What the ray-tracing benchmarks (render, vs-openvdb) keep of a
/// level set and how they count its bytes, the same way in both.
#pragma once

#include "pbls/core/level_set.h"
#include "render/tracing/level_set_geometry.h"

#include <nlohmann/json.hpp>

#include <memory>

namespace pbls::app {

/// What the renderer keeps for a still frame's level set: scene files'
/// level sets drop what only refits read (LevelSet::release_refit_data,
/// scene_shapes.cpp), and so do the benchmarks'; `positions_16bit`
/// (--compact-positions) also stores the positions in 16 bits (off in the
/// renderer).
inline std::shared_ptr<const LevelSet<3>> render_level_set(LevelSet<3>&& built, bool positions_16bit) {
  auto ls = std::make_shared<LevelSet<3>>(std::move(built));
  ls->release_refit_data(positions_16bit);
  return ls;
}

/// Bytes per sample of each part the renderer keeps for one level set (the
/// parts of SceneStats::level_set_bytes), and what it does not count.
inline nlohmann::json memory_per_sample(const LevelSet<3>& ls, const render::LevelSetGeometry& geom,
                                        size_t bvh_bytes) {
  const LevelSet<3>::Memory m = ls.memory();
  const double n = double(ls.size());
  return {{"compact_positions", ls.compact_positions()},
          {"positions", double(m.positions) / n},
          {"values", double(m.values) / n},
          {"radii", double(m.radii) / n},
          {"velocities", double(m.velocities) / n},
          {"fits", double(m.fits) / n},
          {"fit_kinds", double(m.kinds) / n},
          {"input_permutation", double(m.permutation) / n},
          {"grid_cells", double(m.grid) / n},
          {"bricks_and_masks", double(geom.memory_bytes()) / n},
          {"embree_bvh", double(bvh_bytes) / n},
          {"total", double(m.total() + geom.memory_bytes() + bvh_bytes) / n},
          {"not_counted_brick_caches_all_threads_shared_by_all_level_sets",
           double(render::LevelSetGeometry::brick_cache_bytes()) / n}};
}

}  // namespace pbls::app
