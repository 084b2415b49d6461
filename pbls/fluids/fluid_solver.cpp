// The particle fluid of fluid_solver.h: weakly compressible SPH (WCSPH).
// Density by the SPH summation over fluid and wall particles, Tait's
// equation of state with a sound speed of 10 times the flow's largest
// speed (so the density varies by about 1%), the symmetric SPH pressure
// force, Monaghan's artificial viscosity, walls and obstacles of dummy
// particles whose pressure is extrapolated from the fluid with the
// hydrostatic term (Adami, Hu and Adams 2012), symplectic Euler. Why this
// replaced the pressure-projection (ISPH) solver that stood here before,
// and the measurements, are in docs/fluids.md; the section numbers below
// are that page's.
#include "pbls/fluids/fluid_solver.h"

#include "pbls/base/error.h"
#include "pbls/base/format.h"
#include "pbls/base/timing.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>
#include <cstdlib>

namespace pbls {

namespace {

template <int D>
std::string point_text(const VecD<D>& x) {
  std::string s = "(";
  for (int k = 0; k < D; ++k) s += (k ? ", " : "") + format_number(x[k]);
  return s + ")";
}

/// The cubic B-spline kernel with support radius H (docs/fluids.md sec. 2):
/// q = r / H, W = sigma (6 (q^3 - q^2) + 1) for q <= 1/2, 2 sigma (1 - q)^3
/// for q <= 1; sigma = 40 / (7 pi H^2) in 2D, 8 / (pi H^3) in 3D, so that W
/// integrates to 1.
template <int D>
struct CubicKernel {
  double H = 1.0, sigma = 1.0;
  explicit CubicKernel(double support) : H(support) {
    sigma = D == 2 ? 40.0 / (7.0 * std::numbers::pi * H * H) : 8.0 / (std::numbers::pi * H * H * H);
  }
  double W(double r) const {
    const double q = r / H;
    if (q >= 1.0) return 0.0;
    if (q <= 0.5) return sigma * (6.0 * (q * q * q - q * q) + 1.0);
    const double a = 1.0 - q;
    return sigma * 2.0 * a * a * a;
  }
  /// dW/dr.
  double dW(double r) const {
    const double q = r / H;
    if (q >= 1.0) return 0.0;
    if (q <= 0.5) return sigma / H * 6.0 * (3.0 * q * q - 2.0 * q);
    const double a = 1.0 - q;
    return -sigma / H * 6.0 * a * a;
  }
  /// grad_i W(x_i - x_j) for r = x_i - x_j.
  VecD<D> grad(const VecD<D>& r, double len) const {
    if (len <= 0.0) return VecD<D>::Zero();
    return (dW(len) / len) * r;
  }
};

/// Lattice offsets k with |k| spacing < H: the neighbourhood of a particle
/// of the initial lattice, over which the mass and the viscosity scale are
/// calibrated (sec. 2).
template <int D>
std::vector<VecD<D>> lattice_offsets(double h, double H) {
  std::vector<VecD<D>> out;
  const int n = int(std::ceil(H / h)) + 1;
  std::array<int, D> k;
  k.fill(-n);
  while (true) {
    VecD<D> r;
    for (int a = 0; a < D; ++a) r[a] = k[a] * h;
    if (r.norm() < H) out.push_back(r);
    int a = 0;
    while (a < D && ++k[a] > n) k[a++] = -n;
    if (a == D) break;
  }
  return out;
}

constexpr size_t kGrain = 256;

/// delta of delta-SPH (Molteni and Colagrossi 2009; Antuono et al. 2010
/// recommend 0.1): the density diffusion's strength.
constexpr double kDelta = 0.1;


template <class F>
void parallel(size_t n, F&& f) {
  // A fixed grain and simple_partitioner: which thread runs a block never
  // changes a result, since every loop writes only its own particles.
  tbb::parallel_for(
      tbb::blocked_range<size_t>(0, n, kGrain),
      [&](const tbb::blocked_range<size_t>& r) {
        for (size_t i = r.begin(); i < r.end(); ++i) f(i);
      },
      tbb::simple_partitioner());
}

/// The flow's speed scale u for the automatic sound speed c0 = 10 u (sec.
/// 2): c0 >= 10 u_max keeps the density within (u_max / c0)^2 ~ 1% of rest
/// in the flow. With gravity g (|g| = g, "up" = -g / g, heights z along up):
///   - a column of height Hc collapses with a front no faster than the
///     shallow-water (Ritter) front 2 sqrt(g Hc); Hc is the tallest
///     unbroken vertical run of the initial particles (gaps under 1.5
///     spacings), a pool and a drop resting on it counting as one;
///   - a particle falling from the highest fluid height z_max to the
///     domain's lowest point z_lo reaches sqrt(2 g (z_max - z_lo)), the
///     bound of its own potential energy;
///   - an inflow's particles at most sqrt(|v|^2 + 2 g (top - z_lo)).
/// u is the largest of these. Without gravity, the inflows' speeds. Without
/// any fluid given (a solver built to be restored) and no inflow, the
/// domain's height stands for the fluid's: u = 2 sqrt(g Z), Z the domain's
/// extent along g, the bound this replaced (conservative: splash.json's
/// 0.4 m domain gave c0 = 39.6 m/s where its fluid gives 23.9).
template <int D>
double automatic_speed(const FluidParams<D>& p, const std::vector<VecD<D>>& fluid) {
  const double g = p.gravity.norm();
  double u = 0.0;
  for (const FluidInflow<D>& in : p.inflows) u = std::max(u, in.velocity.norm());
  if (!(g > 0.0)) return u;
  const VecD<D> up = -p.gravity / g;
  double z_lo = 0.0;  // the domain's lowest height: its lowest corner
  for (int k = 0; k < D; ++k) z_lo += up[k] * (up[k] > 0.0 ? p.domain_lo[k] : p.domain_hi[k]);
  for (const FluidInflow<D>& in : p.inflows) {
    double top = 0.0;
    for (int k = 0; k < D; ++k) top += up[k] * (up[k] > 0.0 ? in.hi[k] : in.lo[k]);
    u = std::max(u, std::sqrt(in.velocity.squaredNorm() + 2.0 * g * std::max(0.0, top - z_lo)));
  }
  if (fluid.empty()) {
    if (!p.inflows.empty()) return u;
    double z = 0.0;
    for (int k = 0; k < D; ++k) z += std::abs(up[k]) * (p.domain_hi[k] - p.domain_lo[k]);
    return std::max(u, 2.0 * std::sqrt(g * z));
  }
  const double h = p.spacing;
  // Columns: the particles keyed by their position across g on a grid of
  // the spacing, sorted by key then height.
  struct Item {
    std::array<long long, D> key;
    double z;
  };
  std::vector<Item> items(fluid.size());
  double z_max = -std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < fluid.size(); ++i) {
    const double z = up.dot(fluid[i]);
    const VecD<D> across = fluid[i] - z * up;
    for (int k = 0; k < D; ++k) items[i].key[k] = std::llround(across[k] / h);
    items[i].z = z;
    z_max = std::max(z_max, z);
  }
  std::sort(items.begin(), items.end(), [](const Item& a, const Item& b) {
    return a.key != b.key ? a.key < b.key : a.z < b.z;
  });
  double column = 0.0;
  for (size_t i = 0; i < items.size();) {
    size_t j = i;
    while (j + 1 < items.size() && items[j + 1].key == items[i].key && items[j + 1].z - items[j].z < 1.5 * h) ++j;
    column = std::max(column, items[j].z - items[i].z + h);  // a particle stands for a layer h thick
    i = j + 1;
  }
  u = std::max(u, 2.0 * std::sqrt(g * column));
  u = std::max(u, std::sqrt(2.0 * g * std::max(0.0, z_max - z_lo)));
  return u;
}

}  // namespace

template <int D>
struct FluidSolver<D>::Impl {
  FluidParams<D> p;
  double t = 0.0;
  FluidStats stats;
  FluidParticles<D> out;  // the public copy, synced after every change

  double h = 0.0, H = 0.0, mass = 0.0, visc_scale = 1.0, grad_scale = 1.0;
  double c0 = 0.0, tait_B = 0.0;
  // Verlet lists (sec. 3): the pairs within Rs = H + skin, found when the
  // particles were last sorted (at x_built); reused, with their W and grad W
  // recomputed, until a particle has moved skin / 2 since. The periodic
  // projection rebuilds every step (skin 0).
  double skin = 0.0, Rs = 0.0;
  bool lists_valid = false;
  std::vector<VecD<D>> x_built;  // sound speed and Tait stiffness rho0 c0^2 / 7 (sec. 2)
  CubicKernel<D> ker{1.0};

  // Fluid state (in cell order after each step's sort).
  std::vector<VecD<D>> x, v;
  std::vector<double> pres;
  // Per-step work arrays.
  // rho: the density, advanced by the continuity equation with delta-SPH
  // diffusion (sec. 3); set from the summation density (rsum) at the start
  // and after a restore (density_fresh = false).
  std::vector<double> rho, rsum, drho, p_rho2, bpres, brho2;
  bool density_fresh = false;
  std::vector<VecD<D>> vadv, acc;
  std::vector<char> bactive;
  std::vector<char> in_inflow;

  // Boundary (dummy) particles: fixed, on the fluid's lattice, each of the
  // fluid's lattice mass (sec. 4).
  std::vector<VecD<D>> bx;

  // The cell grid: cell size >= H, so a particle's neighbours lie in the
  // 3^D cells around its own.
  VecD<D> glo, cs;
  std::array<int, D> dims{};
  size_t ncell = 0;
  std::vector<uint32_t> fcell_start, bcell_start;

  // Neighbour lists (CSR): fluid-fluid and fluid-boundary, with grad W.
  std::vector<uint32_t> nstart, nidx, bstart, bidx;
  std::vector<VecD<D>> ngrad, bgrad;

  // ------------------------------------------------------------------ setup

  void validate_params() {
    auto bad = [](const std::string& field, const std::string& why) {
      throw Error("fluid: FluidParams." + field + " " + why);
    };
    for (int k = 0; k < D; ++k) {
      if (!std::isfinite(p.domain_lo[k]) || !std::isfinite(p.domain_hi[k]))
        bad("domain_lo/domain_hi", "must be finite");
      if (!(p.domain_hi[k] > p.domain_lo[k]))
        bad("domain_hi", "must exceed domain_lo on every axis (axis " + std::to_string(k) + ": " +
                             format_number(p.domain_lo[k]) + " to " + format_number(p.domain_hi[k]) + ")");
      if (!std::isfinite(p.gravity[k])) bad("gravity", "must be finite");
    }
    if (!(p.spacing > 0.0) || !std::isfinite(p.spacing))
      bad("spacing", "must be positive and finite, got " + format_number(p.spacing));
    if (!(p.density > 0.0) || !std::isfinite(p.density))
      bad("density", "must be positive and finite, got " + format_number(p.density));
    if (!(p.viscosity >= 0.0) || !std::isfinite(p.viscosity))
      bad("viscosity", "must be >= 0 and finite, got " + format_number(p.viscosity));
    if (!(p.cfl > 0.0) || !(p.cfl <= FluidSolver<D>::cfl_limit()))
      bad("cfl", "must be in (0, " + format_number(FluidSolver<D>::cfl_limit()) + "] (the method's stability bound), got " +
                     format_number(p.cfl));
    if (!(p.max_dt > 0.0) || !std::isfinite(p.max_dt))
      bad("max_dt", "must be positive and finite, got " + format_number(p.max_dt));
    if (!(p.density_tolerance > 0.0) || !(p.density_tolerance < 1.0))
      bad("density_tolerance", "must be in (0, 1), got " + format_number(p.density_tolerance));
    if (p.max_iterations < 1) bad("max_iterations", "must be >= 1, got " + std::to_string(p.max_iterations));
    if (!(p.xsph >= 0.0) || !(p.xsph < 1.0)) bad("xsph", "must be in [0, 1), got " + format_number(p.xsph));
    if (!(p.sound_speed >= 0.0) || !std::isfinite(p.sound_speed))
      bad("sound_speed", "must be >= 0 (0: automatic) and finite, got " + format_number(p.sound_speed));
    if (!(p.artificial_viscosity >= 0.0) || !(p.artificial_viscosity <= 1.0))
      bad("artificial_viscosity", "must be in [0, 1], got " + format_number(p.artificial_viscosity));
    if (p.periodic) {
      if (!p.obstacles.empty()) bad("obstacles", "are not supported in a periodic domain");
      if (!p.inflows.empty()) bad("inflows", "are not supported in a periodic domain");
      for (int k = 0; k < D; ++k)
        if (p.domain_hi[k] - p.domain_lo[k] < 6.0 * p.spacing)
          bad("domain_hi", "a periodic domain needs at least 6 spacings per side (axis " + std::to_string(k) + ")");
      // The remesh (sec. 5) puts the particles on the lattice of cell
      // centres, which tiles the periodic box only if each side is a whole
      // number of spacings.
      for (int k = 0; k < D; ++k) {
        const double cells = (p.domain_hi[k] - p.domain_lo[k]) / p.spacing;
        if (std::abs(cells - std::round(cells)) > 1e-6 * cells)
          bad("spacing", "must divide a periodic domain's side (axis " + std::to_string(k) + ": " +
                             format_number(p.domain_hi[k] - p.domain_lo[k]) + " / " + format_number(p.spacing) + " = " +
                             format_number(cells) + " spacings)");
      }
    }
    for (size_t o = 0; o < p.obstacles.size(); ++o)
      if (!p.obstacles[o].distance)
        bad("obstacles[" + std::to_string(o) + "] (" + p.obstacles[o].name + ")", "has no distance function");
    for (size_t f = 0; f < p.inflows.size(); ++f) {
      const FluidInflow<D>& in = p.inflows[f];
      const std::string name = "inflows[" + std::to_string(f) + "] (" + in.name + ")";
      for (int k = 0; k < D; ++k) {
        if (!std::isfinite(in.lo[k]) || !std::isfinite(in.hi[k]) || !(in.hi[k] > in.lo[k]))
          bad(name, "box must be finite with hi > lo on every axis");
        if (!std::isfinite(in.velocity[k])) bad(name, "velocity must be finite");
        if (in.lo[k] < p.domain_lo[k] || in.hi[k] > p.domain_hi[k]) bad(name, "box must lie inside the domain");
      }
      // start may be -infinity (the scene file's "no start": active from the
      // beginning) and end +infinity; neither may be NaN.
      if (std::isnan(in.start) || std::isnan(in.end) || !(in.end >= in.start) ||
          in.start == std::numeric_limits<double>::infinity())
        bad(name, "needs start <= end (neither NaN), got " + format_number(in.start) + " to " + format_number(in.end));
    }
  }

  double obstacle_distance(size_t o, const VecD<D>& q) const {
    const double d = p.obstacles[o].distance(q);
    if (!std::isfinite(d))
      throw Error("fluid: obstacle " + std::to_string(o) + " (" + p.obstacles[o].name +
                  "): distance is not finite at " + point_text<D>(q));
    return d;
  }

  VecD<D> obstacle_normal(size_t o, const VecD<D>& q) const {
    const FluidObstacle<D>& ob = p.obstacles[o];
    VecD<D> n;
    if (ob.normal) {
      n = ob.normal(q);
    } else {
      // Central differences at spacing / 4 (fluid_solver.h).
      const double e = 0.25 * h;
      for (int k = 0; k < D; ++k) {
        VecD<D> a = q, b = q;
        a[k] += e;
        b[k] -= e;
        n[k] = (ob.distance(a) - ob.distance(b)) / (2.0 * e);
      }
    }
    const double len = n.norm();
    return len > 0.0 ? VecD<D>(n / len) : n;
  }

  /// Where a fluid position may not be: outside the domain, or inside an
  /// obstacle. Empty when allowed.
  std::string placement_error(const VecD<D>& q) const {
    for (int k = 0; k < D; ++k)
      if (!std::isfinite(q[k]) || q[k] < p.domain_lo[k] || q[k] > p.domain_hi[k])
        return "is outside the domain " + point_text<D>(p.domain_lo) + " to " + point_text<D>(p.domain_hi);
    for (size_t o = 0; o < p.obstacles.size(); ++o) {
      const double d = obstacle_distance(o, q);
      if (d < 0.0)
        return "is inside obstacle " + std::to_string(o) + " (" + p.obstacles[o].name + "), distance " +
               format_number(d);
    }
    return {};
  }

  void check_placement(const std::vector<VecD<D>>& pos, const std::string& where) const {
    for (size_t i = 0; i < pos.size(); ++i) {
      const std::string e = placement_error(pos[i]);
      if (!e.empty())
        throw Error(where + ": fluid particle " + std::to_string(i) + " at " + point_text<D>(pos[i]) + " " + e);
    }
  }

  void setup_grid() {
    if (p.periodic) {
      glo = p.domain_lo;
      for (int k = 0; k < D; ++k) {
        const double L = p.domain_hi[k] - p.domain_lo[k];
        dims[k] = std::max(3, int(std::floor(L / H)));
        cs[k] = L / dims[k];
      }
    } else {
      // A margin of one support beyond the domain holds every boundary
      // particle a fluid particle can see (fluid never leaves the domain).
      for (int k = 0; k < D; ++k) {
        glo[k] = p.domain_lo[k] - 1.01 * Rs;
        cs[k] = Rs;
        dims[k] = int(std::ceil((p.domain_hi[k] + 1.01 * Rs - glo[k]) / Rs)) + 1;
      }
    }
    ncell = 1;
    for (int k = 0; k < D; ++k) ncell *= size_t(dims[k]);
  }

  std::array<int, D> cell_of(const VecD<D>& q) const {
    std::array<int, D> c;
    for (int k = 0; k < D; ++k) c[k] = std::clamp(int(std::floor((q[k] - glo[k]) / cs[k])), 0, dims[k] - 1);
    return c;
  }
  size_t cell_id(const std::array<int, D>& c) const {
    size_t id = 0;
    for (int k = D - 1; k >= 0; --k) id = id * size_t(dims[k]) + size_t(c[k]);
    return id;
  }

  VecD<D> displacement(const VecD<D>& a, const VecD<D>& b) const {
    VecD<D> r = a - b;
    if (p.periodic)
      for (int k = 0; k < D; ++k) {
        const double L = p.domain_hi[k] - p.domain_lo[k];
        r[k] -= L * std::round(r[k] / L);
      }
    return r;
  }

  /// Counting sort of `pts` by cell (stable, so the order is a function of
  /// the positions only); returns the permutation and fills `start`.
  std::vector<uint32_t> sort_by_cell(const std::vector<VecD<D>>& pts, std::vector<uint32_t>& start) const {
    const size_t n = pts.size();
    std::vector<uint32_t> cid(n);
    parallel(n, [&](size_t i) { cid[i] = uint32_t(cell_id(cell_of(pts[i]))); });
    start.assign(ncell + 1, 0);
    for (size_t i = 0; i < n; ++i) ++start[cid[i] + 1];
    for (size_t c = 0; c < ncell; ++c) start[c + 1] += start[c];
    std::vector<uint32_t> perm(n), fill(start.begin(), start.end() - 1);
    for (size_t i = 0; i < n; ++i) perm[fill[cid[i]]++] = uint32_t(i);
    return perm;
  }

  /// Calls f(j, r, len) for every point j of `pts` (sorted, with `start`)
  /// within Rs of q (r = q - x_j, minimum image when periodic).
  template <class F>
  void for_near(const VecD<D>& q, const std::vector<VecD<D>>& pts, const std::vector<uint32_t>& start, F&& f) const {
    const std::array<int, D> c = cell_of(q);
    std::array<int, D> o;
    o.fill(-1);
    const double H2 = Rs * Rs;
    while (true) {
      std::array<int, D> nc;
      bool ok = true;
      for (int k = 0; k < D; ++k) {
        nc[k] = c[k] + o[k];
        if (p.periodic)
          nc[k] = (nc[k] + dims[k]) % dims[k];
        else if (nc[k] < 0 || nc[k] >= dims[k])
          ok = false;
      }
      if (ok) {
        const size_t id = cell_id(nc);
        for (uint32_t j = start[id]; j < start[id + 1]; ++j) {
          const VecD<D> r = displacement(q, pts[j]);
          const double r2 = r.squaredNorm();
          if (r2 < H2) f(j, r, std::sqrt(r2));
        }
      }
      int k = 0;
      while (k < D && ++o[k] > 1) o[k++] = -1;
      if (k == D) break;
    }
  }

  void sample_boundary() {
    if (p.periodic) return;
    // Box walls: layers of the lattice aligned with each wall face, deep
    // enough to fill a fluid particle's support at the wall (sec. 4).
    const int layers = int(std::ceil(H / h));
    std::vector<VecD<D>> pts;
    for (int k = 0; k < D; ++k)
      for (int side = 0; side < 2; ++side) {
        if (!p.walls[2 * k + side]) continue;
        std::array<int, D> lo_i, hi_i, idx;
        for (int a = 0; a < D; ++a) {
          lo_i[a] = -layers;
          hi_i[a] = int(std::ceil((p.domain_hi[a] - p.domain_lo[a]) / h)) + layers - 1;
        }
        lo_i[k] = 0;
        hi_i[k] = layers - 1;
        idx = lo_i;
        while (true) {
          VecD<D> q;
          for (int a = 0; a < D; ++a) q[a] = p.domain_lo[a] + (idx[a] + 0.5) * h;
          q[k] = side == 0 ? p.domain_lo[k] - (idx[k] + 0.5) * h : p.domain_hi[k] + (idx[k] + 0.5) * h;
          pts.push_back(q);
          int a = 0;
          while (a < D && ++idx[a] > hi_i[a]) idx[a] = lo_i[a], ++a;
          if (a == D) break;
        }
      }
    // Obstacles: the lattice nodes within one support inside each solid.
    if (!p.obstacles.empty()) {
      std::array<int, D> lo_i, hi_i, idx;
      for (int a = 0; a < D; ++a) {
        lo_i[a] = -layers;
        hi_i[a] = int(std::ceil((p.domain_hi[a] - p.domain_lo[a]) / h)) + layers - 1;
      }
      idx = lo_i;
      while (true) {
        VecD<D> q;
        for (int a = 0; a < D; ++a) q[a] = p.domain_lo[a] + (idx[a] + 0.5) * h;
        for (size_t o = 0; o < p.obstacles.size(); ++o) {
          const double d = obstacle_distance(o, q);
          if (d <= 0.0 && d > -H) {
            pts.push_back(q);
            break;
          }
        }
        int a = 0;
        while (a < D && ++idx[a] > hi_i[a]) idx[a] = lo_i[a], ++a;
        if (a == D) break;
      }
    }
    // The faces' layers meet at the corners on the same lattice nodes:
    // keep one of each (positions compared to 1e-6 spacing).
    {
      std::vector<std::pair<std::array<long long, D>, size_t>> keys(pts.size());
      for (size_t i = 0; i < pts.size(); ++i) {
        for (int k = 0; k < D; ++k) keys[i].first[k] = std::llround(pts[i][k] / (1e-6 * h));
        keys[i].second = i;
      }
      std::sort(keys.begin(), keys.end());
      std::vector<VecD<D>> uniq;
      for (size_t i = 0; i < keys.size(); ++i)
        if (i == 0 || keys[i].first != keys[i - 1].first) uniq.push_back(pts[keys[i].second]);
      pts.swap(uniq);
    }
    const std::vector<uint32_t> perm = sort_by_cell(pts, bcell_start);
    bx.resize(pts.size());
    for (size_t i = 0; i < pts.size(); ++i) bx[i] = pts[perm[i]];
  }

  void init(const FluidParams<D>& params, const std::vector<VecD<D>>& fluid) {
    p = params;
    validate_params();
    h = p.spacing;
    H = 2.0 * h;  // support radius: 2 spacings (sec. 2)
    // A skin of 0.3 h: at the acoustic time step a particle moves about
    // 0.02 h per step (cfl 0.25, |v| <= c0 / 10), so the lists last some 7
    // steps, for ((2.3 / 2)^D - 1) = 32% (2D) to 52% (3D) more pairs.
    skin = p.periodic ? 0.0 : 0.3 * h;
    Rs = H + skin;
    ker = CubicKernel<D>(H);
    // The mass that gives rest density exactly on the initial lattice, and
    // the factor that makes the Morris Laplacian exact for quadratics there
    // (sec. 2: without it the effective viscosity is off by a fixed ratio
    // that no refinement removes).
    double wsum = 0.0, lap = 0.0;
    const double eta2 = 0.01 * h * h;
    for (const VecD<D>& r : lattice_offsets<D>(h, H)) {
      const double len = r.norm();
      wsum += ker.W(len);
      if (len > 0.0) lap += -r.dot(ker.grad(r, len)) * len * len / (len * len + eta2);
    }
    mass = p.density / wsum;
    // lap = -sum_j V (r . grad W) r^2 / (r^2 + eta^2) with V = 1 / wsum.
    visc_scale = double(D) / (lap / wsum);
    // The SPH gradient and divergence on the lattice: for f = x_0 both give
    // M = -sum_j V dW(r) r_x^2 / r instead of 1; dividing by M makes them
    // exact for linear fields there, as the scaled Laplacian is for
    // quadratics, so that the pressure the Poisson solve returns is the one
    // the force needs (sec. 3).
    double M = 0.0;
    for (const VecD<D>& r : lattice_offsets<D>(h, H)) {
      const double len = r.norm();
      if (len > 0.0) M += -ker.dW(len) * r[0] * r[0] / len / wsum;
    }
    grad_scale = 1.0 / M;
    // The sound speed (sec. 2): given, or automatic (automatic_speed).
    // Fixed for the solver's life, so that a restore gives the same steps
    // as the run it resumes (the scene plumbing stores it in the caches).
    c0 = p.sound_speed;
    if (!(c0 > 0.0)) {
      c0 = 10.0 * automatic_speed<D>(p, fluid);
      if (!(c0 > 0.0) && !p.periodic)
        throw Error("fluid: FluidParams.sound_speed must be given (> 0) when no gravity or inflow sets the flow's "
                    "speed scale");
    }
    if (p.periodic) c0 = 0.0;  // the projection (sec. 5) has no sound speed
    tait_B = p.density * c0 * c0 / 7.0;
    setup_grid();
    sample_boundary();
  }

  void sync_out() {
    const size_t n = x.size();
    out.position = x;
    for (int k = 0; k < D; ++k) {
      out.velocity[k].resize(n);
      for (size_t i = 0; i < n; ++i) out.velocity[k][i] = v[i][k];
    }
    if (rho.size() != n) rho.assign(n, p.density);
    out.density = rho;
    out.pressure = pres;
    out.radius.assign(n, H);
  }

  // ------------------------------------------------------------------ step

  void emit_inflows() {
    for (const FluidInflow<D>& in : p.inflows) {
      if (!(t >= in.start && t < in.end)) continue;
      // Particles near the box: a new lattice point is emitted only once
      // no particle is within a spacing of it, i.e. the particle emitted
      // there before has moved on by one spacing.
      std::vector<VecD<D>> near;
      for (const VecD<D>& q : x) {
        bool ok = true;
        for (int k = 0; k < D; ++k) ok = ok && q[k] > in.lo[k] - h && q[k] < in.hi[k] + h;
        if (ok) near.push_back(q);
      }
      std::array<int, D> n, idx{};
      for (int k = 0; k < D; ++k) n[k] = std::max(1, int(std::floor((in.hi[k] - in.lo[k]) / h + 1e-9)));
      const double limit2 = (h * (1.0 - 1e-6)) * (h * (1.0 - 1e-6));
      while (true) {
        VecD<D> q;
        for (int k = 0; k < D; ++k) q[k] = in.lo[k] + (idx[k] + 0.5) * h;
        bool free = placement_error(q).empty();
        for (size_t j = 0; free && j < near.size(); ++j) free = (near[j] - q).squaredNorm() >= limit2;
        if (free) {
          x.push_back(q);
          v.push_back(in.velocity);
          pres.push_back(0.0);
          rho.push_back(p.density);
          lists_valid = false;
          ++stats.emitted;
        }
        int k = 0;
        while (k < D && ++idx[k] >= n[k]) idx[k++] = 0;
        if (k == D) break;
      }
    }
  }

  bool inside_active_inflow(const VecD<D>& q, VecD<D>& vel) const {
    for (const FluidInflow<D>& in : p.inflows) {
      if (!(t >= in.start && t < in.end)) continue;
      bool ok = true;
      for (int k = 0; k < D; ++k) ok = ok && q[k] >= in.lo[k] && q[k] <= in.hi[k];
      if (ok) {
        vel = in.velocity;
        return true;
      }
    }
    return false;
  }

  void sort_and_search() {
    const size_t n = x.size();
    if (lists_valid && x_built.size() == n) {
      double m2 = 0.0;
      for (size_t i = 0; i < n; ++i) m2 = std::max(m2, (x[i] - x_built[i]).squaredNorm());
      if (4.0 * m2 <= skin * skin) {
        refresh_lists();
        return;
      }
    }
    lists_valid = skin > 0.0;
    const std::vector<uint32_t> perm = sort_by_cell(x, fcell_start);
    {
      std::vector<VecD<D>> x2(n), v2(n);
      std::vector<double> p2(n), r2(n);
      if (rho.size() != n) rho.assign(n, p.density);
      for (size_t i = 0; i < n; ++i) {
        x2[i] = x[perm[i]];
        v2[i] = v[perm[i]];
        p2[i] = pres[perm[i]];
        r2[i] = rho[perm[i]];
      }
      x.swap(x2);
      v.swap(v2);
      pres.swap(p2);
      rho.swap(r2);
    }
    std::vector<uint32_t> nc(n), bc(n);
    parallel(n, [&](size_t i) {
      uint32_t a = 0, b = 0;
      for_near(x[i], x, fcell_start, [&](uint32_t j, const VecD<D>&, double) { a += j != i; });
      if (!bx.empty()) for_near(x[i], bx, bcell_start, [&](uint32_t, const VecD<D>&, double) { ++b; });
      nc[i] = a;
      bc[i] = b;
    });
    nstart.assign(n + 1, 0);
    bstart.assign(n + 1, 0);
    for (size_t i = 0; i < n; ++i) {
      nstart[i + 1] = nstart[i] + nc[i];
      bstart[i + 1] = bstart[i] + bc[i];
    }
    nidx.resize(nstart[n]);
    ngrad.resize(nstart[n]);
    bidx.resize(bstart[n]);
    bgrad.resize(bstart[n]);
    rsum.resize(n);
    parallel(n, [&](size_t i) {
      uint32_t a = nstart[i], b = bstart[i];
      double s = mass * ker.W(0.0);
      for_near(x[i], x, fcell_start, [&](uint32_t j, const VecD<D>& r, double len) {
        if (j == i) return;
        nidx[a] = j;
        ngrad[a++] = ker.grad(r, len);
        s += mass * ker.W(len);
      });
      if (!bx.empty())
        for_near(x[i], bx, bcell_start, [&](uint32_t j, const VecD<D>& r, double len) {
          bidx[b] = j;
          bgrad[b++] = ker.grad(r, len);
          s += mass * ker.W(len);
        });
      rsum[i] = s;  // the SPH density sum over fluid and wall particles (sec. 3)
    });
    x_built = x;
  }

  /// The Verlet lists' pairs at the current positions: W and grad W (zero
  /// beyond H), and the summation density.
  void refresh_lists() {
    const size_t n = x.size();
    parallel(n, [&](size_t i) {
      double s = mass * ker.W(0.0);
      for (uint32_t e = nstart[i]; e < nstart[i + 1]; ++e) {
        const VecD<D> r = displacement(x[i], x[nidx[e]]);
        const double len = r.norm();
        ngrad[e] = ker.grad(r, len);
        s += mass * ker.W(len);
      }
      for (uint32_t e = bstart[i]; e < bstart[i + 1]; ++e) {
        const VecD<D> r = x[i] - bx[bidx[e]];
        const double len = r.norm();
        bgrad[e] = ker.grad(r, len);
        s += mass * ker.W(len);
      }
      rsum[i] = s;
    });
  }

  double choose_dt(double remaining) const {
    double vmax = 0.0;
    for (const VecD<D>& w : v) vmax = std::max(vmax, w.norm());
    // The acoustic CFL bound of weakly compressible SPH (sec. 3): a signal
    // crosses at most cfl spacings per step, at the sound speed plus the
    // flow speed.
    // The periodic box's projection has no sound speed: dt <= cfl h / v_max.
    double dt = p.max_dt;
    if (c0 + vmax > 0.0 && !(p.periodic && vmax == 0.0))
      dt = std::min(dt, p.cfl * h / ((p.periodic ? 0.0 : c0) + vmax));
    // Two more bounds of explicit SPH: the body force, dt <= 0.25 sqrt(h /
    // |g|), and the explicit viscosity, dt <= 0.125 h^2 / nu.
    const double g = p.gravity.norm();
    if (g > 0.0) dt = std::min(dt, 0.25 * std::sqrt(h / g));
    if (p.viscosity > 0.0) dt = std::min(dt, 0.125 * h * h / (p.viscosity * visc_scale));
    // Land on the target: one step if it fits, two equal ones if the
    // remainder would be a sliver.
    if (remaining <= dt * (1.0 + 1e-12)) return remaining;
    if (remaining < 2.0 * dt) return 0.5 * remaining;
    return dt;
  }

  // ------------------------------------------------------------ periodic box

  /// M4' (Monaghan 1985): the interpolating B-spline kernel of remeshed
  /// particle methods, exact for quadratics (third-order interpolation) with
  /// a support of 2 spacings; sum_i M4'(s - i) = 1 for every s, so a remesh
  /// conserves momentum exactly.
  static double m4prime(double s) {
    s = std::abs(s);
    if (s < 1.0) return 1.0 - 2.5 * s * s + 1.5 * s * s * s;
    if (s < 2.0) return 0.5 * (2.0 - s) * (2.0 - s) * (1.0 - s);
    return 0.0;
  }

  /// Remeshing (Koumoutsakos 1997; Chaniotis, Poulikakos and Koumoutsakos
  /// 2002 for SPH): the particles' velocity and pressure are interpolated
  /// with M4' onto the lattice of `spacing` (cell centres of the box) and the
  /// lattice nodes become the particles. Each node gathers from the 3^D
  /// cells around it (cells are at least H = 2 spacings wide, the M4'
  /// support per axis), so the result does not depend on the thread count.
  /// Why (docs/fluids.md sec. 5): left Lagrangian, the particles of the
  /// Taylor-Green vortex are stretched by the flow's hyperbolic points into
  /// an anisotropic arrangement (the SPH density sum off by 20% at t = 0.18
  /// at 32^2 and 64^2, the velocity off by 21%), a disorder in units of h
  /// that no refinement removes; on the lattice every operator is the
  /// calibrated, symmetric one, exact for quadratics.
  void periodic_remesh() {
    const size_t n = x.size();
    std::vector<uint32_t> start;
    const std::vector<uint32_t> perm = sort_by_cell(x, start);
    std::vector<VecD<D>> xs(n), vs(n);
    std::vector<double> ps(n);
    for (size_t i = 0; i < n; ++i) xs[i] = x[perm[i]], vs[i] = v[perm[i]], ps[i] = pres[perm[i]];
    std::array<int, D> cells;
    size_t m = 1;
    for (int k = 0; k < D; ++k) {
      cells[k] = int(std::llround((p.domain_hi[k] - p.domain_lo[k]) / h));
      m *= size_t(cells[k]);
    }
    std::vector<VecD<D>> xn(m), vn(m);
    std::vector<double> pn(m);
    parallel(m, [&](size_t node) {
      VecD<D> q;
      size_t rest = node;
      for (int k = 0; k < D; ++k) {
        q[k] = p.domain_lo[k] + (double(rest % size_t(cells[k])) + 0.5) * h;
        rest /= size_t(cells[k]);
      }
      const std::array<int, D> c = cell_of(q);
      std::array<int, D> o;
      o.fill(-1);
      VecD<D> u = VecD<D>::Zero();
      double pr = 0.0;
      while (true) {
        std::array<int, D> nc;
        for (int k = 0; k < D; ++k) nc[k] = (c[k] + o[k] + dims[k]) % dims[k];
        const size_t id = cell_id(nc);
        for (uint32_t j = start[id]; j < start[id + 1]; ++j) {
          const VecD<D> r = displacement(q, xs[j]);
          double w = 1.0;
          for (int k = 0; k < D && w != 0.0; ++k) w *= m4prime(r[k] / h);
          if (w != 0.0) u += w * vs[j], pr += w * ps[j];
        }
        int k = 0;
        while (k < D && ++o[k] > 1) o[k++] = -1;
        if (k == D) break;
      }
      xn[node] = q;
      vn[node] = u;
      pn[node] = pr;
    });
    x.swap(xn);
    v.swap(vn);
    pres.swap(pn);
    rho.assign(m, p.density);
    lists_valid = false;
  }

  /// The periodic box's step (docs/fluids.md sec. 5): an incremental
  /// pressure projection (ISPH, Cummins and Rudman 1999; the incremental form
  /// of Goda 1979) on the lattice the remesh put the particles on. Fills acc
  /// with the viscous and pressure accelerations; returns the CG iterations.
  ///   v* = v^n + dt (nu lap v^n - grad p^n / rho0)
  ///   lap phi = rho0 div v* / dt,  v^n+1 = v* - dt grad phi / rho0,
  ///   p^n+1 = p^n + phi.
  /// Projecting the increment phi = O(dt) instead of the whole pressure
  /// loses dt^2 |grad phi|^2 of kinetic energy per step instead of dt^2
  /// |grad p|^2 (measured: 1.25% -> 1.15% at 32^2, dt = 4e-3). The step is
  /// still first order in dt: the divergence each projection removes is the
  /// one the previous step's motion made, so the pressure lags by one step
  /// (measured self-convergence order 0.98 to 0.99, sec. 5).
  int periodic_projection(double dt, double& mean_err) {
    const size_t n = x.size();
    const double rho0 = p.density;
    const double eta2 = 0.01 * h * h;
    // The symmetric SPH pressure gradient, divided by its lattice moment
    // (grad_scale: exact for linear p on the lattice, init()):
    //   grad p_i / rho0 = grad_scale sum_j m (p_i + p_j) / rho0^2 grad_i W_ij;
    // it is minus the adjoint of the divergence below, so the projection
    // never adds kinetic energy (the test "projection is idempotent").
    auto pressure_gradient = [&](const std::vector<double>& q, size_t i) {
      VecD<D> g = VecD<D>::Zero();
      for (uint32_t e = nstart[i]; e < nstart[i + 1]; ++e) g += (q[i] + q[nidx[e]]) * ngrad[e];
      return VecD<D>((grad_scale * mass / (rho0 * rho0)) * g);
    };
    std::vector<VecD<D>> vstar(n);
    std::vector<double> aii(n), lapc(nidx.size()), src(n);
    in_inflow.assign(n, 0);
    parallel(n, [&](size_t i) {
      // Morris et al. 1997: nu lap(u)_i = sum_j 2 nu V_j (r_ij . grad W_ij)
      // / (r_ij^2 + eta^2) (u_i - u_j), scaled by visc_scale (exact for
      // quadratics on the lattice, init(): without it the viscosity is off
      // by a fixed ratio that no refinement removes).
      VecD<D> lap = VecD<D>::Zero();
      for (uint32_t e = nstart[i]; e < nstart[i + 1]; ++e) {
        const uint32_t j = nidx[e];
        const VecD<D> r = displacement(x[i], x[j]);
        lap += (2.0 * mass / rsum[j]) * r.dot(ngrad[e]) / (r.squaredNorm() + eta2) * (v[i] - v[j]);
      }
      vstar[i] = v[i] + dt * (p.gravity + p.viscosity * visc_scale * lap - pressure_gradient(pres, i));
    });
    // The pressure Poisson equation lap phi_i = rho0 div v*_i / dt with the
    // Laplacian of Cummins and Rudman / Morris:
    //   lap phi_i = -sum_j c_ij (phi_i - phi_j),
    //   c_ij = visc_scale 2 V_j (-(r_ij . grad W_ij)) / (r_ij^2 + eta^2) >= 0,
    // V_j = m / rho0: symmetric, an M-matrix (no checkerboard mode: the
    // composed div(grad) of IISPH, tried first, has one; sec. 4), rows
    // summing to 0. The divergence is the SPH difference form divided by its
    // lattice moment: div u_i = -grad_scale sum_j V_j (u_i - u_j) . grad_i W_ij.
    parallel(n, [&](size_t i) {
      double diag = 0.0, div = 0.0;
      for (uint32_t e = nstart[i]; e < nstart[i + 1]; ++e) {
        const uint32_t j = nidx[e];
        const VecD<D> r = displacement(x[i], x[j]);
        const double c = visc_scale * 2.0 * mass / rho0 * -r.dot(ngrad[e]) / (r.squaredNorm() + eta2);
        lapc[e] = c;
        diag += c;
        div -= (vstar[i] - vstar[j]).dot(ngrad[e]);
      }
      aii[i] = diag;
      src[i] = rho0 * (grad_scale * mass / rho0) * div / dt;
    });
    // A periodic box cannot change its volume: the mean of the source is
    // outside the range of the Laplacian (whose rows sum to zero); phi is
    // fixed up to a constant, its mean set to 0 below.
    double mean = 0.0;
    for (size_t i = 0; i < n; ++i) mean += src[i];
    mean /= double(std::max<size_t>(n, 1));
    for (size_t i = 0; i < n; ++i) src[i] -= mean;
    // Conjugate gradients with a Jacobi preconditioner on A phi = -src,
    // A u_i = sum_j c_ij (u_i - u_j) (symmetric positive semi-definite, the
    // source in its range), from phi = 0. Dot products are summed serially,
    // so the result is the same for any thread count. It stops at a
    // relative residual of 0.1 density_tolerance: an absolute test in
    // density units (residual dt^2 / rho0, as the walls' solver had) loosens
    // as dt shrinks and stopped after one iteration at dt = 1e-3, 64^2,
    // which spoiled the dt study.
    std::vector<double> phi(n, 0.0), rvec(n), z(n), dir(n), Ad(n);
    auto apply = [&](const std::vector<double>& u, std::vector<double>& out_) {
      parallel(n, [&](size_t i) {
        double sum = aii[i] * u[i];
        for (uint32_t e = nstart[i]; e < nstart[i + 1]; ++e) sum -= lapc[e] * u[nidx[e]];
        out_[i] = sum;
      });
    };
    auto dot = [&](const std::vector<double>& u, const std::vector<double>& w) {
      double sum = 0.0;
      for (size_t i = 0; i < n; ++i) sum += u[i] * w[i];
      return sum;
    };
    for (size_t i = 0; i < n; ++i) {
      rvec[i] = -src[i];
      z[i] = aii[i] > 0.0 ? rvec[i] / aii[i] : rvec[i];
    }
    dir = z;
    double rz = dot(rvec, z);
    const double b2 = dot(rvec, rvec), tol = 0.1 * p.density_tolerance;
    int it = 0;
    bool converged = false;
    for (it = 0; it <= p.max_iterations; ++it) {
      const double r2 = dot(rvec, rvec);
      mean_err = b2 > 0.0 ? std::sqrt(r2 / b2) : 0.0;  // FluidStats: the relative residual
      if (r2 <= tol * tol * b2) {
        converged = true;
        break;
      }
      if (it == p.max_iterations) break;
      apply(dir, Ad);
      const double dAd = dot(dir, Ad);
      if (!(dAd > 0.0)) break;
      const double alpha = rz / dAd;
      for (size_t i = 0; i < n; ++i) {
        phi[i] += alpha * dir[i];
        rvec[i] -= alpha * Ad[i];
        z[i] = aii[i] > 0.0 ? rvec[i] / aii[i] : rvec[i];
      }
      const double rz2 = dot(rvec, z);
      if (!(rz > 0.0) || !std::isfinite(rz2)) break;
      const double beta = rz2 / rz;
      rz = rz2;
      for (size_t i = 0; i < n; ++i) dir[i] = z[i] + beta * dir[i];
    }
    // A solve that does not converge is an error, not a silently wrong
    // step: before the remesh the 64^2 vortex's particles clumped (SPH
    // density up to 1.6 rho0), CG ran out of iterations, the speed grew
    // fourfold per step, and the CFL step shrank towards 0 (the benchmark
    // that never printed).
    if (!converged)
      throw Error("fluid: the periodic pressure solve did not converge at t = " + format_number(t) + " s (step " +
                  std::to_string(stats.steps + 1) + "): relative residual " + format_number(mean_err) + " after " +
                  std::to_string(it) + " iterations (FluidParams.max_iterations " +
                  std::to_string(p.max_iterations) + ", density_tolerance " + format_number(p.density_tolerance) +
                  ")");
    double pmean = 0.0;
    for (size_t i = 0; i < n; ++i) pmean += phi[i];
    pmean /= double(std::max<size_t>(n, 1));
    for (size_t i = 0; i < n; ++i) phi[i] -= pmean;
    acc.resize(n);
    parallel(n, [&](size_t i) { acc[i] = (vstar[i] - v[i]) / dt - pressure_gradient(phi, i); });
    for (size_t i = 0; i < n; ++i) pres[i] += phi[i];
    return it;
  }

  void step(double dt) {
    const Clock::time_point t0 = Clock::now();
    emit_inflows();
    if (p.periodic) periodic_remesh();  // sec. 5: every step starts on the lattice
    sort_and_search();
    const Clock::time_point t1 = Clock::now();
    const size_t n = x.size();
    const double rho0 = p.density;
    const double eta2 = 0.01 * h * h;
    p_rho2.resize(n);
    pres.resize(n);

    // delta-SPH (Molteni and Colagrossi 2009) with the hydrostatic part
    // taken out (Fourtakis; as DualSPHysics' "DDT"): the diffusion acts on
    // rho - rho_H, rho_H,j - rho_H,i = rho0 g . (x_j - x_i) / c0^2 (Tait
    // linearised: the column's own density gradient is not smoothed away,
    // which would pull a tank at rest off its hydrostatic state).
    const double ddt = 2.0 * kDelta * h * c0;
    int iterations = 0;
    double mean_err = 0.0;
    Clock::time_point t2, t3;
    if (p.periodic) {
      t2 = Clock::now();
      iterations = periodic_projection(dt, mean_err);
      vadv.resize(n);
      t3 = Clock::now();
    } else {
    // Tait's equation of state (Monaghan 1994; Becker and Teschner 2007):
    // p = B ((rho / rho0)^7 - 1), B = rho0 c0^2 / 7, so dp/drho = c0^2 at
    // rho0. Clipped at 0: the summation density of a
    // particle at the free surface is short of rho0 (its support is cut),
    // and p = 0 there is the free-surface condition; a negative pressure
    // would also pull particles together (SPH's tensile instability).
    if (!density_fresh) {
      // The start and a restore without densities: the summation density,
      // raised to rho0 where it is short of it off the periodic case (a
      // particle near the free surface, whose support is cut, is at rest
      // density, not expanded). A column given at rest in its compressed
      // state (fluid_validation.cpp) starts with its hydrostatic pressure.
      // A restore with densities (the scenes' per-frame restore and their
      // resumes) skips this: the density is state (docs/fluids.md sec. 4).
      parallel(n, [&](size_t i) { rho[i] = p.periodic ? rsum[i] : std::max(rsum[i], rho0); });
      density_fresh = true;
    }
    parallel(n, [&](size_t i) {
      const double q = rho[i] / rho0, q2 = q * q, q3 = q2 * q;
      const double pr = tait_B * (q3 * q3 * q - 1.0);
      pres[i] = std::max(0.0, pr);
      p_rho2[i] = pres[i] / (rho[i] * rho[i]);
    });
    // The dummy wall particles' pressure (Adami, Hu and Adams 2012, eq. 27,
    // walls at rest): p_b = (sum_f p_f W_bf + g . sum_f rho_f (x_b - x_f)
    // W_bf) / sum_f W_bf, the fluid's pressure extrapolated with the
    // hydrostatic term, so that a wall holds a column at rest with the same
    // symmetric force the fluid uses between its own particles; rho_b from
    // the inverse of Tait's equation. Only the boundary particles some
    // fluid particle sees are evaluated (marked serially: deterministic).
    if (!bx.empty()) {
      bactive.assign(bx.size(), 0);
      for (uint32_t b : bidx) bactive[b] = 1;
      bpres.resize(bx.size());
      brho2.resize(bx.size());
      parallel(bx.size(), [&](size_t b) {
        if (!bactive[b]) return;
        double sw = 0.0, sp = 0.0;
        for_near(bx[b], x, fcell_start, [&](uint32_t f, const VecD<D>& r, double len) {
          const double w = ker.W(len);
          sw += w;
          sp += (pres[f] + rho[f] * p.gravity.dot(r)) * w;  // r = x_b - x_f
        });
        const double pb = sw > 0.0 ? std::max(0.0, sp / sw) : 0.0;
        const double rb = rho0 * std::pow(pb / tait_B + 1.0, 1.0 / 7.0);
        bpres[b] = pb;
        brho2[b] = pb / (rb * rb);
      });
    }
    t2 = Clock::now();

    // The accelerations (sec. 3):
    //   a_i = g - grad_scale sum_j m (p_i / rho_i^2 + p_j / rho_j^2) grad W_ij
    //         - sum_j m Pi_ij grad W_ij + nu lap(u)_i,
    // over fluid and wall neighbours for the pressure, fluid ones for the
    // viscous terms (the walls are free-slip). Pi_ij is Monaghan's (1992)
    // artificial viscosity, -alpha h c0 (v_ij . r_ij) / (rhobar_ij (r_ij^2 +
    // eta^2)) for approaching pairs, 0 otherwise: it damps the acoustic
    // noise of the weak compressibility; its shear viscosity is about
    // alpha h c0 / (2 (D + 2)) (sec. 3).
    acc.resize(n);
    vadv.resize(n);
    in_inflow.assign(n, 0);
    const double av = p.artificial_viscosity * h * c0;
    parallel(n, [&](size_t i) {
      VecD<D> ap = VecD<D>::Zero(), lap = VecD<D>::Zero(), pi = VecD<D>::Zero();
      for (uint32_t e = nstart[i]; e < nstart[i + 1]; ++e) {
        const uint32_t j = nidx[e];
        ap -= (p_rho2[i] + p_rho2[j]) * ngrad[e];
        const VecD<D> r = displacement(x[i], x[j]);
        const VecD<D> vij = v[i] - v[j];
        const double r2e = r.squaredNorm() + eta2;
        if (p.viscosity > 0.0) lap += (2.0 / rho[j]) * r.dot(ngrad[e]) / r2e * vij;
        const double vr = vij.dot(r);
        if (vr < 0.0 && av > 0.0) pi -= (-av * vr / (0.5 * (rho[i] + rho[j]) * r2e)) * ngrad[e];
      }
      for (uint32_t e = bstart[i]; e < bstart[i + 1]; ++e) ap -= (p_rho2[i] + brho2[bidx[e]]) * bgrad[e];
      VecD<D> a = p.gravity + (grad_scale * mass) * ap + mass * pi;
      if (p.viscosity > 0.0) a += (p.viscosity * visc_scale * mass) * lap;  // Morris et al. 1997, scaled as in init()
      acc[i] = a;
      VecD<D> vin;
      if (!p.inflows.empty() && inside_active_inflow(x[i], vin)) {
        vadv[i] = vin;
        in_inflow[i] = 1;
      }
    });
    t3 = Clock::now();
    }

    // Symplectic Euler, then the walls' and obstacles' safety net (sec. 4).
    std::vector<char> keep(n, 1);
    parallel(n, [&](size_t i) { vadv[i] = in_inflow[i] ? vadv[i] : VecD<D>(v[i] + dt * acc[i]); });
    // Continuity with the new velocities (symplectic in (rho, v): with the
    // old ones the acoustic pair rho_t = -rho0 div u, u_t = -c0^2 grad rho /
    // rho0 is forward Euler, which amplifies every acoustic mode by
    // sqrt(1 + (omega dt)^2) per step; measured: the tank at rest reached a
    // 35% pressure error in 0.3 s that way, docs/fluids.md sec. 4):
    //   drho_i/dt = sum_j m (v_i - v_j) . grad W_ij + sum_b m v_i . grad W_ib
    //               + delta-SPH diffusion (over the fluid neighbours).
    drho.resize(n);
    if (!p.periodic)
    parallel(n, [&](size_t i) {
      double cont = 0.0, diff = 0.0;
      for (uint32_t e = nstart[i]; e < nstart[i + 1]; ++e) {
        const uint32_t j = nidx[e];
        const VecD<D> r = displacement(x[i], x[j]);
        const double rg = -r.dot(ngrad[e]);  // (x_j - x_i) . grad_i W_ij >= 0
        cont += (vadv[i] - vadv[j]).dot(ngrad[e]);
        diff += (rho[j] - rho[i] + rho0 * p.gravity.dot(r) / (c0 * c0)) * rg / ((r.squaredNorm() + eta2) * rho[j]);
      }
      for (uint32_t e = bstart[i]; e < bstart[i + 1]; ++e) cont += vadv[i].dot(bgrad[e]);  // the wall at rest
      drho[i] = mass * (cont + ddt * diff);
    });
    if (p.periodic) {
      rho = rsum;  // the projection's density is the summation
    } else {
      parallel(n, [&](size_t i) { rho[i] += dt * drho[i]; });
      for (size_t i = 0; i < n; ++i) {
        mean_err = std::max(mean_err, rho[i] / rho0 - 1.0);
        stats.max_compression = std::max(stats.max_compression, rho[i] / rho0 - 1.0);
        stats.max_expansion = std::max(stats.max_expansion, 1.0 - rho[i] / rho0);
      }
    }
    parallel(n, [&](size_t i) {
      v[i] = vadv[i];
      if (p.xsph > 0.0 && !in_inflow[i]) {
        // XSPH (Monaghan 1989): v_i += eps sum_j 2 m / (rho_i + rho_j)
        // (v_j - v_i) W_ij, a velocity filter that damps the particles'
        // relative jitter (sec. 3).
        VecD<D> dv = VecD<D>::Zero();
        for (uint32_t e = nstart[i]; e < nstart[i + 1]; ++e) {
          const uint32_t j = nidx[e];
          dv += (2.0 * mass / (rho[i] + rho[j]) * ker.W(displacement(x[i], x[j]).norm())) * (vadv[j] - vadv[i]);
        }
        v[i] += p.xsph * dv;
      }
      x[i] += dt * v[i];
      if (p.periodic) {
        for (int k = 0; k < D; ++k) {
          const double L = p.domain_hi[k] - p.domain_lo[k];
          x[i][k] -= L * std::floor((x[i][k] - p.domain_lo[k]) / L);
          if (x[i][k] >= p.domain_hi[k]) x[i][k] = p.domain_lo[k];
        }
        return;
      }
      const double margin = 1e-3 * h;
      for (int k = 0; k < D; ++k) {
        if (x[i][k] < p.domain_lo[k] + margin) {
          if (!p.walls[2 * k]) {
            if (x[i][k] < p.domain_lo[k]) keep[i] = 0;
          } else {
            x[i][k] = p.domain_lo[k] + margin;
            v[i][k] = std::max(0.0, v[i][k]);
          }
        }
        if (x[i][k] > p.domain_hi[k] - margin) {
          if (!p.walls[2 * k + 1]) {
            if (x[i][k] > p.domain_hi[k]) keep[i] = 0;
          } else {
            x[i][k] = p.domain_hi[k] - margin;
            v[i][k] = std::min(0.0, v[i][k]);
          }
        }
      }
      for (size_t o = 0; o < p.obstacles.size(); ++o) {
        const double d = p.obstacles[o].distance(x[i]);
        if (d < 0.0) {
          const VecD<D> nrm = obstacle_normal(o, x[i]);
          x[i] += (margin - d) * nrm;
          const double vn = v[i].dot(nrm);
          if (vn < 0.0) v[i] -= vn * nrm;
        }
      }
    });
    t += dt;
    for (size_t i = 0; i < n; ++i)
      for (int k = 0; k < D; ++k)
        if (!std::isfinite(x[i][k]) || !std::isfinite(v[i][k]))
          throw Error("fluid: " + std::string(std::isfinite(x[i][k]) ? "velocity" : "position") + " of particle " +
                      std::to_string(i) + " is not finite at t = " + format_number(t) + " s (step " +
                      std::to_string(stats.steps + 1) + ", component " + std::to_string(k) + ")");
    size_t m = 0;
    for (size_t i = 0; i < n; ++i)
      if (keep[i]) {
        x[m] = x[i];
        v[m] = v[i];
        pres[m] = pres[i];
        rho[m] = rho[i];
        ++m;
      }
    stats.removed += n - m;
    if (m != n) lists_valid = false;
    x.resize(m);
    v.resize(m);
    pres.resize(m);
    rho.resize(m);

    ++stats.steps;
    stats.last_dt = dt;
    stats.iterations += size_t(iterations);
    stats.last_iterations = iterations;
    stats.last_density_error = mean_err;
    double vmax = 0.0;
    for (const VecD<D>& w : v) vmax = std::max(vmax, w.norm());
    stats.max_speed = vmax;
    stats.seconds_neighbors += std::chrono::duration<double>(t1 - t0).count();
    stats.seconds_assembly += std::chrono::duration<double>(t2 - t1).count();
    stats.seconds_solve += std::chrono::duration<double>(t3 - t2).count();
  }
};

template <int D>
FluidSolver<D>::FluidSolver(const FluidParams<D>& params, std::vector<VecD<D>> fluid_positions)
    : impl_(new Impl) {
  try {
    impl_->init(params, fluid_positions);
    impl_->check_placement(fluid_positions, "fluid");
    impl_->x = std::move(fluid_positions);
    impl_->v.assign(impl_->x.size(), VecD<D>::Zero());
    impl_->pres.assign(impl_->x.size(), 0.0);
    impl_->sync_out();
  } catch (...) {
    delete impl_;
    throw;
  }
}

template <int D>
FluidSolver<D>::~FluidSolver() {
  delete impl_;
}

template <int D>
FluidSolver<D>::FluidSolver(FluidSolver&& o) noexcept : impl_(o.impl_) {
  o.impl_ = nullptr;
}

template <int D>
FluidSolver<D>& FluidSolver<D>::operator=(FluidSolver&& o) noexcept {
  std::swap(impl_, o.impl_);
  return *this;
}

template <int D>
void FluidSolver<D>::advance_to(double t) {
  Impl& s = *impl_;
  if (!std::isfinite(t) || t < s.t)
    throw Error("fluid: advance_to(" + format_number(t) + ") is before the current time " + format_number(s.t) +
                " s or not finite");
  const Clock::time_point t0 = Clock::now();
  while (s.t < t) {
    const double dt = s.choose_dt(t - s.t);
    s.step(dt);
    if (t - s.t < 1e-12 * std::max(1.0, std::abs(t))) s.t = t;
  }
  s.t = t;
  s.sync_out();
  s.stats.seconds_total += seconds_since(t0);
}

template <int D>
double FluidSolver<D>::time() const {
  return impl_->t;
}
template <int D>
const FluidParams<D>& FluidSolver<D>::params() const {
  return impl_->p;
}
template <int D>
const FluidParticles<D>& FluidSolver<D>::particles() const {
  return impl_->out;
}
template <int D>
const FluidStats& FluidSolver<D>::stats() const {
  return impl_->stats;
}

template <int D>
void FluidSolver<D>::restore(double time, const std::vector<VecD<D>>& positions,
                             const std::vector<VecD<D>>& velocities) {
  Impl& s = *impl_;
  if (!std::isfinite(time)) throw Error("fluid restore: time is not finite");
  if (positions.size() != velocities.size())
    throw Error("fluid restore: " + std::to_string(positions.size()) + " positions but " +
                std::to_string(velocities.size()) + " velocities");
  for (size_t i = 0; i < velocities.size(); ++i)
    if (!velocities[i].allFinite())
      throw Error("fluid restore: velocity of particle " + std::to_string(i) + " is not finite");
  s.check_placement(positions, "fluid restore");
  s.t = time;
  s.x = positions;
  s.v = velocities;
  s.pres.assign(positions.size(), 0.0);
  s.rho.assign(positions.size(), s.p.density);
  s.density_fresh = false;  // recomputed from the positions at the next step
  s.lists_valid = false;
  s.sync_out();
}

template <int D>
void FluidSolver<D>::restore(double time, const std::vector<VecD<D>>& positions,
                             const std::vector<VecD<D>>& velocities, const std::vector<double>& densities) {
  if (densities.size() != positions.size())
    throw Error("fluid restore: " + std::to_string(positions.size()) + " positions but " +
                std::to_string(densities.size()) + " densities");
  for (size_t i = 0; i < densities.size(); ++i)
    if (!(densities[i] > 0.0) || !std::isfinite(densities[i]))
      throw Error("fluid restore: density of particle " + std::to_string(i) + " is " +
                  format_number(densities[i]) + ", not positive and finite");
  restore(time, positions, velocities);
  Impl& s = *impl_;
  s.rho = densities;
  // The periodic projection's density is the summation, recomputed at
  // every step; the weakly compressible one continues from this.
  s.density_fresh = !s.p.periodic;
  s.sync_out();
}

template <int D>
double FluidSolver<D>::automatic_sound_speed(const FluidParams<D>& params,
                                             const std::vector<VecD<D>>& fluid_positions) {
  return 10.0 * automatic_speed<D>(params, fluid_positions);
}

template <int D>
double FluidSolver<D>::sound_speed() const {
  return impl_->c0;
}

template <int D>
double FluidSolver<D>::cfl_limit() {
  // Measured with the weakly compressible step (dt <= cfl h / (c0 + v)):
  // the 2D dam break at a/20 with cfl 0.5 gives the same front as with 0.25
  // (largest difference from Martin and Moyce 18.93% against 18.93%, Z
  // within 0.01 at every T), in half the steps. Higher values were not
  // measured.
  return 0.5;
}

template <int D>
std::vector<VecD<D>> sample_fluid_region(const FluidParams<D>& params,
                                         const std::function<bool(const VecD<D>&)>& inside) {
  const double h = params.spacing;
  if (!(h > 0.0) || !std::isfinite(h))
    throw Error("fluid: FluidParams.spacing must be positive and finite, got " + format_number(h));
  std::array<int, D> n, idx{};
  size_t total = 1;
  for (int k = 0; k < D; ++k) {
    const double L = params.domain_hi[k] - params.domain_lo[k];
    if (!(L > 0.0) || !std::isfinite(L)) throw Error("fluid: FluidParams.domain_hi must exceed domain_lo");
    n[k] = int(std::floor(L / h + 1e-9));
    if (n[k] <= 0) return {};
    total *= size_t(n[k]);
  }
  if (total > (size_t(1) << 31))
    throw Error("fluid: FluidParams.spacing " + format_number(h) + " gives " + std::to_string(total) +
                " lattice cells, more than 2^31");
  std::vector<VecD<D>> out;
  while (true) {
    VecD<D> q;
    for (int k = 0; k < D; ++k) q[k] = params.domain_lo[k] + (idx[k] + 0.5) * h;
    bool ok = inside(q);
    for (size_t o = 0; ok && o < params.obstacles.size(); ++o)
      ok = params.obstacles[o].distance(q) >= 0.5 * h * (1.0 - 1e-9);
    if (ok) out.push_back(q);
    int k = 0;
    while (k < D && ++idx[k] >= n[k]) idx[k++] = 0;
    if (k == D) break;
  }
  return out;
}

template class FluidSolver<2>;
template class FluidSolver<3>;
template std::vector<VecD<2>> sample_fluid_region(const FluidParams<2>&, const std::function<bool(const VecD<2>&)>&);
template std::vector<VecD<3>> sample_fluid_region(const FluidParams<3>&, const std::function<bool(const VecD<3>&)>&);

}  // namespace pbls
