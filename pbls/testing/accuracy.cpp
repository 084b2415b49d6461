#include "pbls/testing/accuracy.h"

#include "pbls/base/error.h"
#include "pbls/base/rng.h"

#include <cmath>

namespace pbls {

template <int D>
AccuracyReport measure_accuracy(const LevelSet<D>& ls, const Shape<D>& shape, size_t probes, float near,
                                uint64_t seed) {
  Box<D> b = shape.bounds();
  b.lo.array() -= near;
  b.hi.array() += near;
  Rng rng(seed, 0x5eed);
  AccuracyReport rep;
  double sv = 0, sg = 0, sk = 0;
  size_t attempts = 0;
  while (rep.probes < probes) {
    if (++attempts > 1000 * probes + 100000) throw Error("measure_accuracy: could not place probes near the surface");
    VecD<D> x;
    for (int k = 0; k < D; ++k) x[k] = double(b.lo[k]) + double(b.hi[k] - b.lo[k]) * rng.uniform_double();
    const double s = shape.sdf(x);
    if (!(std::abs(s) < near)) continue;
    const Vec<D> xf = x.template cast<float>();
    const DolbowSample<D> d = ls.template dolbow<kValue | kGradient | kHessian>(xf);
    if (!d.valid()) throw Error("measure_accuracy: a probe near the surface has no point within its radius");
    // Compare at the float position the level set saw.
    const VecD<D> xs = xf.template cast<double>();
    const double ev = std::abs(double(d.value) - shape.sdf(xs));
    const double eg = (d.gradient.template cast<double>() - shape.gradient(xs)).norm();
    const double ek = std::abs(double(d.curvature()) - shape.mean_curvature(xs));
    rep.value.max = std::max(rep.value.max, ev);
    rep.gradient.max = std::max(rep.gradient.max, eg);
    rep.curvature.max = std::max(rep.curvature.max, ek);
    sv += ev * ev;
    sg += eg * eg;
    sk += ek * ek;
    ++rep.probes;
  }
  rep.value.rms = std::sqrt(sv / double(rep.probes));
  rep.gradient.rms = std::sqrt(sg / double(rep.probes));
  rep.curvature.rms = std::sqrt(sk / double(rep.probes));
  return rep;
}

double observed_order(const std::vector<double>& x, const std::vector<double>& y) {
  const size_t n = x.size();
  double mx = 0, my = 0;
  for (size_t i = 0; i < n; ++i) {
    mx += std::log(x[i]);
    my += std::log(y[i]);
  }
  mx /= double(n);
  my /= double(n);
  double sxy = 0, sxx = 0;
  for (size_t i = 0; i < n; ++i) {
    const double dx = std::log(x[i]) - mx;
    sxy += dx * (std::log(y[i]) - my);
    sxx += dx * dx;
  }
  return sxx > 0 ? sxy / sxx : 0.0;
}

template <int D>
ConvergenceStudy convergence_study(const Shape<D>& shape, const ConvergenceParams& params) {
  ConvergenceStudy st;
  std::vector<double> hs, ev, eg, ek;
  for (double h : params.spacings) {
    SampleParams<D> sp;
    sp.spacing = float(h);
    sp.band = float(params.band_factor * params.radius_factor * h);
    sp.jitter = params.jitter;
    sp.seed = params.seed;
    LevelSetParams lp;
    lp.radius = float(params.radius_factor * h);
    LevelSet<D> ls(sample_shape(shape, sp), lp);
    ConvergenceLevel lv;
    lv.spacing = h;
    lv.points = ls.size();
    lv.accuracy = measure_accuracy(ls, shape, params.probes, float(params.near_factor * h), params.seed + 11);
    st.levels.push_back(lv);
    hs.push_back(h);
    ev.push_back(lv.accuracy.value.max);
    eg.push_back(lv.accuracy.gradient.max);
    ek.push_back(lv.accuracy.curvature.max);
  }
  st.value_order = observed_order(hs, ev);
  st.gradient_order = observed_order(hs, eg);
  st.curvature_order = observed_order(hs, ek);
  return st;
}

template AccuracyReport measure_accuracy(const LevelSet<2>&, const Shape<2>&, size_t, float, uint64_t);
template AccuracyReport measure_accuracy(const LevelSet<3>&, const Shape<3>&, size_t, float, uint64_t);
template ConvergenceStudy convergence_study(const Shape<2>&, const ConvergenceParams&);
template ConvergenceStudy convergence_study(const Shape<3>&, const ConvergenceParams&);

}  // namespace pbls
