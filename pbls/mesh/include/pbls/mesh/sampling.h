/// @file sampling.h
/// @brief Where the points of a mesh conversion go (thesis ch. 5, with the
/// spacing of mesh_sizing.h): on the surface, offset to each side of it, and
/// through a band around it or the whole volume. Values are not assigned here;
/// mesh_convert.h gives every point its true signed distance.
///
/// Surface samples (value 0):
///  - the mesh vertices, thinned on dense meshes: a vertex is skipped when an
///    earlier kept vertex lies within half its local spacing;
///  - points along every edge, spaced by the local spacing: the count is the
///    integral of 1 / h along the edge, rounded up, and the points divide that
///    integral evenly;
///  - inside each face, the centres of a quadtree of square cells in the
///    face's plane (axes along its longest edge), refined while the smallest
///    spacing over the cell (SizingField::min_over_box) calls for a finer
///    level, and kept when at least 0.35 cell sizes from every edge (the edge
///    samples cover the rim). This is thesis fig. 5.1's walk across the face with a
///    step that follows h.
/// Each surface sample gets two offset samples at +- offset * h along its
/// normal (face normal; edge and vertex pseudo-normals).
///
/// Band fill: an octree over a lattice of spacing H covering the mesh's box
/// grown by the band; a cell is split while the smallest spacing over it
/// calls for a finer level, and each
/// leaf gives one point jittered inside it by up to jitter * s / 2 per axis
/// from a random stream keyed by (seed, level, cell), so the cloud is the same
/// for every thread count. Blocks of 4^3 root cells that the distance at their
/// centre (1-Lipschitz) proves to lie outside the band are skipped; the rest
/// are candidates, kept or dropped by their exact distance later.
#pragma once

#include "pbls/mesh/bvh.h"
#include "pbls/mesh/sizing.h"

namespace pbls {

enum class SampleKind : uint8_t { Vertex, Edge, FaceInterior, Offset, Band };
constexpr int kSampleKinds = 5;
const char* to_string(SampleKind k);

struct MeshSamples {
  std::vector<Vec3f> pos;
  std::vector<float> spacing;  ///< local lattice spacing; the kernel radius is a multiple of it
  std::vector<SampleKind> kind;
  size_t size() const { return pos.size(); }
  void push_back(const Vec3f& p, float s, SampleKind k) {
    pos.push_back(p);
    spacing.push_back(s);
    kind.push_back(k);
  }
  void append(const MeshSamples& o);
  size_t count(SampleKind k) const;
};

struct MeshSamplingParams {
  double offset = 0.5;     ///< offset samples at +- offset * local spacing; 0: none
  bool thin_vertices = true;
  double band = 4.0;       ///< band half-width in units of the coarse spacing H
  bool volume = false;     ///< fill the whole box (mesh box grown by the band)
  double jitter = 0.5;     ///< in [0, 1]
  uint64_t seed = 1;
};

/// Vertex, edge and face samples and their offsets. Deterministic; parallel.
MeshSamples sample_surface(const TriangleMesh& mesh, const FaceAdjacency& adjacency, const SizingField& sizing,
                           const MeshSamplingParams& params);

/// Band (or volume) candidates. `bvh` is used only to skip blocks far from
/// the surface. Deterministic; parallel. Throws pbls::Error when the lattice
/// would exceed 2^40 cells.
MeshSamples band_candidates(const TriangleMesh& mesh, const TriangleBvh& bvh, const SizingField& sizing,
                            const MeshSamplingParams& params);

/// Lattice spacing of level l: coarse / 2^l.
inline double level_spacing(const SizingField& s, int l) { return s.coarse() / double(1 << l); }

}  // namespace pbls
