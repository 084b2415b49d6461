/// @file sequence.h
/// @brief Rendering a scene's "sequence" (scenes/README.md): frame ranges,
/// the simulation of one level set, a point cache per frame, skipping
/// finished frames and resuming an interrupted run from its caches.
///
/// Frame k (0-based) is at time t_k = start + k / fps. Frame 0 shows the
/// simulated level set as the scene builds it; between frames k - 1 and k
/// the simulation takes steps_per_frame equal steps of
/// (t_k - t_{k-1}) / steps_per_frame (pbls::Simulation, whose operations
/// sub-step further as their own stability bounds require). A CSG event at
/// time `at` is applied at the first step boundary t >= at (frame 0 if
/// at <= start); the continuous operations then restart from its result.
///
/// Outputs of frame k: <out>/<name>.<kkkk>.exr and .png, and for a
/// simulated sequence <out>/<name>.<kkkk>.ply, the frame's level set as a
/// binary PLY point cache (pbls/ply.h: x y z value, radius when the points
/// have their own; comments kernel_radius, pbls_frame, pbls_time and
/// pbls_sequence, a fingerprint of everything that decides the simulated
/// level sets). Every file is written atomically. A scene's `points` key
/// reads a cache as any other point file. A fluid's cache (/sequence/fluid,
/// write_fluid_cache) holds the particles first (x y z value vx vy vz
/// density), then the free surface's points (density 0), with comment
/// pbls_particles N; the fluid continues every frame from exactly those
/// floats, its density included (the weakly compressible solver carries it
/// as state, docs/fluids.md sec. 4), so a resumed run is bit-identical to
/// an uninterrupted one. A cache of an older solver (no density) has
/// another pbls_sequence fingerprint: it is not resumed from, the frames
/// are simulated again.
///
/// Skipping and resuming (unless `force`): a frame whose EXR and PNG both
/// exist is not rendered again. The simulation starts from the cache of the
/// latest frame c <= A (A the first frame to render) whose pbls_sequence
/// matches the scene, instead of from frame 0. What is restored is the level
/// set (points, values, per-point radii, default kernel radius) and the
/// time t_c. What is not: an advection's own state (its surface samples P
/// and volume points), which pbls::Simulation restarts from the level set
/// (P re-projected), as it does when one operation hands over to another.
/// Hence a resumed run is bit-identical to an uninterrupted one when no
/// advection is active across t_c (value flows and CSG carry no state
/// beyond the level set), and differs by the reconstruction error of one
/// re-projection otherwise (tests/render/test_sequence.cpp measures it).
///
/// Two stages (docs/tracing.md, "Sequences on a farm"): `simulate_only`
/// runs the simulation alone and writes the point cache of every frame up
/// to the range's last (resuming as above; frames whose cache exists are
/// not written again), rendering nothing. `from_caches` renders each frame
/// of a simulated sequence from its own cache and never simulates: a
/// missing cache, or one whose pbls_sequence fingerprint or frame differs,
/// is a pbls::Error naming the frame (checked for every frame before the
/// first render for a missing file). A frame rendered from its cache is
/// bit-identical to the same frame rendered straight after the simulation.
///
/// Claims (`claim`, pbls/base/claim.h): every frame is claimed in
/// <out>/.pbls-farm/claims/<name>.<frame>/ before it is rendered and
/// released once its EXR and PNG are committed (the generations stay as the
/// frame's history), so any number of processes on any number of hosts
/// may render the same range into one directory and each frame is rendered
/// once. A worker renders the frames it can claim, in order from its
/// `worker`-th share of the range, then waits (polling) for the frames
/// other workers hold until they are done or their claims go stale, which
/// it then takes over. Taking over a claim of a dead process on this host
/// removes that process's temporaries of the frame's outputs. Each render
/// leaves a record <out>/.pbls-farm/records/<name>.<frame>.<host>.<pid>.g<G>.json
/// (who, when, seconds); a frame whose render threw leaves
/// <out>/.pbls-farm/claims/<name>.<frame>.failed with the message (removed
/// when the frame is rendered).
#pragma once

#include "render/tracing/scene_file.h"

#include "pbls/core/level_set.h"

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace pbls {
template <int D>
class Simulation;
template <int D>
class FluidSolver;
template <int D>
struct FluidParticles;
}

namespace pbls::render {

/// Frames first..last, inclusive.
struct FrameRange {
  int first = 0, last = 0;
  int count() const { return last - first + 1; }
};

/// "A-B" or "N" for a sequence of `frames` frames; pbls::Error unless
/// 0 <= A <= B < frames.
FrameRange parse_frame_range(const std::string& text, int frames);

/// <dir>/<name>.<frame, 4 digits or more>.<ext>
std::filesystem::path frame_file(const std::filesystem::path& dir, const std::string& name, int frame,
                                 const std::string& ext);

struct PointCache {
  LevelSet<3> level_set;
  int frame = -1;      ///< -1 when the file does not say
  double time = 0.0;
  std::string key;     ///< the pbls_sequence fingerprint; empty when absent
  /// A fluid's cache (comment pbls_particles N): its first N points, in file
  /// order, are the particles (positions and velocities); -1 when absent.
  long long particles = -1;
  /// A fluid cache's particle densities (property `density`), in file
  /// order: density[j] is the density of file point j < particles. Empty
  /// when the file has no such property.
  std::vector<double> density;
  /// A fluid cache's sound speed (comment pbls_sound_speed, m/s in SI
  /// scenes): the solver continues with it; 0 when absent.
  double sound_speed = 0.0;
};

/// Writes the level set's points (atomically) with the comments above.
/// Times are written with 17 significant digits, the radius with 9: both
/// read back exactly.
void write_point_cache(const std::string& path, const LevelSet<3>& ls, int frame, double time,
                       const std::string& key);
/// A fluid's cache: `points` in the order given (the particles first, as
/// input_order_points() returns them), with comment pbls_particles and a
/// float property `density`: `density` (one value a particle, kg/m^3 in
/// SI scenes) on the particles, 0 on the surface's points (not particles).
void write_fluid_cache(const std::string& path, const PointCloud<3>& points, float kernel_radius, size_t particles,
                       const std::vector<double>& density, double sound_speed, int frame, double time,
                       const std::string& key);
/// pbls::Error naming the file when it cannot be read or lacks a
/// kernel_radius comment.
PointCache read_point_cache(const std::string& path);

/// A sequence's simulation, one frame at a time.
class SequenceSimulation {
 public:
  /// At frame 0, from the simulated shape's own source (the level-set fit
  /// runs here), with the CSG events at or before the start applied.
  explicit SequenceSimulation(std::shared_ptr<const Sequence> sequence);
  /// At cache.frame, from the cache (events up to its time count as done).
  SequenceSimulation(std::shared_ptr<const Sequence> sequence, PointCache cache);
  ~SequenceSimulation();
  SequenceSimulation(const SequenceSimulation&) = delete;
  SequenceSimulation& operator=(const SequenceSimulation&) = delete;

  int frame() const { return frame_; }
  /// The fluid's solver (null for a level-set simulation).
  const FluidSolver<3>* fluid() const { return fluid_.get(); }
  /// Steps to the next frame.
  void advance();
  /// The level set at the current frame.
  std::shared_ptr<const LevelSet<3>> level_set();
  /// Writes the current frame's point cache (write_point_cache, or
  /// write_fluid_cache for a fluid).
  void write_cache(const std::string& path, const std::string& key);
  /// The test seam SequenceOptions::fluid_state_hook (null: none).
  void set_fluid_state_hook(std::function<void(int, FluidParticles<3>&)> hook) {
    fluid_state_hook_ = std::move(hook);
  }

 private:
  /// A fluid: rounds the state to the floats a cache holds and restores the
  /// solver from them, so that a run resumed from a cache and the
  /// uninterrupted run continue from the same state bit for bit.
  void snap_fluid();
  /// Throws the fluid's run-time error located at /sequence/fluid of the
  /// scene file (file:line:col), or plain when the plan has no document.
  [[noreturn]] void fail_at_fluid(const std::string& message) const;
  void restart(LevelSet<3> ls, double t);
  /// Applies the pending events with at <= t (+ a rounding allowance).
  void apply_events(double t);

  std::shared_ptr<const Sequence> seq_;
  std::unique_ptr<Simulation<3>> sim_;
  std::unique_ptr<FluidSolver<3>> fluid_;  ///< set instead of sim_ for a /sequence/fluid
  std::shared_ptr<const LevelSet<3>> current_;  ///< cached level_set() of this frame
  int frame_ = 0;
  size_t next_event_ = 0;
  std::function<void(int, FluidParticles<3>&)> fluid_state_hook_;
};

struct SequenceOptions {
  std::filesystem::path out = "out";
  std::optional<std::string> frames;  ///< "A-B" or "N"; unset: every frame
  bool force = false;                 ///< render every frame; ignore caches (simulate from frame 0)
  SceneOverrides overrides;
  /// Per-frame render progress: (frame, fraction of its tiles). Thread-safe.
  std::function<void(int, double)> progress;
  /// One line per event worth telling (resume, skips); null: silent.
  std::function<void(const std::string&)> log;
  /// Write the point caches only (a simulated sequence; pbls::Error for
  /// another).
  bool simulate_only = false;
  /// Render a simulated sequence's frames from their caches only.
  bool from_caches = false;
  /// Claim frames before rendering them (see the file comment).
  bool claim = true;
  /// Seconds without a heartbeat after which another host's claim is stale.
  double claim_timeout = 120.0;
  /// This worker's index among `workers`: where in the range it starts.
  int worker = 0, workers = 1;
  /// TEST SEAM, for tests only (the program leaves it null): called for a
  /// fluid at the end of each simulated frame k with k and a copy of the
  /// solver's particles, which then go through the run's own check of the
  /// solver's state (finite positions and velocities), as the hook left
  /// them, before the solver's state itself. A test makes the run's error
  /// path fire by poisoning the copy (tests/render/test_fluid_scene.cpp): no
  /// scene input makes the solver go NaN (docs/fluids.md sec. 7).
  std::function<void(int frame, FluidParticles<3>& state)> fluid_state_hook;
};

/// <out>/.pbls-farm: claims, records, and `pbls farm`'s scripts and logs.
std::filesystem::path farm_dir(const std::filesystem::path& out);
/// The claim key of a frame: "<name>.<kkkk>".
std::string frame_key(const std::string& name, int frame);

struct FrameOutcome {
  int frame = 0;
  double time = 0.0;
  bool rendered = false;  ///< false: skipped, its images existed or another worker rendered it
  bool by_other = false;  ///< rendered by another worker while this one ran (claims)
  std::string exr, png, ply;
  double build_seconds = 0.0, render_seconds = 0.0;
  uint64_t rays = 0, nan_samples = 0;
};

struct SequenceReport {
  FrameRange range;
  /// Frame whose point cache the simulation restarted from; -1: none (it
  /// ran from frame 0, or there is no simulation, or nothing to render).
  int resumed_from = -1;
  int simulated_steps = 0;  ///< frames the simulation advanced
  /// A fluid's solver steps over those frames, its sound speed and the
  /// largest compression and expansion after any of them (FluidStats).
  size_t fluid_steps = 0;
  double fluid_sound_speed = 0.0;
  double fluid_max_compression = 0.0, fluid_max_expansion = 0.0;
  /// Building the starting level set, stepping and fitting (not the cache
  /// reads or writes, nor rendering).
  double simulation_seconds = 0.0;
  /// Builds of level sets that are not simulated which later frames of a
  /// simulated sequence took from the first one (LevelSetReuse).
  size_t level_sets_reused = 0;
  std::vector<FrameOutcome> frames;
};

/// Renders a sequence scene's frames (see the file comment). The scene and
/// the frame range are validated first: on an error nothing is written.
/// pbls::Error for a scene without a "sequence".
SequenceReport render_sequence(const std::string& scene_path, const SequenceOptions& options);

}  // namespace pbls::render
