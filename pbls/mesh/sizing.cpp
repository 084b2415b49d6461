#include "pbls/mesh/sizing.h"

#include "pbls/base/error.h"
#include "pbls/core/kernel.h"
#include "pbls/mesh/bvh.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <sstream>

namespace pbls {

namespace {

constexpr int kCellBits = 21;
constexpr int64_t kCellRange = int64_t(1) << kCellBits;

// Integer cell of x for a grid of the given size anchored at the origin.
Eigen::Matrix<int64_t, 3, 1> grid_cell(const Vec3d& x, double size) {
  return Eigen::Matrix<int64_t, 3, 1>(int64_t(std::floor(x.x() / size)), int64_t(std::floor(x.y() / size)),
                                      int64_t(std::floor(x.z() / size)));
}

// Largest principal curvature of the surface at vertex v, from a weighted
// least-squares fit of the height field z = a x^2 + b xy + c y^2 + d x + e y + f
// over the vertices within rho in the tangent frame of v's normal (an
// osculating-quadric fit, as in Cazals and Pouget 2005, at the scale of the
// finest kernel): the eigenvalues of [[2a, b], [b, 2c]]. Noise below rho
// averages out. Returns a negative number when the neighbourhood is too
// sparse or flat-spread to fit (the caller falls back to dihedral angles).
double fitted_curvature(const std::vector<Vec3d>& verts, const Vec3d& n, uint32_t v, const std::vector<uint32_t>& nb,
                        const std::vector<Vec3d>& normal, double rho) {
  if (nb.size() < 10) return -1.0;
  const Vec3d t1 = (std::abs(n.x()) < 0.9 ? Vec3d::UnitX() : Vec3d::UnitY()).cross(n).normalized();
  const Vec3d t2 = n.cross(t1);
  Eigen::Matrix<double, 6, 6> A = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> rhs = Eigen::Matrix<double, 6, 1>::Zero();
  auto add = [&](const Vec3d& d, double w) {
    const double x = d.dot(t1) / rho, y = d.dot(t2) / rho, z = d.dot(n) / rho;
    Eigen::Matrix<double, 6, 1> b;
    b << x * x, x * y, y * y, x, y, 1.0;
    A += w * b * b.transpose();
    rhs += w * z * b;
  };
  add(Vec3d::Zero(), 1.0);
  for (uint32_t u : nb) {
    if (normal[u].dot(n) < 0.3) continue;  // the other side of a thin part
    const Vec3d d = verts[u] - verts[v];
    add(d, wendland_q(d.norm() / rho));
  }
  const Eigen::LDLT<Eigen::Matrix<double, 6, 6>> ldlt(A);
  if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().minCoeff() > 1e-8 * ldlt.vectorD().maxCoeff())) return -1.0;
  const Eigen::Matrix<double, 6, 1> c = ldlt.solve(rhs);
  Eigen::Matrix2d hess;
  hess << 2.0 * c[0], c[1], c[1], 2.0 * c[2];
  const Eigen::Vector2d ev = Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(hess, Eigen::EigenvaluesOnly).eigenvalues();
  // The fit was in units of rho.
  return std::max(std::abs(ev[0]), std::abs(ev[1])) / rho;
}

}  // namespace

SizingField::SizingField(const TriangleMesh& mesh, const FaceAdjacency& adj, const SizingParams& params)
    : params_(params) {
  if (!(params.spacing > 0.0) || !std::isfinite(params.spacing)) {
    std::ostringstream os;
    os << "mesh sizing: spacing must be positive and finite, got " << params.spacing;
    throw Error(os.str());
  }
  if (params.levels < 0 || params.levels > 8) throw Error("mesh sizing: refinement levels must be in [0, 8]");
  if (!(params.grading > 0.0 && params.grading <= 4.0)) throw Error("mesh sizing: grading must be in (0, 4]");
  coarse_ = params.spacing;
  finest_ = params.spacing / double(1 << params.levels);
  if (params.levels == 0) return;

  const size_t nf = mesh.faces.size(), nv = mesh.vertices.size();
  std::vector<Vec3d> normal(nf), centroid(nf), vnormal(nv, Vec3d::Zero());
  for (size_t f = 0; f < nf; ++f) {
    const Vec3d a = mesh.area_vector(f);
    const double len = a.norm();
    normal[f] = len > 0.0 ? Vec3d(a / len) : Vec3d::Zero();
    centroid[f] = (mesh.corner(f, 0) + mesh.corner(f, 1) + mesh.corner(f, 2)) / 3.0;
    for (int k = 0; k < 3; ++k) vnormal[mesh.faces[f][size_t(k)]] += a;
  }
  for (Vec3d& n : vnormal)
    if (n.norm() > 0.0) n.normalize();

  // Feature edges, and the dihedral curvature estimate theta_e / |c_f - c_g|
  // of the smooth ones (used where a vertex has too few neighbours to fit).
  std::vector<Source> raw;
  const double cos_sharp = std::cos(params.sharp_angle_deg * std::numbers::pi / 180.0);
  std::vector<double> kappa_dihedral(nv, 0.0);
  for (size_t f = 0; f < nf; ++f) {
    for (int k = 0; k < 3; ++k) {
      const int32_t g = adj.neighbor[f][size_t(k)];
      if (g >= 0 && size_t(g) < f) continue;  // each manifold edge once
      const uint32_t va = mesh.faces[f][size_t(k)], vb = mesh.faces[f][size_t((k + 1) % 3)];
      bool feature = false;
      if (g < 0) {
        feature = params.refine_boundaries;
      } else {
        const double c = std::clamp(normal[f].dot(normal[size_t(g)]), -1.0, 1.0);
        if (c < cos_sharp) {
          feature = true;
        } else {
          const double across = (centroid[f] - centroid[size_t(g)]).norm();
          if (across > 0.0) {
            const double k_e = std::acos(c) / across;
            kappa_dihedral[va] = std::max(kappa_dihedral[va], k_e);
            kappa_dihedral[vb] = std::max(kappa_dihedral[vb], k_e);
          }
        }
      }
      if (!feature) continue;
      ++stats_.feature_edges;
      const Vec3d& a = mesh.vertices[va];
      const Vec3d& b = mesh.vertices[vb];
      const int n = std::max(1, int(std::ceil((b - a).norm() / (0.5 * finest_))));
      for (int i = 0; i <= n; ++i) raw.push_back({a + (b - a) * (double(i) / n), finest_});
    }
  }

  if (params.curvature_spacing > 0.0) {
    const double rho = params.curvature_radius > 0.0 ? params.curvature_radius : 2.0 * finest_;
    std::map<std::array<int64_t, 3>, std::vector<uint32_t>> grid;
    for (uint32_t v = 0; v < nv; ++v) {
      const auto c = grid_cell(mesh.vertices[v], rho);
      grid[{c[0], c[1], c[2]}].push_back(v);
    }
    std::vector<double> h_curv(nv, coarse_);
    tbb::parallel_for(tbb::blocked_range<uint32_t>(0, uint32_t(nv), 256), [&](const tbb::blocked_range<uint32_t>& r) {
      std::vector<uint32_t> nb;
      for (uint32_t v = r.begin(); v != r.end(); ++v) {
        const Vec3d& p = mesh.vertices[v];
        const auto c = grid_cell(p, rho);
        nb.clear();
        for (int64_t z = c[2] - 1; z <= c[2] + 1; ++z)
          for (int64_t y = c[1] - 1; y <= c[1] + 1; ++y)
            for (int64_t x = c[0] - 1; x <= c[0] + 1; ++x) {
              const auto it = grid.find({x, y, z});
              if (it == grid.end()) continue;
              for (uint32_t u : it->second)
                if (u != v && (mesh.vertices[u] - p).squaredNorm() < rho * rho) nb.push_back(u);
            }
        double kappa = fitted_curvature(mesh.vertices, vnormal[v], v, nb, vnormal, rho);
        if (kappa < 0.0) kappa = kappa_dihedral[v];
        if (kappa > 0.0) h_curv[v] = params.curvature_spacing / kappa;
      }
    });
    for (uint32_t v = 0; v < nv; ++v) {
      if (h_curv[v] >= coarse_) continue;
      ++stats_.curved_vertices;
      raw.push_back({mesh.vertices[v], std::max(h_curv[v], finest_)});
    }
  }
  if (raw.empty()) return;

  // One source per cell of size h_min / 2 (the one asking for the smallest
  // h): dense meshes would otherwise give thousands of sources per query,
  // and merging moves a source by at most sqrt(3) h_min / 4.
  {
    std::map<std::array<int64_t, 3>, Source> merged;
    for (const Source& s : raw) {
      const auto c = grid_cell(s.p, 0.5 * finest_);
      auto [it, inserted] = merged.try_emplace({c[0], c[1], c[2]}, s);
      if (!inserted && s.h < it->second.h) it->second = s;
    }
    sources_.reserve(merged.size());
    for (const auto& [key, s] : merged) sources_.push_back(s);
  }
  stats_.sources = sources_.size();

  // Hash grid over the sources with the cell size of their largest reach,
  // (H - h_min) / grading: a query reads the 27 cells around it.
  cell_ = std::max((coarse_ - finest_) / params.grading, 1e-300);
  BoxD box;
  for (const Source& s : sources_) box.extend(s.p);
  origin_ = box.min() - Vec3d::Constant(cell_);
  if ((box.sizes() / cell_).maxCoeff() + 4.0 > double(kCellRange))
    throw Error("mesh sizing: the mesh spans more than 2^21 sizing cells; use a larger spacing");
  std::vector<std::pair<uint64_t, uint32_t>> keyed(sources_.size());
  for (size_t i = 0; i < sources_.size(); ++i) keyed[i] = {cell_key(cell_of(sources_[i].p)), uint32_t(i)};
  std::sort(keyed.begin(), keyed.end());
  std::vector<Source> sorted(sources_.size());
  for (size_t i = 0; i < keyed.size(); ++i) sorted[i] = sources_[keyed[i].second];
  sources_.swap(sorted);
  for (size_t i = 0; i < keyed.size();) {
    size_t j = i;
    double hmin = coarse_;
    while (j < keyed.size() && keyed[j].first == keyed[i].first) hmin = std::min(hmin, sources_[j++].h);
    cells_[keyed[i].first] = {uint32_t(i), uint32_t(j), hmin};
    i = j;
  }
}

Eigen::Vector3i SizingField::cell_of(const Vec3d& x) const {
  Eigen::Vector3i c;
  for (int k = 0; k < 3; ++k)
    c[k] = int(std::clamp(std::floor((x[k] - origin_[k]) / cell_), -1.0, double(kCellRange - 2)));
  return c;
}

uint64_t SizingField::cell_key(const Eigen::Vector3i& c) const {
  // Coordinates are shifted by one so that the clamped -1 stays non-negative.
  return (uint64_t(c[0] + 1) << (2 * kCellBits)) | (uint64_t(c[1] + 1) << kCellBits) | uint64_t(c[2] + 1);
}

double SizingField::min_over_box(const Vec3d& lo, const Vec3d& hi) const { return scan_box(lo, hi, 0.0); }

bool SizingField::needs_finer(const Vec3d& lo, const Vec3d& hi, int level) const {
  if (level >= params_.levels || cells_.empty()) return false;
  // level_of(h) > level exactly when log2(H / h) + 1/2 >= level + 1.
  const double threshold = coarse_ / std::exp2(double(level) + 0.5);
  return scan_box(lo, hi, threshold) <= threshold;
}

double SizingField::scan_box(const Vec3d& lo, const Vec3d& hi, double stop_below) const {
  if (cells_.empty()) return coarse_;
  double h = coarse_;
  const Eigen::Vector3i c0 = cell_of(lo), c1 = cell_of(hi);
  const double g = params_.grading;
  for (int z = c0.z() - 1; z <= c1.z() + 1; ++z)
    for (int y = c0.y() - 1; y <= c1.y() + 1; ++y)
      for (int x = c0.x() - 1; x <= c1.x() + 1; ++x) {
        if (x < -1 || y < -1 || z < -1) continue;
        const auto it = cells_.find(cell_key(Eigen::Vector3i(x, y, z)));
        if (it == cells_.end()) continue;
        const Cell& cell = it->second;
        // Skip a cell none of whose sources can lower h: each is at least
        // its cell's distance from the box.
        const Vec3d clo = origin_ + cell_ * Vec3d(x, y, z);
        const Vec3d chi = clo + Vec3d::Constant(cell_);
        Vec3d gap;
        for (int k = 0; k < 3; ++k) gap[k] = std::max({0.0, clo[k] - hi[k], lo[k] - chi[k]});
        if (cell.hmin + g * gap.norm() >= h) continue;
        for (uint32_t i = cell.begin; i < cell.end; ++i) {
          const Source& s = sources_[i];
          if (s.h >= h) continue;
          h = std::min(h, s.h + g * std::sqrt(box_distance2(s.p, lo, hi)));
          if (h <= stop_below) return std::max(h, finest_);
        }
      }
  return std::max(h, finest_);
}

double SizingField::operator()(const Vec3d& x) const { return min_over_box(x, x); }

int SizingField::level_of(double h) const {
  if (!(h < coarse_)) return 0;
  // Nearest level in log scale: lattice spacing within a factor sqrt(2) of h.
  const int l = int(std::floor(std::log2(coarse_ / h) + 0.5));
  return std::clamp(l, 0, params_.levels);
}

}  // namespace pbls
