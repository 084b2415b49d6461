/// @file topology.h
/// @brief Connected components of a level set: how many separate bodies
/// (regions phi < 0) and enclosed cavities (regions phi >= 0 that do not
/// reach the outside), hence how many closed surfaces the zero set has.
///
/// The sign of phi is sampled at the nodes of a lattice of spacing `cell`
/// over the level set's bounds grown by the largest kernel radius and two
/// cells, so that the lattice's boundary lies outside every support. A node
/// takes the sign of the Dolbow interpolant (eq. 2.9) where some point's
/// support reaches it. Nodes no support reaches are decided as measure_volume
/// (volume.h) decides them: those connected through unsupported nodes to the
/// lattice boundary are outside (that region surrounds everything the points
/// describe); an enclosed one, such as the empty core of a narrow-band
/// sample, takes the sign of the nearest point's linear extrapolation
/// (value_or_extrapolate, csg.h).
///
/// Bodies are the components of the inside nodes under face adjacency (6
/// neighbours in 3D, 4 in 2D) and the outside regions those of the other
/// nodes under full adjacency (26, 8): the complementary pair of digital
/// topology, for which every boundary between an inside and an outside
/// component is one closed surface. The regions and the surfaces between
/// them form a tree (each surface separates the space in two), so
/// surfaces = bodies + outside regions - 1 = bodies + cavities.
///
/// Features thinner than the cell can be missed or split; a component is
/// reported with its node count so that callers can tell a speck (a few
/// nodes) from a body. The cell defaults to half the kernel radius, about
/// the spacing h, which resolves everything the MLS fits of kernel radius R
/// can represent.
#pragma once

#include "pbls/core/level_set.h"

#include <array>
#include <vector>

namespace pbls {

struct ComponentParams {
  float cell = 0.0f;  ///< lattice spacing; 0: half the level set's radius
};

struct ComponentCount {
  std::vector<size_t> bodies;    ///< node count of each body, largest first
  std::vector<size_t> cavities;  ///< node count of each enclosed outside region, largest first
  /// A node of each body and cavity (same order), x y z (z = 0 in 2D): where to look.
  std::vector<std::array<float, 3>> body_nodes, cavity_nodes;
  size_t nodes = 0;              ///< lattice nodes
  size_t unsupported = 0;        ///< nodes no support reaches
  float cell = 0.0f;
  size_t surfaces() const { return bodies.size() + cavities.size(); }
};

/// pbls::Error for an empty level set, a negative or non-finite cell, or a
/// lattice of more than 2^31 nodes.
template <int D>
ComponentCount count_components(const LevelSet<D>& ls, const ComponentParams& params = {});

extern template ComponentCount count_components(const LevelSet<2>&, const ComponentParams&);
extern template ComponentCount count_components(const LevelSet<3>&, const ComponentParams&);

}  // namespace pbls
