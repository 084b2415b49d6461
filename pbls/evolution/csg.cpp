#include "pbls/evolution/csg.h"

#include "pbls/base/error.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <string>

namespace pbls {

template <int D>
float value_or_extrapolate(const LevelSet<D>& ls, const Vec<D>& x, bool* extrapolated) {
  const DolbowSample<D> s = ls.template dolbow<kValue>(x);
  if (extrapolated) *extrapolated = !s.valid();
  if (s.valid()) return s.value;
  thread_local std::vector<uint32_t> idx;
  thread_local std::vector<float> d2;
  ls.grid().knn(ls.points(), x, 1, idx, d2);
  const uint32_t j = idx[0];
  const Quadratic<D> q = ls.fit(j);
  return q.constant() + q.gradient0().dot(x - ls.points().position(j));
}

template <int D>
LevelSet<D> csg(const LevelSet<D>& a, const LevelSet<D>& b, CsgOp op, const CsgParams& params, CsgReport* report) {
  if (a.empty() || b.empty()) throw Error("csg: both level sets must have points");
  if (!(params.keep_band >= 0.0f) || !std::isfinite(params.keep_band))
    throw Error("csg: keep_band must be finite and >= 0, got " + std::to_string(params.keep_band));
  if (params.keep_band > 0.0f && !params.remarch) throw Error("csg: keep_band needs remarch (trimming reads distances)");
  if (params.keep_band > 0.0f && params.keep_band < std::max(a.radius(), b.radius()))
    throw Error("csg: keep_band (" + std::to_string(params.keep_band) +
                ") must be at least the kernel radius, or trimming would change the zero set");
  CsgReport rep;
  rep.points_a = a.size();
  rep.points_b = b.size();
  const bool per_point = a.points().has_radius() || b.points().has_radius() || a.radius() != b.radius();

  auto combine = [op](float va, float vb) {
    switch (op) {
      case CsgOp::Union: return std::min(va, vb);
      case CsgOp::Intersection: return std::max(va, vb);
      case CsgOp::Difference: return std::max(va, -vb);
    }
    return va;
  };

  PointCloud<D> out;
  const size_t na = a.size(), nb = b.size();
  for (int k = 0; k < D; ++k) {
    out.pos[k] = a.points().pos[k];
    out.pos[k].insert(out.pos[k].end(), b.points().pos[k].begin(), b.points().pos[k].end());
  }
  out.value.resize(na + nb);
  if (per_point) {
    out.radius.resize(na + nb);
    for (size_t i = 0; i < na; ++i) out.radius[i] = a.point_radius(i);
    for (size_t i = 0; i < nb; ++i) out.radius[na + i] = b.point_radius(i);
  }
  std::vector<char> missed(na + nb, 0);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, na + nb, 1024), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t i = r.begin(); i != r.end(); ++i) {
      bool ex = false;
      if (i < na) {
        const float vb = value_or_extrapolate(b, a.points().position(i), &ex);
        out.value[i] = combine(a.points().value[i], vb);
      } else {
        const size_t j = i - na;
        const float va = value_or_extrapolate(a, b.points().position(j), &ex);
        out.value[i] = combine(va, b.points().value[j]);
      }
      missed[i] = ex;
    }
  });
  for (size_t i = 0; i < na + nb; ++i) (i < na ? rep.a_outside_b : rep.b_outside_a) += size_t(missed[i]);

  LevelSetParams lp = a.params();
  lp.radius = std::max(a.radius(), b.radius());
  LevelSet<D> res(std::move(out), lp);
  if (params.remarch) {
    rep.redistance = redistance(res, params.projection);
    rep.remarched = true;
  }
  if (params.keep_band > 0.0f) {
    const float band = params.keep_band;
    // res is in cell order; input_index() maps back to the order of `out`
    // (a's points, then b's).
    const std::vector<uint32_t>& from = res.input_index();
    auto own = [&](size_t i) {
      const size_t k = from[i];
      return k < na ? a.points().value[k] : b.points().value[k - na];
    };
    const PointCloud<D>& all = res.points();
    PointCloud<D> kept;
    if (per_point) kept.radius_enabled = true;
    for (size_t i = 0; i < all.size(); ++i) {
      if (std::abs(all.value[i]) > band && std::abs(own(i)) <= band) {
        ++rep.trimmed;
        continue;
      }
      kept.push_back(all.position(i), all.value[i], per_point ? all.radius[i] : 0.0f);
    }
    if (rep.trimmed > 0) res = LevelSet<D>(std::move(kept), lp);
  }
  if (report) *report = rep;
  return res;
}

template LevelSet<2> csg(const LevelSet<2>&, const LevelSet<2>&, CsgOp, const CsgParams&, CsgReport*);
template LevelSet<3> csg(const LevelSet<3>&, const LevelSet<3>&, CsgOp, const CsgParams&, CsgReport*);
template float value_or_extrapolate(const LevelSet<2>&, const Vec<2>&, bool*);
template float value_or_extrapolate(const LevelSet<3>&, const Vec<3>&, bool*);

}  // namespace pbls
