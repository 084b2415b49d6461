#include "pbls/evolution/reinitialize.h"

#include "pbls/base/error.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <cmath>
#include <sstream>

namespace pbls {

template <int D>
ReinitReport reinitialize(LevelSet<D>& ls, const ReinitParams& params) {
  if (params.iterations < 1) throw Error("reinitialisation: iterations must be at least 1");
  if (!(params.step > 0.0f) || !std::isfinite(params.step))
    throw Error("reinitialisation: step must be positive and finite");
  if (!(params.sign_width > 0.0f) || !std::isfinite(params.sign_width))
    throw Error("reinitialisation: sign_width must be positive and finite");
  ReinitReport rep;
  const size_t n = ls.size();
  const float R = ls.radius();
  const float dtau = params.step * R;
  const float eps2 = (params.sign_width * R) * (params.sign_width * R);
  std::vector<float> S(n);
  for (size_t i = 0; i < n; ++i) {
    const float v = ls.points().value[i];
    S[i] = v / std::sqrt(v * v + eps2);
  }
  std::vector<float> next(n);
  std::vector<char> kept(n);
  for (int it = 0; it < params.iterations; ++it) {
    tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 1024), [&](const tbb::blocked_range<size_t>& r) {
      for (size_t i = r.begin(); i != r.end(); ++i) {
        const Vec<D> x = ls.points().position(i);
        const float old = ls.points().value[i];
        const DolbowSample<D> g = ls.template dolbow<kGradient>(x);
        const float gn = g.gradient.norm();
        kept[i] = 1;
        next[i] = old;
        if (!(gn > 1e-12f)) continue;
        const Vec<D> xd = x - (S[i] * dtau / gn) * g.gradient;
        const DolbowSample<D> d = ls.template dolbow<kValue>(xd);
        if (!d.valid()) continue;
        next[i] = d.value + S[i] * dtau;
        kept[i] = 0;
      }
    });
    float change = 0.0f;
    for (size_t i = 0; i < n; ++i) {
      change = std::max(change, std::abs(next[i] - ls.points().value[i]));
      rep.kept += size_t(kept[i]);
    }
    ls.set_values(next);
    rep.last_change = change;
    ++rep.iterations;
  }
  return rep;
}

template ReinitReport reinitialize(LevelSet<2>&, const ReinitParams&);
template ReinitReport reinitialize(LevelSet<3>&, const ReinitParams&);

}  // namespace pbls
