/// @file level_set_geometry.h
/// @brief Ray intersection of a point-based level set (thesis ch. 6): bricks
/// of the acceleration grid that the zero set can reach, and sphere tracing
/// of the Dolbow interpolant inside one brick.
///
/// The geometry is a set of bricks, cubes of `brick_cells`^3 cells of the
/// level set's grid. A ray is marched only inside the bricks it crosses
/// (Embree's BVH over the bricks skips the empty space in between), in steps
/// of step_fraction * |phi| + min_step (thesis ch. 6: 75% of the interpolated
/// distance plus a minimum step). A sign change between consecutive samples
/// brackets the surface; regula falsi with the Illinois modification (a
/// secant iteration that keeps the bracket) refines it until the bracket is
/// shorter than `tolerance` or |phi| < tolerance / 8. The normal is the
/// normalised Dolbow gradient (thesis eq. 2.11) there.
///
/// Which bricks exist (the occupancy criterion). phi(x) is a weighted mean of
/// the quadratics S_j(x - x_j) of the points whose support reaches x, so it
/// lies between their smallest and largest value there. For each point j
/// that can reach a region we enclose S_j over the part of the region inside
/// j's support: interval arithmetic over the region for the linear term
/// (over whole bricks, for the quadratic term too), intersected with |g| rho
/// and |H|_F rho^2 / 2 (rho the largest offset from x_j that the region and
/// the support allow), plus a rounding margin. If every enclosure is positive, phi > 0 wherever it is
/// defined in the region; if every one is negative, phi < 0; either way the
/// zero set cannot enter it. A brick is kept when its enclosures admit a
/// zero. The criterion is conservative (it never drops a brick holding a
/// zero of the interpolant as evaluated) and tight: it keeps the bricks
/// within about |H| r^2 / 2 of the surface, one layer of bricks around it.
/// Bricks span the grid dilated by one cell, because a point's support
/// reaches up to one cell beyond the cell holding it.
///
/// Inside a brick the same test is made for each of kSubcellsPerCell^3
/// sub-cells per grid cell (a bit mask per brick); the marcher walks the
/// sub-cells the ray crosses and samples phi only in runs of sub-cells
/// that admit a zero, evaluating at each run's end. Most of a brick is
/// crossed without a single evaluation.
///
/// Evaluation is value only while marching and refining; the gradient once,
/// at the hit. Before a run is marched, the groups of 8 points whose support
/// reaches it are selected from the brick's block (a compact copy of the
/// points reaching the brick, kept in a per-thread cache; docs/tracing.md
/// sec. 2), and the samples inside the run sum over those; samples on a
/// brick's faces, which the neighbouring brick sees too, use the core's
/// LevelSet::dolbow or, for camera rays (block_faces), the block summed
/// point by point in index order (SegmentDolbow::face_value), either of
/// which gives both sides the same bits; the normal at a hit is the
/// gradient over the run's selected points when the run gathered from the
/// block, else the core's gradient (or the block's, normal_in_brick).
/// Queries other than camera rays (a path tracer's bounces and shadow
/// rays, which seldom reuse a cached block) take their
/// first block_after samples inside a brick from the core's
/// LevelSet::dolbow and use the block only for more
/// (LevelSetGeometryParams::block_after).
///
/// Motion (docs/tracing.md sec. 4). When the points carry velocities v_j
/// (PointCloud::velocity, e.g. from a PLY point cache's vx, vy, vz), the
/// level set at tau seconds from the frame's time is
///   phi(x, tau) = phi(x - tau u(x - tau c), 0),
///   u(y) = sum_j w_j(y) v_j / sum_j w_j(y),
/// the surface advected for tau by the Dolbow-weighted point velocity u
/// (the weights w_j of eq. 2.9), c the centre of the points' velocity range
/// (per axis, (min_j v_j,a + max_j v_j,a) / 2). The departure point x0 of
/// the surface point that reaches x solves x0 = x - tau u(x0); x - tau c is
/// the first guess and one fixed-point step from it gives x0 up to
/// tau^2 |Du| |u - c|. u is a Shepard mean, which reproduces constants but
/// not linear fields (an offset delta of the weighted mean position that
/// shrinks with the spacing), adding tau |Du| delta. So the motion is exact
/// for a rigid translation (all v_j equal, u = c) and first order in tau
/// otherwise (a test measures both). Reading u at x - tau c rather than at
/// x keeps it defined where the bulk of the points has gone: u is defined
/// only within a kernel radius of some point, so what must stay within the
/// points' band is the motion relative to c, |u - c| |tau|, not the motion
/// itself (a fluid's CFL condition keeps it below a spacing per frame).
/// At tau = 0 it is the Dolbow interpolant itself, marched by
/// intersect_brick. Since u is a convex combination of the v_j, the zero
/// set at tau lies in the zero set at 0 moved by tau [min_j v_j,a,
/// max_j v_j,a] along each axis a, so each brick moved so (brick_box_at)
/// holds it; intersect_brick_at marches there without the sub-cell masks
/// (which hold for tau = 0 only).
#pragma once

#include "pbls/core/level_set.h"
#include "render/shading/math.h"

#include <cstdint>
#include <memory>
#include <vector>

namespace pbls::render {

struct SegmentDolbowBlock;

struct LevelSetGeometryParams {
  int brick_cells = 1;         ///< brick edge, in cells of the level set's grid, 1 to 4
  float min_step = 0.0f;       ///< world units; 0 means 0.05 times the kernel radius
  float tolerance = 0.0f;      ///< world units; 0 means 1e-4 times the kernel radius
  float step_fraction = 0.75f; ///< of |phi| per step, in (0, 1]
  int max_steps = 4096;        ///< per brick, a guard against pathological fields
  /// Gather from a packed copy of the points and coefficients, one cache
  /// line per point (segment_dolbow.h): the same hits bit for bit, 64 more
  /// bytes per point. Off by default: on the loaded 2-core machine it saved
  /// a median 5.5% of the level set's tracing CPU time (docs/tracing.md
  /// sec. 8), not worth doubling the level set's memory. Read only by the
  /// grid-row gather (brick_cache = false).
  bool packed_gather = false;
  /// Gather from a per-thread cache of compact per-brick copies of the
  /// points whose support reaches the brick (SegmentDolbow::Block): the same
  /// hits bit for bit as the level set's grid, no memory per level set
  /// (kBrickCacheSlots blocks per thread, a few kilobytes each). Off: the
  /// grid-row gather (for measuring the difference).
  bool brick_cache = true;
  /// With the brick cache, which queries take their samples on brick faces
  /// from the brick's block (SegmentDolbow::face_value, the same bits from
  /// both bricks) instead of the core's LevelSet::dolbow, whose grid scan
  /// reads about twice the block's points. Faces of one ray all come from
  /// one of the two, so a crossing on a seam is seen alike from both sides.
  /// `coherent` (the default): camera rays, which find their blocks in the
  /// cache; the others (a path tracer's bounces and shadow rays) keep the
  /// core, since a block for every brick they cross cost about 20% of a
  /// path-traced frame (docs/tracing.md sec. 8). `always` and `never` are
  /// for measuring.
  enum class BlockFaces : uint8_t { never, coherent, always };
  BlockFaces block_faces = BlockFaces::coherent;
  /// With the brick cache, for incoherent queries (intersect_brick's
  /// `incoherent`: every ray but camera rays): the first `block_after`
  /// samples a ray takes inside one brick (off its faces) use the core's
  /// LevelSet::dolbow; only a ray that needs more builds (or finds) the
  /// brick's block. A block build gathers the brick's points from the
  /// level set's thirteen columns, cache misses that cost about 30 single
  /// evaluations on a path-traced frame (docs/tracing.md sec. 8), which a
  /// ray that only crosses the brick, as most secondary rays do, never
  /// earns back; coherent camera rays find their neighbours' blocks in the
  /// cache and always use them. Where the level set's sums have a block's
  /// bits (SegmentDolbow::canonical), an incoherent query also uses the
  /// block whenever this thread's cache holds it, brick faces included,
  /// and counts only the samples it takes from the level set; elsewhere
  /// the choice depends only on the ray and the brick. Either way renders
  /// stay the same for any thread count. -1: the
  /// default, kDefaultBlockAfter, or the environment variable
  /// PBLS_BLOCK_AFTER when set (a switch for measuring in one binary); 0:
  /// every sample from the block (the marcher before the switch).
  int block_after = -1;
};

/// Work done by intersection queries; accumulate per thread and sum.
struct MarchCounters {
  uint64_t bricks = 0;       ///< brick callbacks that marched (ray met the brick before tfar)
  uint64_t evaluations = 0;  ///< value evaluations (marching and refinement)
  uint64_t refinements = 0;  ///< of those, evaluations by the secant refinement
  uint64_t gathers = 0;      ///< runs of sub-cells whose points were gathered
  uint64_t gathered = 0;     ///< points gathered (with the brick cache: 8 per selected group), summed over the runs
  uint64_t hits = 0;
  uint64_t block_builds = 0; ///< brick blocks built (misses of the per-thread brick cache)
  uint64_t core_samples = 0; ///< of the evaluations, those inside a brick taken by the core (block_after)
  MarchCounters& operator+=(const MarchCounters& o) {
    core_samples += o.core_samples;
    block_builds += o.block_builds;
    bricks += o.bricks;
    evaluations += o.evaluations;
    refinements += o.refinements;
    gathers += o.gathers;
    gathered += o.gathered;
    hits += o.hits;
    return *this;
  }
};

/// The last sample of a ray's march, which the next brick along the ray
/// can start from: a run that ends on a brick face is evaluated exactly
/// there, and the neighbour's run starts at that same point (brick faces
/// are shared bit for bit). Keep one per ray query.
struct MarchCache {
  const void* owner = nullptr;  ///< the geometry that wrote it
  Vec3f o = Vec3f::Zero(), d = Vec3f::Zero();
  float t = 0.0f, value = 0.0f;
};

class LevelSetGeometry {
 public:
  /// Sub-cells per grid-cell edge used to skip sign-definite space inside a
  /// brick (see the file comment).
  static constexpr int kSubcellsPerCell = 4;
  /// Blocks in each thread's brick cache (direct mapped by brick index).
  /// 64: at brick_cells = 1 a block holds about 160 points, 10 kB, so the
  /// cache is about 0.6 MB a thread, the size of a core's L2.
  static constexpr int kBrickCacheSlots = 256;
  /// LevelSetGeometryParams::block_after's default (measured in
  /// docs/tracing.md sec. 8: 16 is as fast as never building a block for
  /// incoherent rays on a frame, and bounds the cost of a grazing ray
  /// that samples one brick many times).
  static constexpr int kDefaultBlockAfter = 16;

  /// Builds the bricks (in parallel). Throws pbls::Error for an empty level
  /// set or parameters out of range.
  LevelSetGeometry(std::shared_ptr<const LevelSet<3>> level_set, const LevelSetGeometryParams& params = {});

  const LevelSet<3>& level_set() const { return *ls_; }
  const std::shared_ptr<const LevelSet<3>>& level_set_ptr() const { return ls_; }
  const LevelSetGeometryParams& params() const { return params_; }
  float min_step() const { return min_step_; }
  float tolerance() const { return tolerance_; }
  size_t num_bricks() const { return bricks_.size(); }
  /// Fraction of the bricks' sub-cells that may hold a zero (and are marched).
  double marched_fraction() const;
  double build_seconds() const { return build_seconds_; }
  /// Bricks and masks (and the packed table when on): what this geometry
  /// adds to its level set's memory_bytes(). Embree's BVH over the bricks
  /// is counted by Scene (SceneStats::level_set_bvh_bytes).
  size_t memory_bytes() const;
  /// Heap bytes held by the per-thread brick caches of all threads so far
  /// (shared by every level set; at most kBrickCacheSlots blocks a thread).
  static size_t brick_cache_bytes();

  /// The brick as the intersection callbacks clip to it. Neighbouring bricks
  /// share faces bit for bit.
  Box<3> brick_box(uint32_t brick) const;
  /// The box Embree's BVH gets: brick_box padded by a small relative margin
  /// so that rays touching a face still reach the callback.
  Box<3> brick_bounds(uint32_t brick) const;
  /// Union of all brick boxes.
  Box<3> bounds() const { return bounds_; }
  /// True when x lies in a brick and in a sub-cell that the marcher samples
  /// (one that may hold a zero). For tests of the occupancy criterion.
  bool marched_at(const Vec3f& x) const;

  /// phi(x), the Dolbow value (+infinity where no support reaches x).
  float value(const Vec3f& x) const;

  /// True when the points carry velocities, not all zero (file comment).
  bool has_velocity() const { return has_velocity_; }
  /// Per axis, the smallest and largest v_j,a over the points (zero
  /// without velocities).
  const Vec3f& min_velocity() const { return vmin_; }
  const Vec3f& max_velocity() const { return vmax_; }
  /// u(x), the Dolbow-weighted point velocity; false (u untouched) where no
  /// support reaches x.
  bool velocity_at(const Vec3f& x, Vec3f* u) const;
  /// phi(x, tau) (file comment); +infinity where undefined. tau = 0, or no
  /// velocities: value(x).
  float value_at_time(const Vec3f& x, float tau) const;
  /// The normalised gradient of phi at the departure point x - tau u: the
  /// gradient of phi(., tau) without the factor (I - tau Du)^T, which the
  /// normal needs only to first order in tau (the same omission as eq.
  /// 2.11's weight derivatives).
  Vec3f normal_at_time(const Vec3f& x, float tau, const Vec3f& fallback) const;
  /// brick_box moved by tau [min_velocity, max_velocity] (interval
  /// arithmetic), which holds the brick's part of the zero set of
  /// phi(., tau); brick_bounds_at is brick_bounds moved the same way.
  /// Linear in tau's sign-definite halves, and the lower corner concave and
  /// the upper convex in tau, so the boxes at two instants interpolated
  /// linearly hold every instant between them (Embree's time steps).
  Box<3> brick_box_at(uint32_t brick, float tau) const;
  Box<3> brick_bounds_at(uint32_t brick, float tau) const;
  /// Unit outward normal: the normalised Dolbow gradient at x; if it
  /// vanishes, `fallback`.
  Vec3f normal(const Vec3f& x, const Vec3f& fallback) const;

  /// normal(x, fallback) for x in brick_box(brick); with brick_cache and
  /// block faces for this query (block_faces, `incoherent` as in
  /// intersect_brick), the gradient summed over the brick's block in this
  /// thread's brick cache (the same points with weight at x, so the same
  /// normal up to float summation order).
  /// The brick's block when this thread's cache holds it, else null.
  const SegmentDolbowBlock* cached_block(uint32_t brick) const;
  Vec3f normal_in_brick(uint32_t brick, const Vec3f& x, const Vec3f& fallback,
                        MarchCounters* counters = nullptr, bool incoherent = false) const;
  /// Whether a query takes brick faces and normals from the block.
  bool block_faces_for(bool incoherent) const {
    return params_.brick_cache && (params_.block_faces == LevelSetGeometryParams::BlockFaces::always ||
                                   (params_.block_faces == LevelSetGeometryParams::BlockFaces::coherent && !incoherent));
  }

  /// First zero crossing of phi along o + t d with tnear < t < tfar inside
  /// the brick. d need not be unit length (instances scale it); t is in its
  /// units. Rays starting inside (phi < 0 at their start) find the way out:
  /// any sign change between valid samples counts. Samples where phi is
  /// undefined never bracket a crossing.
  /// `incoherent`: the query is not a camera ray (Scene's queries say
  /// which), so the brick's block is used only after block_after samples
  /// (LevelSetGeometryParams::block_after); otherwise from the first.
  /// `normal`, when given, receives the unit normal at a hit whose run
  /// gathered from the brick's block: the gradient (thesis eq. 2.11) summed
  /// over the run's gathered points, which hold every point with weight at
  /// the hit (the same points as normal(), in another order; -d normalised
  /// where it vanishes); `*has_normal` says whether it was set, and the
  /// caller computes normal_in_brick otherwise.
  bool intersect_brick(uint32_t brick, const Vec3f& o, const Vec3f& d, float tnear, float tfar, float* t_hit,
                       MarchCounters* counters = nullptr, MarchCache* cache = nullptr,
                       bool incoherent = false, Vec3f* normal = nullptr, bool* has_normal = nullptr) const;
  /// The same for phi(., tau) inside brick_box_at(brick, tau): sphere
  /// tracing and regula falsi on value_at_time, every sample through the
  /// level set's own evaluation. tau = 0 is intersect_brick.
  bool intersect_brick_at(uint32_t brick, float tau, const Vec3f& o, const Vec3f& d, float tnear, float tfar,
                          float* t_hit, MarchCounters* counters = nullptr) const;

  /// First crossing over all bricks without Embree, visiting each brick the
  /// ray's slab test accepts, at instant tau, as the query `incoherent`
  /// (intersect_brick) would. For tests; O(number of bricks).
  bool intersect_brute_force(const Vec3f& o, const Vec3f& d, float tnear, float tfar, float* t_hit,
                             float tau = 0.0f, bool incoherent = false) const;

 private:
  struct Brick {
    int32_t c[3];  // grid cell of the brick's lowest corner; may be -1
  };
  void build_bricks();
  struct Scratch;
  struct PointBounds;
  /// The brick's block (segment_dolbow.h) from this thread's cache, built
  /// on a miss.
  const SegmentDolbowBlock& brick_block(uint32_t brick, MarchCounters& cnt) const;
  bool classify_brick(const int32_t c[3], const PointBounds* bounds, uint64_t* mask, Scratch& scratch) const;
  /// Regula falsi on phi(t) over [ta, tb] (phi: t -> value), see the .cpp.
  template <class Phi>
  float refine(Phi&& phi, float dn, float ta, float fa, float tb, float fb, MarchCounters& counters) const;

  std::shared_ptr<const LevelSet<3>> ls_;
  LevelSetGeometryParams params_;
  float min_step_ = 0.0f, tolerance_ = 0.0f;
  float cell_ = 0.0f;
  Vec3f origin_ = Vec3f::Zero();
  std::vector<Brick> bricks_;
  // Per brick, one bit per sub-cell (x fastest): set where the enclosure of
  // phi over the sub-cell admits a zero. words_ 64-bit words per brick.
  std::vector<uint64_t> masks_;
  int sub_per_edge_ = 0, words_ = 0;
  float sub_ = 0.0f;  // sub-cell edge
  bool per_point_radius_ = false;
  // The points and coefficients the marcher gathers, one cache line per
  // point (segment_dolbow.h), built once with the bricks.
  struct Packed;
  std::shared_ptr<const Packed> packed_;
  // Unique per geometry, never reused: the key of the per-thread brick
  // cache (an address could be reused by a later geometry).
  uint64_t id_ = 0;
  Box<3> bounds_;
  double build_seconds_ = 0.0;
  bool has_velocity_ = false;
  Vec3f vmin_ = Vec3f::Zero(), vmax_ = Vec3f::Zero(), vcentre_ = Vec3f::Zero();
  Box<3> moved(Box<3> box, float tau) const;

};

}  // namespace pbls::render
