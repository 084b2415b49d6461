// Sequences: the frame loop of render/sequence.h. The scene file is read
// once to validate it (nothing built), then built per frame: once for a
// sequence in which only the camera moves, at every frame's time with the
// frame's simulated level set otherwise. Each frame renders and writes
// through render_job (render/tracing/pipeline.h).
#include "render/tracing/sequence.h"
#include "render/tracing/pipeline.h"
#include "pbls/base/timing.h"

#include "scene_file_detail.h"

#include "pbls/evolution/csg.h"
#include "pbls/base/error.h"
#include "pbls/base/atomic_file.h"
#include "pbls/base/claim.h"
#include "pbls/base/interrupt.h"
#include "pbls/io/ply.h"
#include "pbls/evolution/simulation.h"
#include "pbls/evolution/fluid_surface.h"
#include "pbls/fluids/fluid_solver.h"
#include "pbls/base/format.h"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <sstream>
#include <thread>

namespace pbls::render {

namespace fs = std::filesystem;

FrameRange parse_frame_range(const std::string& text, int frames) {
  auto number = [&](const std::string& s, int* out) {
    if (s.empty() || s.size() > 9 || !std::all_of(s.begin(), s.end(), [](unsigned char c) { return std::isdigit(c); }))
      return false;
    *out = std::stoi(s);
    return true;
  };
  FrameRange r;
  const size_t dash = text.find('-');
  const bool ok = dash == std::string::npos
                      ? number(text, &r.first) && number(text, &r.last)
                      : number(text.substr(0, dash), &r.first) && number(text.substr(dash + 1), &r.last);
  if (!ok) throw Error("--frames must be N or A-B (frame numbers count from 0), got '" + text + "'");
  if (r.first > r.last) throw Error("--frames A-B needs A <= B, got '" + text + "'");
  if (r.last >= frames)
    throw Error("--frames " + text + " is outside the sequence: it has " + std::to_string(frames) +
                " frame" + (frames == 1 ? "" : "s") + ", 0-" + std::to_string(frames - 1));
  return r;
}

fs::path frame_file(const fs::path& dir, const std::string& name, int frame, const std::string& ext) {
  char digits[16];
  std::snprintf(digits, sizeof digits, "%04d", frame);
  return dir / (name + "." + digits + "." + ext);
}

void write_point_cache(const std::string& path, const LevelSet<3>& ls, int frame, double time,
                       const std::string& key) {
  PlyInfo info;
  char b[40];
  std::snprintf(b, sizeof b, "%.9g", double(ls.radius()));  // 9 digits round-trip a float
  info.comments["kernel_radius"] = b;
  info.comments["pbls_frame"] = std::to_string(frame);
  std::snprintf(b, sizeof b, "%.17g", time);  // 17 digits round-trip a double
  info.comments["pbls_time"] = b;
  if (!key.empty()) info.comments["pbls_sequence"] = key;
  write_ply<3>(path, ls.points(), info);
}

void write_fluid_cache(const std::string& path, const PointCloud<3>& points, float kernel_radius, size_t particles,
                       const std::vector<double>& density, double sound_speed, int frame, double time,
                       const std::string& key) {
  if (density.size() != particles || particles > points.size())
    throw Error(path + ": " + std::to_string(density.size()) + " densities for " + std::to_string(particles) +
                " particles of " + std::to_string(points.size()) + " points");
  PlyInfo info;
  std::vector<float>& d = info.extra["density"];
  d.assign(points.size(), 0.0f);
  for (size_t i = 0; i < particles; ++i) d[i] = float(density[i]);
  char b[40];
  std::snprintf(b, sizeof b, "%.9g", double(kernel_radius));
  info.comments["kernel_radius"] = b;
  info.comments["pbls_frame"] = std::to_string(frame);
  std::snprintf(b, sizeof b, "%.17g", time);
  info.comments["pbls_time"] = b;
  info.comments["pbls_particles"] = std::to_string(particles);
  std::snprintf(b, sizeof b, "%.17g", sound_speed);
  info.comments["pbls_sound_speed"] = b;
  if (!key.empty()) info.comments["pbls_sequence"] = key;
  write_ply<3>(path, points, info);
}

PointCache read_point_cache(const std::string& path) {
  PlyInfo info;
  PointCloud<3> cloud = read_ply<3>(path, &info);
  auto comment = [&](const char* k) -> const std::string* {
    const auto it = info.comments.find(k);
    return it == info.comments.end() ? nullptr : &it->second;
  };
  const std::string* radius = comment("kernel_radius");
  if (!radius) throw Error(path + ": not a point cache: no 'comment kernel_radius'");
  PointCache c;
  LevelSetParams lp;
  try {
    lp.radius = std::stof(*radius);
    if (const std::string* f = comment("pbls_frame")) c.frame = std::stoi(*f);
    if (const std::string* t = comment("pbls_time")) c.time = std::stod(*t);
    if (const std::string* n = comment("pbls_particles")) c.particles = std::stoll(*n);
    if (const std::string* a = comment("pbls_sound_speed")) c.sound_speed = std::stod(*a);
  } catch (const std::exception&) {
    throw Error(path + ": a point cache comment is not a number");
  }
  if (const std::string* k = comment("pbls_sequence")) c.key = *k;
  if (c.particles > (long long)cloud.size() || c.particles == 0 || c.particles < -1)
    throw Error(path + ": pbls_particles " + std::to_string(c.particles) + " is not in 1.." +
                std::to_string(cloud.size()) + " (the file's vertex count)");
  if (c.particles > 0 && !cloud.has_velocity())
    throw Error(path + ": a fluid's point cache needs vx, vy, vz");
  if (const auto it = info.extra.find("density"); c.particles > 0 && it != info.extra.end()) {
    c.density.resize(size_t(c.particles));
    for (size_t j = 0; j < c.density.size(); ++j) {
      c.density[j] = double(it->second[j]);
      if (!(c.density[j] > 0.0) || !std::isfinite(c.density[j]))
        throw Error(path + ": the density of particle " + std::to_string(j) + " (vertex " + std::to_string(j) +
                    ") is " + format_number(c.density[j]) + ", not positive and finite");
    }
  }
  c.level_set = LevelSet<3>(std::move(cloud), lp);
  return c;
}

// ---------------------------------------------------------------------------
// The simulation

namespace {

std::vector<Vec3d> fluid_positions(const FluidSolver<3>& f) { return f.particles().position; }
std::vector<Vec3d> fluid_velocities(const FluidSolver<3>& f) {
  std::vector<Vec3d> v(f.particles().size());
  for (size_t i = 0; i < v.size(); ++i) v[i] = f.particles().velocity_of(i);
  return v;
}

}  // namespace

SequenceSimulation::SequenceSimulation(std::shared_ptr<const Sequence> sequence) : seq_(std::move(sequence)) {
  if (!seq_ || !seq_->simulation) throw Error("sequence: no simulation");
  if (const auto& fluid = seq_->simulation->fluid) {
    fluid_ = std::make_unique<FluidSolver<3>>(fluid->params, fluid->initial());
    if (seq_->start != 0.0) fluid_->restore(seq_->start, fluid_positions(*fluid_), fluid_velocities(*fluid_));
    snap_fluid();
    return;
  }
  restart(seq_->simulation->initial(), seq_->start);
  apply_events(seq_->start);
}

SequenceSimulation::SequenceSimulation(std::shared_ptr<const Sequence> sequence, PointCache cache)
    : seq_(std::move(sequence)) {
  if (!seq_ || !seq_->simulation) throw Error("sequence: no simulation");
  if (cache.frame < 0 || cache.frame >= seq_->frames) throw Error("sequence: the point cache's frame is not in the sequence");
  frame_ = cache.frame;
  const double t = seq_->time_of(frame_);
  if (const auto& fluid = seq_->simulation->fluid) {
    if (cache.particles <= 0) throw Error("sequence: the point cache holds no fluid particles (no pbls_particles)");
    // The particles are the points whose input index (file order) is below
    // the count; restored in file order.
    const LevelSet<3>& ls = cache.level_set;
    const size_t n = size_t(cache.particles);
    // The density is state (sequence.h); a cache without it cannot be
    // continued (an older solver's has another fingerprint and never gets
    // here).
    if (cache.density.size() != n)
      throw Error("sequence: the point cache of frame " + std::to_string(frame_) +
                  " has no 'density' property for its fluid particles; simulate again (--force)");
    std::vector<Vec3d> x(n), v(n);
    for (size_t i = 0; i < ls.size(); ++i) {
      const uint32_t j = ls.input_index()[i];
      if (j >= n) continue;
      x[j] = ls.points().position(i).cast<double>();
      v[j] = ls.points().velocity_of(i).cast<double>();
    }
    // The solver validates its parameters and the first particles; the
    // cached state then replaces them.
    // The sound speed the run chose from its initial fluid (fixed for a
    // run, so the resumed steps are the same).
    FluidParams<3> params = fluid->params;
    if (!(params.sound_speed > 0.0)) {
      if (!(cache.sound_speed > 0.0) || !std::isfinite(cache.sound_speed))
        throw Error("sequence: the point cache of frame " + std::to_string(frame_) +
                    " has no positive pbls_sound_speed comment; simulate again (--force)");
      params.sound_speed = cache.sound_speed;
    }
    fluid_ = std::make_unique<FluidSolver<3>>(params, std::vector<Vec3d>{});
    fluid_->restore(t, x, v, cache.density);
    current_ = std::make_shared<const LevelSet<3>>(std::move(cache.level_set));
    return;
  }
  const auto& events = seq_->simulation->events;
  // Events up to the cache's time were applied before it was written.
  const double slack = 1e-6 / (seq_->fps * seq_->steps_per_frame);
  while (next_event_ < events.size() && events[next_event_].at <= t + slack) ++next_event_;
  restart(std::move(cache.level_set), t);
}

SequenceSimulation::~SequenceSimulation() = default;

void SequenceSimulation::restart(LevelSet<3> ls, double t) {
  sim_ = std::make_unique<Simulation<3>>(std::move(ls), seq_->simulation->operations, t);
  current_.reset();
}

void SequenceSimulation::apply_events(double t) {
  const auto& events = seq_->simulation->events;
  // Step boundaries are sums of doubles; an event at a boundary's nominal
  // time must not slip to the next one by rounding.
  const double slack = 1e-6 / (seq_->fps * seq_->steps_per_frame);
  while (next_event_ < events.size() && events[next_event_].at <= t + slack) {
    const auto& e = events[next_event_++];
    const LevelSet<3>& current = sim_->level_set();
    const LevelSet<3> operand = e.operand();
    // Trimmed to the band a sampled shape has by default (3 R): without it
    // each event keeps every operand's whole band, and the cloud, the
    // tracing and every later step only grow (csg.h).
    CsgParams params;
    params.keep_band = 3.0f * std::max(current.radius(), operand.radius());
    LevelSet<3> result = csg(current, operand, e.op, params);
    restart(std::move(result), t);
  }
}

void SequenceSimulation::fail_at_fluid(const std::string& message) const {
  const auto& doc = seq_->simulation->doc;
  if (doc) doc->fail("/sequence/fluid", message, /*at_key=*/true);
  throw Error(message);
}

void SequenceSimulation::advance() {
  if (frame_ + 1 >= seq_->frames) throw Error("sequence: no frame after the last");
  const double t0 = seq_->time_of(frame_), t1 = seq_->time_of(frame_ + 1);
  const int n = seq_->steps_per_frame;
  if (fluid_) {
    for (int j = 1; j <= n; ++j) {
      check_interrupt();
      const double next = j == n ? t1 : t0 + (t1 - t0) * double(j) / double(n);
      try {
        fluid_->advance_to(next);
        if (j == n && fluid_state_hook_) {
          // TEST SEAM (SequenceOptions::fluid_state_hook): the copy as the
          // test left it, checked by the same validate as the real state.
          FluidParticles<3> state = fluid_->particles();
          fluid_state_hook_(frame_ + 1, state);
          validate(state, "fluid");
        }
        validate(fluid_->particles(), "fluid");
      } catch (const Error& e) {
        // Nothing of frame k + 1 is written: its cache comes after this, and
        // the frame loop renders frame k + 1 only after its cache. Located
        // at the fluid's key (file:line:col: /sequence/fluid: ...).
        fail_at_fluid("frame " + std::to_string(frame_ + 1) + " (t = " + format_number(next) + " s): " + e.what());
      }
    }
    if (fluid_->particles().size() == 0)
      fail_at_fluid("frame " + std::to_string(frame_ + 1) + ": every fluid particle has left the domain");
    ++frame_;
    // The new frame's surface: snap_fluid reads the particles back from it.
    current_.reset();
    try {
      snap_fluid();
    } catch (const Error& e) {
      if (std::string(e.what()).find("/sequence/fluid") != std::string::npos) throw;  // level_set() located it
      fail_at_fluid("frame " + std::to_string(frame_) + ": " + e.what());
    }
    return;
  }
  double t = t0;
  for (int j = 1; j <= n; ++j) {
    // Boundaries from the frame times, so that frame k ends at t_k exactly.
    const double next = j == n ? t1 : t0 + (t1 - t0) * double(j) / double(n);
    // SIGINT between steps: the frames and caches already written stay,
    // and the next run resumes from the last cache (interrupt.h).
    check_interrupt();
    sim_->step(next - t);
    t = next;
    apply_events(t);
  }
  ++frame_;
  current_.reset();
}

std::shared_ptr<const LevelSet<3>> SequenceSimulation::level_set() {
  if (!current_) {
    if (fluid_) {
      const FluidParticles<3>& P = fluid_->particles();
      std::vector<Vec3d> v(P.size());
      for (size_t i = 0; i < P.size(); ++i) v[i] = P.velocity_of(i);
      try {
        current_ = std::make_shared<const LevelSet<3>>(
            build_fluid_surface(P.position, v, seq_->simulation->fluid->surface).level_set);
      } catch (const Error& e) {
        fail_at_fluid("frame " + std::to_string(frame_) + ": " + e.what());
      }
    } else {
      current_ = std::make_shared<const LevelSet<3>>(sim_->level_set());
    }
  }
  return current_;
}

void SequenceSimulation::write_cache(const std::string& path, const std::string& key) {
  const std::shared_ptr<const LevelSet<3>> ls = level_set();
  const double t = seq_->time_of(frame_);
  if (fluid_)
    write_fluid_cache(path, input_order_points(*ls), ls->radius(), fluid_->particles().size(),
                      fluid_->particles().density, fluid_->sound_speed(), frame_, t, key);
  else
    write_point_cache(path, *ls, frame_, t, key);
}

void SequenceSimulation::snap_fluid() {
  // What write_fluid_cache stores: the particles' positions, velocities
  // and densities as floats, taken from the cache's own cloud and the same
  // float rounding, so that the state a resume reads and the state the run
  // continues from are the same numbers.
  const std::shared_ptr<const LevelSet<3>> ls = level_set();
  const PointCloud<3> cloud = input_order_points(*ls);
  const size_t n = fluid_->particles().size();
  std::vector<Vec3d> x(n), v(n);
  std::vector<double> rho(n);
  for (size_t i = 0; i < n; ++i) {
    x[i] = cloud.position(i).cast<double>();
    v[i] = cloud.velocity_of(i).cast<double>();
    rho[i] = double(float(fluid_->particles().density[i]));
  }
  fluid_->restore(seq_->time_of(frame_), x, v, rho);
}

// ---------------------------------------------------------------------------
// The frame loop

namespace {

void render_frame(const RenderJob& job, const std::optional<CameraParams>& camera, int frame, double time,
                  const SequenceOptions& options, FrameOutcome& out) {
  RenderOptions ro;
  ro.exr = out.exr;
  ro.png = out.png;
  ro.camera = camera;
  ro.frame = FrameStamp{frame, time};
  if (options.progress) ro.progress = [&](double f) { options.progress(frame, f); };
  const RenderOutputs r = render_job(job, ro);
  out.rendered = true;
  out.render_seconds = r.stats.seconds;
  out.rays = r.stats.trace.rays;
  out.nan_samples = r.stats.nan_samples;
}

}  // namespace

fs::path farm_dir(const fs::path& out) { return out / ".pbls-farm"; }

std::string frame_key(const std::string& name, int frame) {
  const std::string f = frame_file("", name, frame, "x").string();
  return f.substr(0, f.size() - 2);
}

namespace {

// The render record of a claimed frame (sequence.h).
void write_record(const fs::path& out, const std::string& name, const FrameOutcome& o, const Claim& claim,
                  const ClaimHolder& me) {
  const fs::path dir = farm_dir(out) / "records";
  std::error_code ec;
  fs::create_directories(dir, ec);
  const std::string file = frame_key(name, o.frame) + "." + me.host + "." + std::to_string(me.pid) + ".g" +
                           std::to_string(claim.generation()) + ".json";
  std::ostringstream j;
  char b[160];
  std::snprintf(b, sizeof b, "\"build_seconds\": %.6f, \"render_seconds\": %.6f, \"finished\": %lld",
                o.build_seconds, o.render_seconds, (long long)std::time(nullptr));
  auto quoted = [](const std::string& t) {
    std::string q = "\"";
    for (const char c : t) {
      if (c == '"' || c == '\\') q += '\\';
      if (c >= 0 && c < 0x20) continue;
      q += c;
    }
    return q + "\"";
  };
  const ClaimState& r = claim.replaced();
  j << "{\"frame\": " << o.frame << ", \"host\": " << quoted(me.host) << ", \"pid\": " << me.pid
    << ", \"job\": " << quoted(me.job) << ", \"generation\": " << claim.generation() << ", \"started\": " << me.start
    << ", " << b << ", \"took_over\": "
    << (r.claimed ? "{\"from\": " + quoted(r.holder.text()) + ", \"why\": " + quoted(r.why_stale) + "}" : "null")
    << "}\n";
  write_atomically((dir / file).string(), [&](const std::string& tmp) {
    std::ofstream f(tmp);
    f << j.str();
    if (!f) throw Error("cannot write " + tmp);
  });
}

// Removes the temporaries (atomic_file.h: ".<file>.pbls-tmp.<host>.<pid>.<n>") of
// a frame's outputs left by process `pid`, which held the frame's claim on
// this host and is gone: no live process writes under those names.
void remove_dead_temporaries(const fs::path& out, const std::string& key, long pid) {
  const std::string prefix = "." + key + ".", mark = temporary_mark(pid);
  std::error_code ec;
  std::vector<fs::path> dead;
  for (fs::directory_iterator it(out, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string f = it->path().filename().string();
    if (f.rfind(prefix, 0) == 0 && f.find(mark) != std::string::npos) dead.push_back(it->path());
  }
  for (const fs::path& p : dead) fs::remove(p, ec);
}

}  // namespace

SequenceReport render_sequence(const std::string& scene_path, const SequenceOptions& options) {
  const std::shared_ptr<const Sequence> seq = [&] {
    LoadOptions lo;
    lo.build = false;
    RenderJob probe = load_scene(scene_path, options.overrides, lo);
    if (!probe.sequence)
      throw Error(scene_path + ": the scene has no 'sequence' key: it is a still, rendered without --frames");
    // Before the first point cache is written, not at the first frame's render.
    check_outputs(probe);
    return probe.sequence;
  }();
  const std::string name = fs::path(scene_path).stem().string();
  SequenceReport report;
  report.range = options.frames ? parse_frame_range(*options.frames, seq->frames) : FrameRange{0, seq->frames - 1};
  if (options.simulate_only && !seq->simulation)
    throw Error(scene_path + ": --simulate-only is for simulated sequences; this one has no 'sequence/simulation'");
  if (options.simulate_only && options.from_caches)
    throw Error("--simulate-only and --from-caches exclude each other");
  auto log = [&](const std::string& s) {
    if (options.log) options.log(s);
  };

  auto log_frame = [&](const FrameOutcome& o) {
    char b[64];
    std::snprintf(b, sizeof b, " (build %.2f s, render %.2f s)", o.build_seconds, o.render_seconds);
    std::ostringstream os;
    os << "frame " << o.frame << " (t = " << o.time << " s): wrote " << o.exr << " and " << o.png
       << (o.ply.empty() ? "" : ", cache " + o.ply) << b;
    log(os.str());
  };

  std::vector<int> todo;
  for (int k = report.range.first; k <= report.range.last; ++k) {
    FrameOutcome o;
    o.frame = k;
    o.time = seq->time_of(k);
    o.exr = frame_file(options.out, name, k, "exr").string();
    o.png = frame_file(options.out, name, k, "png").string();
    if (seq->simulation) o.ply = frame_file(options.out, name, k, "ply").string();
    std::error_code ec;
    const bool done = options.simulate_only ? fs::exists(o.ply, ec)
                                            : fs::exists(o.exr, ec) && fs::exists(o.png, ec);
    if (options.force || !done) todo.push_back(k);
    report.frames.push_back(o);
  }
  auto outcome = [&](int k) -> FrameOutcome& { return report.frames[size_t(k - report.range.first)]; };
  const int skipped = report.range.count() - int(todo.size());
  if (skipped > 0)
    log("skipping " + std::to_string(skipped) + " frame" + (skipped == 1 ? "" : "s") +
        (options.simulate_only ? " whose point cache exists" : " whose EXR and PNG exist") +
        " (--force renders them again)");
  // A run that finds every frame done writes nothing into the folder, yet
  // must still clear the temporaries killed runs left (write_atomically
  // clears them at a process's first write into a folder).
  if (std::error_code e; fs::is_directory(options.out, e)) remove_stale_temporaries(options.out);
  if (todo.empty()) return report;
  if (options.from_caches && seq->simulation)
    for (const int k : todo)
      if (!fs::exists(outcome(k).ply))
        throw Error("frame " + std::to_string(k) + ": no point cache " + outcome(k).ply +
                    " (--from-caches renders from the caches that --simulate-only writes)");

  std::error_code ec;
  fs::create_directories(options.out, ec);
  if (ec) throw Error("cannot create the output directory " + options.out.string() + ": " + ec.message());

  const ClaimDirectory claims(farm_dir(options.out) / "claims", options.claim_timeout);
  const ClaimHolder me = this_process();
  auto frame_done = [&](int k) {
    std::error_code e;
    return fs::exists(outcome(k).exr, e) && fs::exists(outcome(k).png, e);
  };
  // Renders frame k under its claim (when claiming): false when another
  // worker holds it or rendered it. `render` does the work.
  auto claimed_render = [&](int k, const std::function<void(FrameOutcome&)>& render) {
    FrameOutcome& o = outcome(k);
    if (!options.claim) {
      render(o);
      log_frame(o);
      return true;
    }
    ClaimState held;
    std::unique_ptr<Claim> claim = claims.try_claim(frame_key(name, k), &held);
    if (!claim) return false;
    const ClaimState& was = claim->replaced();
    if (was.claimed) {
      log("frame " + std::to_string(k) + ": taking over the claim of " + was.holder.text() + ": " + was.why_stale);
      if (was.holder.host == me.host && was.why_stale.find("is gone") != std::string::npos)
        remove_dead_temporaries(options.out, frame_key(name, k), was.holder.pid);
    }
    // Done by another worker since this one looked (and released).
    if (!options.force && frame_done(k)) {
      claim->release();
      o.by_other = true;
      return true;
    }
    const fs::path failed = claims.dir() / (frame_key(name, k) + ".failed");
    try {
      render(o);
    } catch (const std::exception& e) {
      write_atomically(failed.string(), [&](const std::string& tmp) {
        std::ofstream f(tmp);
        f << me.text() << ": " << e.what() << "\n";
      });
      throw;  // the claim's destructor frees the frame for the next worker
    }
    fs::remove(failed, ec);
    write_record(options.out, name, o, *claim, me);
    claim->release();
    log_frame(o);
    return true;
  };

  const std::string* key = seq->simulation ? &seq->simulation->key : nullptr;
  // Frames left to the second pass: claimed by other workers (or all of
  // them, rendered from caches / with a camera-only sequence).
  std::vector<int> rest;
  const auto reuse = std::make_shared<LevelSetReuse>();

  if (seq->simulation && !options.from_caches) {
    std::unique_ptr<SequenceSimulation> sim;
    if (!options.force) {
      for (int c = todo.front(); c >= 0 && !sim; --c) {
        const fs::path ply = frame_file(options.out, name, c, "ply");
        if (!fs::exists(ply, ec)) continue;
        try {
          PointCache cache = read_point_cache(ply.string());
          if (cache.key != *key) {
            // Older caches are from the same edited scene, most likely: not
            // worth reading them all.
            log("not resuming from " + ply.string() + ": it was made by another version of the simulation");
            break;
          }
          if (cache.frame != c) {
            log("not resuming from " + ply.string() + ": it holds frame " + std::to_string(cache.frame));
            continue;
          }
          sim = std::make_unique<SequenceSimulation>(seq, std::move(cache));
          report.resumed_from = c;
          log("resuming the simulation from " + ply.string());
        } catch (const Error& e) {
          log(std::string("not resuming from ") + e.what());
        }
      }
    }
    auto sim_t0 = Clock::now();
    if (!sim) sim = std::make_unique<SequenceSimulation>(seq);
    sim->set_fluid_state_hook(options.fluid_state_hook);
    // Level sets that are not simulated are built at the first frame rendered
    // and kept for the others.
    report.simulation_seconds += seconds_since(sim_t0);
    const int last = todo.back();
    size_t next = 0;  // todo[next]: the next frame to render (the start is at or before todo[0])
    for (;;) {
      check_interrupt();
      const int k = sim->frame();
      const double t = seq->time_of(k);
      sim_t0 = Clock::now();
      const std::shared_ptr<const LevelSet<3>> ls = sim->level_set();
      report.simulation_seconds += seconds_since(sim_t0);
      if (k != report.resumed_from) sim->write_cache(frame_file(options.out, name, k, "ply").string(), *key);
      if (next < todo.size() && todo[next] == k) {
        ++next;
        if (options.simulate_only) {
          log("frame " + std::to_string(k) + " (t = " + std::to_string(t) + " s): wrote the cache " + outcome(k).ply);
        } else {
          const bool mine = claimed_render(k, [&](FrameOutcome& o) {
            LoadOptions lo;
            lo.time = t;
            lo.simulated = ls;
            lo.reuse = reuse;
            const auto t0 = Clock::now();
            const RenderJob job = load_scene(scene_path, options.overrides, lo);
            o.build_seconds = seconds_since(t0);
            render_frame(job, std::nullopt, k, t, options, o);
          });
          if (!mine) rest.push_back(k);
        }
      }
      if (k >= last) break;
      sim_t0 = Clock::now();
      sim->advance();
      report.simulation_seconds += seconds_since(sim_t0);
      ++report.simulated_steps;
      if (const FluidSolver<3>* f = sim->fluid()) {
        report.fluid_steps = f->stats().steps;
        report.fluid_sound_speed = f->sound_speed();
        report.fluid_max_compression = f->stats().max_compression;
        report.fluid_max_expansion = f->stats().max_expansion;
      }
    }
  } else {
    // This worker's share first, then the others' (claims spread the work).
    const size_t n = todo.size();
    const size_t start = options.workers > 1 ? n * size_t(options.worker) / size_t(options.workers) : 0;
    for (size_t i = 0; i < n; ++i) rest.push_back(todo[(start + i) % n]);
  }

  // Camera-only sequences build the geometry once, at the first frame this
  // worker renders; a simulated one builds each frame from its cache.
  std::optional<RenderJob> still_job;
  double still_build = 0.0;
  auto render_rest = [&](int k) {
    return claimed_render(k, [&](FrameOutcome& o) {
      if (!seq->simulation) {
        if (!still_job) {
          LoadOptions lo;
          lo.time = o.time;
          const auto t0 = Clock::now();
          still_job.emplace(load_scene(scene_path, options.overrides, lo));
          still_build = seconds_since(t0);
          o.build_seconds = still_build;
        }
        render_frame(*still_job, seq->camera_at(o.time), k, o.time, options, o);
        return;
      }
      PointCache cache = read_point_cache(o.ply);
      if (cache.key != *key)
        throw Error("frame " + std::to_string(k) + ": the point cache " + o.ply +
                    " was made by another version of the simulation (its pbls_sequence fingerprint differs); "
                    "run --simulate-only again");
      if (cache.frame != k)
        throw Error("frame " + std::to_string(k) + ": the point cache " + o.ply + " holds frame " +
                    std::to_string(cache.frame));
      LoadOptions lo;
      lo.time = o.time;
      lo.simulated = std::make_shared<const LevelSet<3>>(std::move(cache.level_set));
      lo.reuse = reuse;
      const auto t0 = Clock::now();
      const RenderJob job = load_scene(scene_path, options.overrides, lo);
      o.build_seconds = seconds_since(t0);
      render_frame(job, std::nullopt, k, o.time, options, o);
    });
  };
  // Poll period for frames other workers hold: a fraction of the timeout,
  // at most a second (the cost is one directory listing per frame).
  const auto poll = std::chrono::duration<double>(std::min(1.0, options.claim_timeout / 8.0));
  bool told = false;
  while (!rest.empty()) {
    std::vector<int> held;
    for (const int k : rest) {
      if (options.claim && !options.force && frame_done(k)) {
        outcome(k).by_other = true;
        continue;
      }
      if (!render_rest(k)) held.push_back(k);
    }
    rest.swap(held);
    if (rest.empty()) break;
    if (!told) {
      const ClaimState s = claims.state(frame_key(name, rest.front()));
      log("waiting for " + std::to_string(rest.size()) + " frame" + (rest.size() == 1 ? "" : "s") +
          " claimed by other workers (frame " + std::to_string(rest.front()) + ": " + s.holder.text() + ")");
      told = true;
    }
    std::this_thread::sleep_for(poll);
  }
  report.level_sets_reused = reuse->reused;
  return report;
}

}  // namespace pbls::render
