#include "pbls/evolution/advection.h"

#include "pbls/base/error.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <cmath>
#include <sstream>

namespace pbls {

SurfaceMode parse_surface_mode(const std::string& name) {
  if (name == "carry") return SurfaceMode::Carry;
  if (name == "regenerate") return SurfaceMode::Regenerate;
  throw Error("unknown surface mode '" + name + "'; valid: carry, regenerate");
}

const char* to_string(SurfaceMode m) { return m == SurfaceMode::Carry ? "carry" : "regenerate"; }

void AdvectionParams::validate() const {
  auto bad = [](const char* what, double v, const char* need) {
    std::ostringstream os;
    os << "advection: " << what << " must be " << need << ", got " << v;
    throw Error(os.str());
  };
  if (!(spacing > 0.0f) || !std::isfinite(spacing)) bad("spacing", spacing, "positive and finite");
  if (!(radius >= 0.0f) || !std::isfinite(radius)) bad("radius", radius, "non-negative and finite (0: 2 spacing)");
  if (!(band >= 0.0f) || !std::isfinite(band)) bad("band", band, "non-negative and finite (0: 3 radius)");
  if (!(surface_spacing >= 0.0f) || !std::isfinite(surface_spacing))
    bad("surface_spacing", surface_spacing, "non-negative and finite (0: spacing / 2)");
  if (rebuild_interval < 0) bad("rebuild_interval", rebuild_interval, "at least 0 (0: automatic)");
  if (surface_interval < 1) bad("surface_interval", surface_interval, "at least 1");
  const float R = radius > 0.0f ? radius : 2.0f * spacing;
  if (R < spacing) bad("radius", R, "at least the spacing (a fit needs neighbours)");
}

template <int D>
Advector<D>::Advector(const LevelSet<D>& initial, VelocityFieldPtr<D> field, const AdvectionParams& params, double t0)
    : field_(std::move(field)), params_(params), time_(t0) {
  if (!field_) throw Error("advection: no velocity field");
  if (!std::isfinite(t0)) throw Error("advection: start time must be finite");
  params_.validate();
  h_ = params_.spacing;
  R_ = params_.radius > 0.0f ? params_.radius : 2.0f * h_;
  b_ = params_.band > 0.0f ? params_.band : 3.0f * R_;
  s_ = params_.surface_spacing > 0.0f ? params_.surface_spacing : 0.5f * h_;
  if (initial.empty()) throw Error("advection: the initial level set is empty");
  cloud_ = initial.points();
  ProjectionReport pr;
  P_ = project_near_interface(initial, params_.projection, &pr, nullptr, 0);
  stats_.projection_failed += pr.failed;
  if (P_.empty()) throw Error("advection: the initial level set has no zero crossing to project onto");
  resample_surface_now();
  // The first resampling evens out the projected copies (they bunch where
  // the band is thick and leave holes at high curvature). Here the initial
  // field is still at hand, so the samples it inserted are projected onto
  // its zero set rather than left at their Hermite midpoints.
  tbb::parallel_for(tbb::blocked_range<size_t>(0, P_.size(), 256), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t i = r.begin(); i != r.end(); ++i) {
      if (P_.generation[i] == 0) continue;
      Vec<D> x = P_.position(i), n;
      if (project_to_zero_set(initial, x, &n, params_.projection)) P_.set(i, x, n);
    }
  });
  rebuild();
  stats_.rebuilds = 0;
}

template <int D>
void Advector<D>::step(double dt) {
  if (!(dt > 0.0) || !std::isfinite(dt)) {
    std::ostringstream os;
    os << "advection: time step must be positive and finite, got " << dt;
    throw Error(os.str());
  }
  const VelocityField<D>& u = *field_;
  const Integrator scheme = params_.integrator;
  const double t = time_;
  tbb::parallel_for(tbb::blocked_range<size_t>(0, cloud_.size(), 1024), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t i = r.begin(); i != r.end(); ++i) {
      const VecD<D> x = cloud_.position(i).template cast<double>();
      cloud_.set_position(i, advance_point(u, scheme, x, t, dt).template cast<float>());
    }
  });
  tbb::parallel_for(tbb::blocked_range<size_t>(0, P_.size(), 1024), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t i = r.begin(); i != r.end(); ++i) {
      VecD<D> x = P_.position(i).template cast<double>();
      VecD<D> n = P_.normal_of(i).template cast<double>();
      advance_point_normal(u, scheme, x, n, t, dt);
      P_.set(i, x.template cast<float>(), n.template cast<float>());
    }
  });
  time_ += dt;
  ++stats_.steps;
  ++since_rebuild_;
  if (params_.surface == SurfaceMode::Carry && ++since_surface_ >= size_t(params_.surface_interval))
    resample_surface_now();
  // Regenerate mode takes P from the rebuilt field, so 0 means every step.
  const int every = params_.rebuild_interval > 0 ? params_.rebuild_interval
                                                 : (params_.surface == SurfaceMode::Regenerate ? 1 : 0);
  if (every > 0 && since_rebuild_ >= size_t(every)) rebuild();
}

template <int D>
void Advector<D>::advance_to(double t, double max_dt) {
  if (!std::isfinite(t) || t < time_) {
    std::ostringstream os;
    os << "advection: cannot advance to t = " << t << " from t = " << time_;
    throw Error(os.str());
  }
  if (!(max_dt > 0.0) || !std::isfinite(max_dt)) {
    std::ostringstream os;
    os << "advection: time step must be positive and finite, got " << max_dt;
    throw Error(os.str());
  }
  const double span = t - time_;
  if (span <= 0.0) return;
  const long long n = std::max(1LL, (long long)std::ceil(span / max_dt - 1e-9));
  const double dt = span / double(n);
  for (long long k = 0; k < n; ++k) step(dt);
  time_ = t;
}

template <int D>
void Advector<D>::march() {
  NeighborGrid<D> grid;
  grid.sort(cloud_, R_);
  MarchResult<D> m = march_distances(cloud_, grid, R_, P_);
  cloud_.value = std::move(m.values);
  stats_.last_march = m.report;
  stats_.unconnected_total += m.report.unconnected;
  stats_.isolated_total += m.report.isolated;
}

template <int D>
void Advector<D>::resample_surface_now() {
  since_surface_ = 0;
  if (!params_.resample || params_.surface != SurfaceMode::Carry) return;
  SurfaceResampleParams sp;
  sp.spacing = s_;
  stats_.last_surface = resample_surface(P_, sp, uint32_t(stats_.steps + 1));
  stats_.surface_inserted += stats_.last_surface.inserted;
  stats_.surface_removed += stats_.last_surface.removed;
}

template <int D>
void Advector<D>::rebuild() {
  since_rebuild_ = 0;
  if (params_.resample) {
    BandResampleParams bp;
    bp.spacing = h_;
    bp.band = b_;
    bp.seed = params_.seed + stats_.rebuilds;
    stats_.last_band = resample_band(cloud_, P_, bp, R_);
    stats_.band_inserted += stats_.last_band.inserted;
    stats_.band_removed += stats_.last_band.removed_far + stats_.last_band.removed_clumped;
  }
  march();
  if (params_.surface == SurfaceMode::Regenerate) {
    const LevelSet<D> ls = fit();
    ProjectionReport pr;
    SurfaceSamples<D> P = project_near_interface(ls, params_.projection, &pr, nullptr, uint32_t(stats_.steps + 1));
    stats_.projection_failed += pr.failed;
    if (!P.empty()) P_ = std::move(P);
  }
  ++stats_.rebuilds;
}

template <int D>
LevelSet<D> Advector<D>::fit() const {
  LevelSetParams lp;
  lp.radius = R_;
  lp.fit = params_.fit;
  return LevelSet<D>(cloud_, lp);
}

template <int D>
LevelSet<D> Advector<D>::level_set() {
  if (!fresh()) rebuild();
  return fit();
}

template <int D>
LevelSet<D> level_set_from_surface(const SurfaceSamples<D>& P, float spacing, float radius, float band,
                                   const FitParams& fit, uint64_t seed) {
  if (P.empty()) throw Error("level set from surface: no surface samples");
  if (!(spacing > 0.0f) || !std::isfinite(spacing))
    throw Error("level set from surface: spacing must be positive and finite");
  const float R = radius > 0.0f ? radius : 2.0f * spacing;
  BandResampleParams bp;
  bp.spacing = spacing;
  bp.band = band > 0.0f ? band : 3.0f * R;
  bp.seed = seed;
  PointCloud<D> cloud;
  resample_band(cloud, P, bp, R);
  NeighborGrid<D> grid;
  grid.sort(cloud, R);
  cloud.value = march_distances(cloud, grid, R, P).values;
  LevelSetParams lp;
  lp.radius = R;
  lp.fit = fit;
  return LevelSet<D>(std::move(cloud), lp);
}

template LevelSet<2> level_set_from_surface(const SurfaceSamples<2>&, float, float, float, const FitParams&, uint64_t);
template LevelSet<3> level_set_from_surface(const SurfaceSamples<3>&, float, float, float, const FitParams&, uint64_t);
template class Advector<2>;
template class Advector<3>;

}  // namespace pbls
