// The free surface of a particle fluid as a point-based level set: the
// method is in fluid_surface.h.
#include "pbls/evolution/fluid_surface.h"

#include "pbls/base/error.h"
#include "pbls/evolution/volume.h"

#include <algorithm>
#include <cmath>
#include <unordered_map>

namespace pbls {

namespace {

constexpr double kPi = 3.14159265358979323846;

// The indicator of a half-space {d < 0} smoothed by W: F_half(d) =
// int_d^1 Wbar(s) ds with the marginal Wbar(s) = 2 pi int_|s|^1 W(r) r dr
// (units of R_F, W normalised). Its inverse turns F into the distance to a
// flat face exactly, which the plain first-order (1/2 - F) / |grad F| is
// not: that one overshoots away from the face (|grad F| falls off), and
// more on the inside, where the lattice sum's aliasing makes |grad F| ~ 0.
// Tabulated once at kTable + 1 distances over [-1, 1].
constexpr int kTable = 4000;
const std::vector<double>& half_space_table() {
  static const std::vector<double> table = [] {
    auto w = [](double r) {
      const double a = 1.0 - r;
      return r < 1.0 ? 21.0 / (2.0 * kPi) * a * a * a * a * (4.0 * r + 1.0) : 0.0;
    };
    // Wbar on the midpoints of kTable cells over [-1, 1] (midpoint rule in r).
    const int m = 400;
    std::vector<double> wbar(kTable);
    for (int i = 0; i < kTable; ++i) {
      const double s = std::abs(-1.0 + (i + 0.5) * 2.0 / kTable);
      double sum = 0.0;
      for (int k = 0; k < m; ++k) {
        const double r = s + (k + 0.5) * (1.0 - s) / m;
        sum += w(r) * r;
      }
      wbar[size_t(i)] = 2.0 * kPi * sum * (1.0 - s) / m;
    }
    std::vector<double> F(kTable + 1, 0.0);  // F[i] = F_half(-1 + 2 i / kTable)
    for (int i = kTable - 1; i >= 0; --i) F[size_t(i)] = F[size_t(i) + 1] + wbar[size_t(i)] * 2.0 / kTable;
    return F;
  }();
  return table;
}

// d / R_F with F_half(d) = F (F clamped to the table's range; monotone
// decreasing table: bisection, then linear interpolation).
double half_space_distance(double F) {
  const std::vector<double>& t = half_space_table();
  if (F >= t.front()) return -1.0;
  if (F <= 0.0) return 1.0;
  size_t lo = 0, hi = t.size() - 1;  // t[lo] > F >= t[hi]
  while (hi - lo > 1) {
    const size_t mid = (lo + hi) / 2;
    (t[mid] > F ? lo : hi) = mid;
  }
  const double f = (t[lo] - F) / (t[lo] - t[hi]);
  return -1.0 + 2.0 * (double(lo) + f) / kTable;
}

// Particles hashed into cubic cells of size `cell` (visited in index order,
// so every sum below is deterministic).
struct ParticleHash {
  double cell;
  std::unordered_map<int64_t, std::vector<uint32_t>> cells;
  static int64_t key(int64_t i, int64_t j, int64_t k) { return (i * 2097152 + j) * 2097152 + k; }
  int64_t coord(double x) const { return int64_t(std::floor(x / cell)); }
  ParticleHash(const std::vector<Vec3d>& x, double c) : cell(c) {
    for (size_t p = 0; p < x.size(); ++p) cells[key(coord(x[p][0]), coord(x[p][1]), coord(x[p][2]))].push_back(uint32_t(p));
  }
  template <class F>
  void visit(const Vec3d& q, double r, F&& f) const {
    const int64_t i0 = coord(q[0] - r), i1 = coord(q[0] + r), j0 = coord(q[1] - r), j1 = coord(q[1] + r),
                  k0 = coord(q[2] - r), k1 = coord(q[2] + r);
    for (int64_t k = k0; k <= k1; ++k)
      for (int64_t j = j0; j <= j1; ++j)
        for (int64_t i = i0; i <= i1; ++i) {
          const auto it = cells.find(key(i, j, k));
          if (it != cells.end())
            for (const uint32_t p : it->second) f(p);
        }
  }
};

// The march (marching.h) takes each point's sign from the side of its
// closest surface sample, which is what an advected level set needs (a
// sign that was wrong once must not survive). Here the input's sign is the
// definition: F < 1/2 is outside, and the balls only add inside. Where a
// sheet thinner than the sampling gives samples whose normals disagree,
// the side rule flips whole regions: a drop running off a capsule as a
// film one particle thick made the air above the film and the capsule's
// inside water, 595 points, twice the fluid's volume (tests/render/
// test_fluid_scene.cpp, the split). So the march gives the distances and
// the input the signs: phi = sign(input) |marched|, the magnitude still the
// distance to the nearest surface sample. Counts the points changed.
RedistanceReport redistance_keeping_signs(LevelSet<3>& ls, size_t& restored) {
  const std::vector<float> input = ls.points().value;
  RedistanceReport rep = redistance(ls);
  std::vector<float> values = ls.points().value;
  size_t n = 0;
  for (size_t i = 0; i < values.size(); ++i)
    if (input[i] != 0.0f && (input[i] < 0.0f) != (values[i] < 0.0f)) {
      values[i] = std::copysign(std::abs(values[i]), input[i]);
      ++n;
    }
  if (n > 0) ls.set_values(values);
  restored += n;
  return rep;
}

// The global volume correction (fluid_surface.h, "Volume correction"):
// phi <- phi + c with V(c) = target, by secant steps on V(c) ~ V(0) - A c.
// Leaves the best offset tried in the level set.
void correct_volume(FluidSurface& s, double target, double h, double max_offset) {
  FluidVolumeCorrection& vc = s.volume;
  vc.applied = true;
  vc.target = target;
  const std::vector<float> base = s.level_set.points().value;
  VolumeParams vp;
  vp.coarse = false;  // the error indicator is the caller's to ask for
  // Particles sample all of the water: what no point reaches is air, or an
  // obstacle the water wraps (a drop split by a capsule encloses it).
  vp.unsupported_outside = true;
  auto shift = [&](double c) {
    std::vector<float> values = base;
    for (float& v : values) v = float(double(v) + c);
    s.level_set.set_values(values);
  };
  auto volume = [&] {
    ++vc.evaluations;
    return measure_volume(s.level_set, vp).volume;
  };
  vc.before = vc.after = volume();
  // 1e-4 relative: a hundredth of the 1% the water's volume must keep, and
  // above the quadrature's own error on a resolved body (a sampled sphere
  // of radius 5 h: 7e-6 at cells h / 2, bench fluid-volume).
  const double tol = 1e-4 * target;
  if (!(vc.before > 0.0) || std::abs(vc.before - target) <= tol || !(max_offset > 0.0)) return;
  // A trial shift of 0.05 h towards the target: small enough that the
  // curvature term of V(c) is negligible on bodies of a few h, large
  // enough to dwarf the float rounding of phi.
  double c0 = 0.0, v0 = vc.before;
  double c1 = std::copysign(std::min(0.05 * h, max_offset), vc.before - target);
  shift(c1);
  double v1 = volume();
  double best_c = std::abs(v1 - target) < std::abs(v0 - target) ? c1 : c0;
  double best_v = best_c == c1 ? v1 : v0;
  for (int step = 0; step < 3 && std::abs(best_v - target) > tol && v0 != v1; ++step) {
    double c = c1 + (v1 - target) * (c1 - c0) / (v0 - v1);
    if (!std::isfinite(c)) break;
    if (std::abs(c) >= max_offset) c = std::copysign(max_offset, c), vc.clamped = true;
    c0 = c1, v0 = v1;
    c1 = c;
    shift(c1);
    v1 = volume();
    if (std::abs(v1 - target) < std::abs(best_v - target)) best_c = c1, best_v = v1;
    if (vc.clamped) break;
  }
  // The secant can overshoot only where V jumps (a thin part opening or
  // closing under the shift); then the smaller error wins.
  if (best_c != c1) shift(best_c);
  vc.offset = best_c;
  vc.after = best_v;
}

}  // namespace

FluidSurface build_fluid_surface(const std::vector<Vec3d>& x, const std::vector<Vec3d>& v,
                                 const FluidSurfaceParams& params) {
  const double h = params.spacing;
  if (!(h > 0.0) || !std::isfinite(h)) throw Error("fluid surface: the spacing must be positive and finite");
  if (x.empty()) throw Error("fluid surface: no particles");
  if (!v.empty() && v.size() != x.size()) throw Error("fluid surface: particle and velocity counts differ");
  for (size_t i = 0; i < x.size(); ++i) {
    if (!x[i].allFinite()) throw Error("fluid surface: particle " + std::to_string(i) + " has a non-finite position");
    if (!v.empty() && !v[i].allFinite())
      throw Error("fluid surface: particle " + std::to_string(i) + " has a non-finite velocity");
  }
  const double RF = 3.0 * h;  // support of the indicator's kernel (fluid_surface.h: why 3 h)
  const double band = double(params.band) * h;  // outside points reach this far
  const double RV = band + h;                   // velocity averaging radius for lattice nodes
  const double C = 21.0 / (2.0 * kPi * RF * RF * RF);
  const double h3 = h * h * h;
  const ParticleHash hash(x, RF);

  // F and grad F at q (file comment).
  auto indicator = [&](const Vec3d& q, Vec3d* grad) {
    double F = 0.0;
    Vec3d g = Vec3d::Zero();
    hash.visit(q, RF, [&](uint32_t p) {
      const Vec3d d = q - x[p];
      const double r = d.norm(), s = r / RF;
      if (s >= 1.0) return;
      const double a = 1.0 - s;
      F += a * a * a * a * (4.0 * s + 1.0);
      // d/dr (1-s)^4 (4s+1) = -20 s (1-s)^3 / RF, times d / r.
      g += (-20.0 * a * a * a / (RF * RF)) * d;
    });
    if (grad) *grad = C * h3 * g;
    return C * h3 * F;
  };
  // The distance a flat face at that F would have (half_space_distance),
  // +-R_F beyond the kernel's reach; marching then makes it the distance
  // to the zero set.
  auto first_distance = [&](const Vec3d& q) { return float(RF * half_space_distance(indicator(q, nullptr))); };

  PointCloud<3> cloud;
  cloud.enable_velocity();
  std::vector<double> Fp(x.size());
  for (size_t i = 0; i < x.size(); ++i) {
    cloud.push_back(x[i].cast<float>(), first_distance(x[i]), 0.0f,
                    v.empty() ? Vec<3>::Zero() : Vec<3>(v[i].cast<float>()));
    Fp[i] = indicator(x[i], nullptr);
  }
  // Lattice nodes near particles that may be near the surface (F < 0.95:
  // a particle with a full neighbourhood has F close to 1 and its nodes
  // are inside), deduplicated by their integer coordinates.
  const int64_t nb = int64_t(std::ceil(band / h));
  std::vector<std::array<int64_t, 3>> nodes;
  for (size_t i = 0; i < x.size(); ++i) {
    if (Fp[i] >= 0.95) continue;
    const int64_t ci = int64_t(std::llround(x[i][0] / h)), cj = int64_t(std::llround(x[i][1] / h)),
                  ck = int64_t(std::llround(x[i][2] / h));
    for (int64_t k = ck - nb; k <= ck + nb; ++k)
      for (int64_t j = cj - nb; j <= cj + nb; ++j)
        for (int64_t l = ci - nb; l <= ci + nb; ++l) {
          const Vec3d q(double(l) * h, double(j) * h, double(k) * h);
          if ((q - x[i]).norm() <= band) nodes.push_back({l, j, k});
        }
  }
  std::sort(nodes.begin(), nodes.end());
  nodes.erase(std::unique(nodes.begin(), nodes.end()), nodes.end());
  for (const auto& n : nodes) {
    const Vec3d q(double(n[0]) * h, double(n[1]) * h, double(n[2]) * h);
    if (indicator(q, nullptr) >= 0.5) continue;  // inside: the particles sample it
    Vec3d vel = Vec3d::Zero();
    if (!v.empty()) {
      double W = 0.0;
      hash.visit(q, RV, [&](uint32_t p) {
        const double s = (q - x[p]).norm() / RV;
        if (s >= 1.0) return;
        const double a = 1.0 - s, w = a * a * a * a * (4.0 * s + 1.0);
        W += w;
        vel += w * v[p];
      });
      if (W > 0.0) vel /= W;
    }
    cloud.push_back(q.cast<float>(), first_distance(q), 0.0f, vel.cast<float>());
  }

  LevelSetParams lp;
  lp.radius = float(double(params.radius_factor) * h);
  FluidSurface out;
  out.particles = x.size();
  out.level_set = LevelSet<3>(std::move(cloud), lp);
  out.redistance = redistance_keeping_signs(out.level_set, out.signs_restored);
  if (params.curvature_correction) {
    // phi - sigma^2 kappa / 2, sigma^2 = RF^2 / 15 (file comment); kappa of
    // the parallel surface through each point, from the fits. Bounded by
    // h / 2 so that a speck of one or two particles (kappa ~ 1 / h) is not
    // moved by more than the lattice resolves.
    const double sigma2 = RF * RF / 15.0;
    const LevelSet<3>& ls = out.level_set;
    std::vector<float> values = ls.points().value;
    for (size_t i = 0; i < values.size(); ++i) {
      if (std::abs(values[i]) > 2.0f * lp.radius) continue;  // far from the surface the shift is irrelevant
      const float kappa = ls.dolbow<kValue | kGradient | kHessian>(ls.points().position(i)).curvature();
      if (!std::isfinite(kappa)) continue;
      const double delta = std::clamp(0.5 * sigma2 * double(kappa), -0.5 * h, 0.5 * h);
      values[i] = float(double(values[i]) - delta);
    }
    out.level_set.set_values(values);
  }
  if (params.ball_radius > 0.0f) {
    // The particles' own balls (fluid_surface.h, "Balls"): phi = min(phi_F,
    // min_p |q - x_p| - r_p) at every point, r_p = r0 clamp(1 + phi_F(x_p)
    // / (0.1 h), 0, 1): none for a particle 0.1 h or more inside the
    // indicator's surface, the full r0 on or outside it, linear between (no
    // jump as a particle crosses the surface).
    const double r0 = double(params.ball_radius) * h;
    const LevelSet<3>& ls = out.level_set;
    std::vector<float> values = ls.points().value;
    const std::vector<uint32_t>& idx = ls.input_index();
    std::vector<double> rad(x.size(), 0.0);
    for (size_t i = 0; i < values.size(); ++i)
      if (idx[i] < x.size()) rad[idx[i]] = r0 * std::clamp(1.0 + double(values[i]) / (0.1 * h), 0.0, 1.0);
    bool changed = false;
    for (size_t i = 0; i < values.size(); ++i) {
      const double phi = double(values[i]);
      if (phi <= -r0) continue;  // no ball reaches below -r0
      const Vec3d q = ls.points().position(i).cast<double>();
      double best = phi;
      // Only a particle within phi + r0 can lower phi (and points lie
      // within band of a particle, so RV bounds the search).
      hash.visit(q, std::min(phi + r0, RV), [&](uint32_t p) {
        if (rad[p] > 0.0) best = std::min(best, (q - x[p]).norm() - rad[p]);
      });
      if (best < phi) values[i] = float(best), changed = true;
    }
    if (changed) {
      // The min of two distances is a distance outside both but not a
      // smooth one, and phi_F is only a clamped +-R_F far from its own zero
      // set: where no indicator surface is in reach (spray) that plateau
      // met the balls' cones and the fits extrapolated it to spurious
      // inside regions beyond the band (an isolated particle measured 10
      // to 24 h^3 without the balls, up to 6.1 h^3 with them but without
      // this march, 0.75 to 1.08 h^3 with it).
      // Marching once more from the union's zero set makes phi its signed
      // distance everywhere.
      out.level_set.set_values(values);
      out.redistance = redistance_keeping_signs(out.level_set, out.signs_restored);
    }
  }
  if (params.volume_correction) correct_volume(out, double(x.size()) * h3, h, double(params.max_volume_offset) * h);
  return out;
}

PointCloud<3> input_order_points(const LevelSet<3>& ls) {
  const PointCloud<3>& c = ls.points();
  const std::vector<uint32_t>& idx = ls.input_index();
  // perm[i] = cell-order index of input point i.
  std::vector<uint32_t> perm(c.size());
  for (size_t i = 0; i < c.size(); ++i) perm[idx[i]] = uint32_t(i);
  PointCloud<3> out = c;
  out.permute(perm);
  return out;
}

}  // namespace pbls
