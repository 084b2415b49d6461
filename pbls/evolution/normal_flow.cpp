#include "pbls/evolution/normal_flow.h"

#include "pbls/base/error.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <cmath>
#include <sstream>

namespace pbls {

namespace {

void check_time(const char* what, double v, bool allow_zero) {
  if (!std::isfinite(v) || v < 0.0 || (!allow_zero && v == 0.0)) {
    std::ostringstream os;
    os << what << " must be " << (allow_zero ? "non-negative" : "positive") << " and finite, got " << v;
    throw Error(os.str());
  }
}

// kappa |g| at point i from the Dolbow blend of gradients and Hessians
// (0 where the gradient vanishes), for every point.
template <int D>
std::vector<float> curvature_speeds(const LevelSet<D>& ls) {
  std::vector<float> out(ls.size());
  tbb::parallel_for(tbb::blocked_range<size_t>(0, ls.size(), 1024), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t i = r.begin(); i != r.end(); ++i) {
      const DolbowSample<D> s = ls.template dolbow<kGradient | kHessian>(ls.points().position(i));
      const float g2 = s.gradient.squaredNorm();
      out[i] = g2 > 1e-20f ? (g2 * s.hessian.trace() - s.gradient.dot(s.hessian * s.gradient)) / g2 : 0.0f;
    }
  });
  return out;
}

template <int D>
NormalFlowReport run(LevelSet<D>& ls, double duration, double dt_max, const NormalFlowParams& params,
                     auto&& step) {
  NormalFlowReport rep;
  if (duration == 0.0) return rep;
  const long long n = std::max(1LL, (long long)std::ceil(duration / dt_max - 1e-9));
  rep.dt = duration / double(n);
  for (long long k = 0; k < n; ++k) {
    step(rep.dt);
    ++rep.steps;
    if (params.remarch_interval > 0 && rep.steps % size_t(params.remarch_interval) == 0) {
      const RedistanceReport r = redistance(ls, params.projection);
      ++rep.remarches;
      rep.unconnected_total += r.march.unconnected;
      rep.isolated_max = std::max(rep.isolated_max, r.march.isolated);
    }
  }
  return rep;
}

}  // namespace

template <int D>
float min_point_radius(const LevelSet<D>& ls) {
  float r = ls.radius();
  if (ls.points().has_radius())
    for (float x : ls.points().radius) r = std::min(r, x);
  return r;
}

template <int D>
double stable_curvature_step(const LevelSet<D>& ls) {
  const double r = min_point_radius(ls);
  return kCurvatureCfl * r * r;
}

template <int D>
void curvature_step(LevelSet<D>& ls, double dt) {
  check_time("mean curvature flow: time step", dt, false);
  const std::vector<float> speed = curvature_speeds(ls);
  std::vector<float>& v = ls.mutable_values();
  for (size_t i = 0; i < v.size(); ++i) v[i] += float(dt) * speed[i];
  ls.refit();
}

template <int D>
RedistanceReport normal_step(LevelSet<D>& ls, double speed, double dt) {
  check_time("normal motion: time step", dt, false);
  if (!std::isfinite(speed)) throw Error("normal motion: speed must be finite");
  // Redistance, then the Hopf-Lax step of a distance (normal_flow.h).
  const RedistanceReport rep = redistance(ls);
  std::vector<float> v = ls.points().value;
  for (float& x : v) x -= float(speed * dt);
  ls.set_values(v);
  return rep;
}

template <int D>
NormalFlowReport mean_curvature_flow(LevelSet<D>& ls, double duration, const NormalFlowParams& params) {
  check_time("mean curvature flow: duration", duration, true);
  check_time("mean curvature flow: time step", params.dt, true);
  if (params.remarch_interval < 0) throw Error("mean curvature flow: remarch_interval must be >= 0");
  const double stable = stable_curvature_step(ls);
  if (params.dt > stable) {
    std::ostringstream os;
    os << "mean curvature flow: time step " << params.dt << " exceeds the stable bound " << stable << " = "
       << kCurvatureCfl << " r_min^2 (r_min = " << min_point_radius(ls) << ")";
    throw Error(os.str());
  }
  const double dt = params.dt > 0.0 ? params.dt : stable;
  return run(ls, duration, dt, params, [&](double h) { curvature_step(ls, h); });
}

template <int D>
NormalFlowReport normal_motion(LevelSet<D>& ls, double speed, double duration, const NormalFlowParams& params) {
  check_time("normal motion: duration", duration, true);
  check_time("normal motion: time step", params.dt, true);
  if (!std::isfinite(speed)) throw Error("normal motion: speed must be finite");
  if (speed == 0.0) return {};
  const double stable = kNormalCfl * double(min_point_radius(ls)) / std::abs(speed);
  if (params.dt > stable) {
    std::ostringstream os;
    os << "normal motion: time step " << params.dt << " exceeds the stable bound " << stable << " = " << kNormalCfl
       << " r_min / |c|";
    throw Error(os.str());
  }
  const double dt = params.dt > 0.0 ? params.dt : stable;
  NormalFlowParams every_step = params;
  every_step.remarch_interval = 0;  // each step redistances
  size_t unconnected = 0, isolated = 0;
  NormalFlowReport rep = run(ls, duration, dt, every_step, [&](double h) {
    const RedistanceReport r = normal_step(ls, speed, h);
    unconnected += r.march.unconnected;
    isolated = std::max(isolated, r.march.isolated);
  });
  rep.remarches = rep.steps;
  rep.unconnected_total = unconnected;
  rep.isolated_max = isolated;
  return rep;
}

template float min_point_radius(const LevelSet<2>&);
template float min_point_radius(const LevelSet<3>&);
template double stable_curvature_step(const LevelSet<2>&);
template double stable_curvature_step(const LevelSet<3>&);
template void curvature_step(LevelSet<2>&, double);
template void curvature_step(LevelSet<3>&, double);
template RedistanceReport normal_step(LevelSet<2>&, double, double);
template RedistanceReport normal_step(LevelSet<3>&, double, double);
template NormalFlowReport mean_curvature_flow(LevelSet<2>&, double, const NormalFlowParams&);
template NormalFlowReport mean_curvature_flow(LevelSet<3>&, double, const NormalFlowParams&);
template NormalFlowReport normal_motion(LevelSet<2>&, double, double, const NormalFlowParams&);
template NormalFlowReport normal_motion(LevelSet<3>&, double, double, const NormalFlowParams&);

}  // namespace pbls
